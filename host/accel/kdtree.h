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
    bool operator==(const HitPointTree& other) const;
    // Leaf point i is HitPoint i's position, w its statistics' index (HitPoint::state) as bits:
    // the photon pass reads the statistics through it (kernels/photon.cl).
    float4* leafPoints() { return reinterpret_cast<float4*>(nodes.data() + nodeCount()); }
    void setLeafState(size_t i, int state) { leafPoints()[i].w = kdStateBits(uint32_t(state)); }
};

// How the HitPoints are halved at each node (by count either way, so the tree is complete).
// Median: at the median of the node's longest axis, which keeps boxes compact: the photon
// walk tests about a third of the nodes (docs/benchmarks.md, "Fifth round"), but the build
// takes about twice as long (n log n). Morton: along the Z-order curve, linear time, for a tree that
// serves one SPPM iteration's few deposits.
enum class HitPointTreeSplit { Median, Morton };

// The split for a stochastic eye pass's tree, which serves one iteration's photons: Median
// where the last iteration's photon pass took at least 8 times as long as a Morton build
// (0: none measured yet), so the walk it saves outweighs the longer build. Measured in 8 s
// SPPM renders: scenes/room.json (every photon deposits at many HitPoints; a photon pass 14
// times the build) traced 20 % or more photons this way, while sphere.json (photons rarely
// land within the small radii; 2 times) keeps Morton: medians every iteration cost it about
// 5 % of its photons (docs/benchmarks.md, "Fifth round").
HitPointTreeSplit stochasticTreeSplit(double lastPhotonPassSeconds, double lastMortonBuildSeconds);

// Builds trees again and again (one per SPPM iteration) in the same memory: fresh buffers of
// tens of MB cost more in page faults than the build itself (docs/benchmarks.md).
class HitPointTreeBuilder {
public:
    // Reorders hitPoints so every leaf holds a contiguous range of at most about kLeafSize,
    // and rebuilds `tree` for them.
    void build(std::vector<HitPoint>& hitPoints, HitPointTree& tree, HitPointTreeSplit split = HitPointTreeSplit::Median);

    static constexpr int kLeafSize = 8;
    struct Entry {
        float position[3];
        uint32_t index; // in the HitPoints as given
    };
    struct Key {
        uint32_t code; // Morton code of the position in the points' bounding box
        uint32_t index;
    };

private:
    void sortByMortonCode();

    std::vector<Entry> entries_, sorted_;
    std::vector<Key> keys_, scratch_;
    std::vector<uint32_t> offsets_;
    std::vector<HitPoint> ordered_;
};

HitPointTree buildHitPointTree(std::vector<HitPoint>& hitPoints, HitPointTreeSplit split = HitPointTreeSplit::Median);

} // namespace ppmcl
