#include "accel/kdtree.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <system_error>
#include <thread>
#include <utility>

namespace ppmcl {
namespace {

// Spreads the low 10 bits of v so that two zero bits follow each.
uint32_t spreadBits(uint32_t v) {
    v &= 0x3FF;
    v = (v | v << 16) & 0x030000FF;
    v = (v | v << 8) & 0x0300F00F;
    v = (v | v << 4) & 0x030C30C3;
    v = (v | v << 2) & 0x09249249;
    return v;
}

// 1024 cells a side: finer would not change the leaves, whose 8 points come from a few
// neighbouring pixels, and 30 bits sort in two passes.
constexpr uint32_t kCellsPerAxis = 1024;

using Key = HitPointTreeBuilder::Key;

// LSD radix sort by code, 15 bits a pass; stable, so equal codes keep their input order.
void radixSort(std::vector<Key>& keys, std::vector<Key>& scratch, std::vector<uint32_t>& offsets) {
    scratch.resize(keys.size());
    offsets.resize(1 << 15);
    for (int shift = 0; shift < 30; shift += 15) {
        std::fill(offsets.begin(), offsets.end(), 0);
        for (const Key& k : keys) ++offsets[(k.code >> shift) & 0x7FFF];
        uint32_t sum = 0;
        for (uint32_t& o : offsets) sum += std::exchange(o, sum);
        for (const Key& k : keys) scratch[offsets[(k.code >> shift) & 0x7FFF]++] = k;
        keys.swap(scratch);
    }
}

void growBox(KdNode& n, const float p[3]) {
    for (int k = 0; k < 3; ++k) {
        n.lo[k] = std::min(n.lo[k], p[k]);
        n.hi[k] = std::max(n.hi[k], p[k]);
    }
}

// Node `node` covers [begin, end) of the sorted HitPoints and halves it by count, as a
// median split does; its box is that of its points, or its children's boxes together.
void buildNode(const float4* points, std::vector<KdNode>& nodes, int node, int begin, int end, int level, int depth) {
    KdNode& n = nodes[node];
    for (int k = 0; k < 3; ++k) { n.lo[k] = INFINITY; n.hi[k] = -INFINITY; }
    n.first = begin;
    n.count = level == depth ? end - begin : 0;
    if (level == depth) {
        for (int i = begin; i < end; ++i) {
            const float p[3] = {points[i].x, points[i].y, points[i].z};
            growBox(n, p);
        }
    } else {
        int middle = begin + (end - begin) / 2;
        buildNode(points, nodes, 2 * node + 1, begin, middle, level + 1, depth);
        buildNode(points, nodes, 2 * node + 2, middle, end, level + 1, depth);
        for (int child : {2 * node + 1, 2 * node + 2})
            if (nodes[child].lo[0] <= nodes[child].hi[0]) {
                growBox(n, nodes[child].lo);
                growBox(n, nodes[child].hi);
            }
    }
    if (begin == end) // an empty box: the point-to-box distance is infinite, never entered
        for (int k = 0; k < 3; ++k) { n.lo[k] = 1e30f; n.hi[k] = -1e30f; }
}

// fn(begin, end) over [0, n) in as many stretches as there are cores (the device waits
// meanwhile), in this thread alone when n is small.
template <typename Fn>
void forStretches(size_t n, Fn fn) {
    size_t threads = std::clamp<size_t>(std::thread::hardware_concurrency(), 1, 8);
    if (n < 65536 || threads == 1) return fn(size_t(0), n);
    std::vector<std::thread> workers;
    for (size_t t = 1; t < threads; ++t) {
        try {
            workers.emplace_back(fn, n * t / threads, n * (t + 1) / threads);
        } catch (const std::system_error&) { // no thread to be had: this one does the stretch
            fn(n * t / threads, n * (t + 1) / threads);
        }
    }
    fn(size_t(0), n / threads);
    for (std::thread& w : workers) w.join();
}

} // namespace

// Points in Morton order, halved by count: every subtree is a run of the Z-order curve, as
// compact as median splits in practice (the photon pass runs as fast: docs/benchmarks.md)
// and built in linear time, which matters when every SPPM iteration builds a new tree. The
// 80-byte HitPoints are read once for their positions and moved once; the rest works on the
// 16-byte positions.
void HitPointTreeBuilder::build(std::vector<HitPoint>& hitPoints, HitPointTree& tree, int leafSize) {
    size_t n = hitPoints.size();
    tree.depth = 0;
    while ((n >> tree.depth) > size_t(leafSize)) ++tree.depth;
    // The nodes and, after them, the leaf points, in one allocation (growing it later would
    // copy the nodes and leave the old block to the heap each SPPM iteration).
    tree.nodes.resize(size_t(tree.nodeCount()) + (n + 1) / 2);
    positions_.resize(n);
    std::array<float, 3> lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < n; ++i) {
        const float p[3] = {hitPoints[i].position.x, hitPoints[i].position.y, hitPoints[i].position.z};
        positions_[i] = float4{p[0], p[1], p[2], kdStateBits(uint32_t(hitPoints[i].state))};
        for (int k = 0; k < 3; ++k) { lo[k] = std::min(lo[k], p[k]); hi[k] = std::max(hi[k], p[k]); }
    }
    double cellsPerUnit[3];
    for (int k = 0; k < 3; ++k) {
        double extent = double(hi[k]) - double(lo[k]);
        cellsPerUnit[k] = extent > 0 ? kCellsPerAxis / extent : 0.0;
    }
    keys_.resize(n);
    forStretches(n, [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) {
            const float p[3] = {positions_[i].x, positions_[i].y, positions_[i].z};
            uint32_t code = 0;
            for (int k = 0; k < 3; ++k) {
                // In double: the box may span more than float's range.
                double cell = (double(p[k]) - double(lo[k])) * cellsPerUnit[k];
                code |= spreadBits(uint32_t(std::clamp(cell, 0.0, double(kCellsPerAxis - 1)))) << k;
            }
            keys_[i] = Key{code, uint32_t(i)};
        }
    });
    radixSort(keys_, scratch_, offsets_);
    ordered_.resize(n);
    static_assert(sizeof(KdNode) == 2 * sizeof(float4), "two leaf points to a node");
    float4* leafPoints = tree.leafPoints();
    forStretches(n, [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) {
            ordered_[i] = hitPoints[keys_[i].index];
            leafPoints[i] = positions_[keys_[i].index];
        }
    });
    hitPoints.swap(ordered_);
    // The unused half of the last node, zero as a fresh tree's (the nodes are reused).
    if (n % 2) leafPoints[n] = float4{0, 0, 0, 0};
    buildNode(leafPoints, tree.nodes, 0, 0, int(n), 0, tree.depth);
}

HitPointTree buildHitPointTree(std::vector<HitPoint>& hitPoints, int leafSize) {
    HitPointTree tree;
    HitPointTreeBuilder().build(hitPoints, tree, leafSize);
    return tree;
}

} // namespace ppmcl
