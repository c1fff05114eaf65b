// The HitPoint kd-tree: balanced by median splits, stored as a complete binary tree.
#pragma once
#include <vector>

#include "kernels/shared/types.h"

namespace ppmcl {

struct HitPointTree {
    // 2^(depth+1) - 1 nodes, leaves from firstLeaf on; then the HitPoints' positions, two to
    // a node (kdLeafPoints in kernels/shared/kdtree.h), so one buffer carries both.
    std::vector<KdNode> nodes;
    int depth = 0;               // leaves are at this level
    int firstLeaf() const { return (1 << depth) - 1; }
    int leafCount() const { return 1 << depth; }
    int nodeCount() const { return (2 << depth) - 1; }
};

// Reorders hitPoints so every leaf holds a contiguous range of at most about leafSize.
HitPointTree buildHitPointTree(std::vector<HitPoint>& hitPoints, int leafSize = 8);

} // namespace ppmcl
