// The HitPoint kd-tree: balanced by median splits, stored as a complete binary tree.
#pragma once
#include <vector>

#include "kernels/shared/types.h"

namespace ppmcl {

struct HitPointTree {
    std::vector<KdNode> nodes;   // 2^(depth+1) - 1 nodes; leaves from firstLeaf on
    int depth = 0;               // leaves are at this level
    int firstLeaf() const { return (1 << depth) - 1; }
    int leafCount() const { return 1 << depth; }
};

// Reorders hitPoints so every leaf holds a contiguous range of at most about leafSize.
HitPointTree buildHitPointTree(std::vector<HitPoint>& hitPoints, int leafSize = 8);

} // namespace ppmcl
