// The scene's bounding volume hierarchy, built on the host and flattened for the device.
#pragma once
#include <vector>

#include "kernels/shared/geometry.h"

namespace ppmcl {

struct Scene;

struct Bvh {
    std::vector<BvhNode> nodes;
    std::vector<Primitive> primitives; // reordered so each leaf owns a contiguous range
    int depth = 0;                      // edges from the root to the deepest leaf (through an instance: both levels)
    std::vector<Instance> instances;    // buildSceneBvh: the scene's, their roots set
    size_t topLevelNodes = 0;           // buildSceneBvh: nodes of the top level (the rest are the instanced meshes')
};

enum class BvhSplit {
    // Binned surface area heuristic (Wald 2007, "On fast construction of SAH-based bounding
    // volume hierarchies"): the default.
    SurfaceArea,
    // Centroid median along the longest axis: the tree before the SAH, kept to compare costs
    // against and used as the fallback that bounds the depth.
    Median,
};

// Nodes are in depth-first order: an interior node's first child follows it, `next` is its
// second child, and `count` is -1 - the axis it was split along; a leaf owns primitives
// [next, next + count). The depth never exceeds maxDepth (by default BVH_MAX_DEPTH, the
// device's traversal stack) whatever the input: near the limit, nodes are halved by count.
Bvh buildBvh(const std::vector<Primitive>& primitives, BvhSplit split = BvhSplit::SurfaceArea, int maxLeafSize = 8,
             int maxDepth = BVH_MAX_DEPTH);

// The scene's tree in two levels: the top level over scene.primitives (an instance as its
// box) first, then each instanced mesh's own tree, its node and primitive indices offset into
// the same arrays, and every instance's root set. With instances, each level keeps within
// half the traversal stack's depth, so that a ray's walk through both fits it.
Bvh buildSceneBvh(const Scene& scene, BvhSplit split = BvhSplit::SurfaceArea);

// The tree's expected cost for a ray through its root box under the surface area heuristic's
// model (BVH_TRAVERSAL_COST per node visited, 1 per primitive tested).
double surfaceAreaCost(const Bvh& bvh);

} // namespace ppmcl
