// The HitPoint kd-tree: balanced by median splits, stored as a complete binary tree.
#pragma once
#include <cstdint>
#include <vector>

#include "kernels/shared/kdtree.h"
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
    // Leaf point i is HitPoint i's position, w its statistics' index (HitPoint::state) as bits:
    // the photon pass reads the statistics through it (kernels/photon.cl).
    float4* leafPoints() { return reinterpret_cast<float4*>(nodes.data() + nodeCount()); }
    void setLeafState(size_t i, int state) { leafPoints()[i].w = kdStateBits(uint32_t(state)); }
};

// Builds trees again and again (one per SPPM iteration) in the same memory: fresh buffers of
// tens of MB cost more in page faults than the build itself (docs/benchmarks.md).
class HitPointTreeBuilder {
public:
    // Reorders hitPoints so every leaf holds a contiguous range of at most about leafSize,
    // and rebuilds `tree` for them.
    void build(std::vector<HitPoint>& hitPoints, HitPointTree& tree, int leafSize = 8);

    struct Key {
        uint32_t code; // Morton code of the position in the points' bounding box
        uint32_t index;
    };

private:
    std::vector<Key> keys_, scratch_;
    std::vector<uint32_t> offsets_;
    std::vector<HitPoint> ordered_;
    std::vector<float4> positions_;
};

HitPointTree buildHitPointTree(std::vector<HitPoint>& hitPoints, int leafSize = 8);

} // namespace ppmcl
