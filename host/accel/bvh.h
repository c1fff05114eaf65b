// The scene's bounding volume hierarchy, built on the host and flattened for the device.
#pragma once
#include <vector>

#include "kernels/shared/types.h"

namespace ppmcl {

struct Bvh {
    std::vector<BvhNode> nodes;
    std::vector<Primitive> primitives; // reordered so each leaf owns a contiguous range
    int depth = 0;
};

// Splits at the centroid median along the longest axis: depth is log2(n / leafSize), far
// below the device's traversal stack, whatever the input.
Bvh buildBvh(std::vector<Primitive> primitives, int leafSize = 4);

} // namespace ppmcl
