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
using Entry = HitPointTreeBuilder::Entry;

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

// Node `node` covers [begin, end) of the ordered HitPoints and halves it by count; its box is
// that of its points, or its children's boxes together.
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

template <int axis>
void splitAtMedian(Entry* begin, Entry* middle, Entry* end) {
    std::nth_element(begin, middle, end, [](const Entry& a, const Entry& b) { return a.position[axis] < b.position[axis]; });
}

// Orders entries [begin, end), the HitPoints of node `level` levels down, so that buildNode's
// halving by count splits them at the median of their box's longest axis. Boxes split where
// they are longest stay compact, so a photon's walk enters few of them: in Morton order,
// halved by count, boxes straddle the curve's quadrants and the walk tests two to three
// times the nodes (docs/benchmarks.md, "Fifth round"). (The parent's box cut at the median is
// no substitute for the tight box in choosing the axis: the walk tested 1.7x the nodes.) The
// top levels' halves are split on threads of their own.
void splitAtMedians(Entry* entries, int begin, int end, int level, int depth, int threadLevels) {
    if (level == depth || end - begin < 2) return;
    std::array<float, 3> lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (int i = begin; i < end; ++i)
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], entries[i].position[k]);
            hi[k] = std::max(hi[k], entries[i].position[k]);
        }
    int axis = 0;
    for (int k = 1; k < 3; ++k)
        if (hi[k] - lo[k] > hi[axis] - lo[axis]) axis = k;
    int middle = begin + (end - begin) / 2;
    (axis == 0 ? splitAtMedian<0> : axis == 1 ? splitAtMedian<1> : splitAtMedian<2>)(entries + begin, entries + middle, entries + end);
    auto left = [=] { splitAtMedians(entries, begin, middle, level + 1, depth, threadLevels); };
    auto right = [=] { splitAtMedians(entries, middle, end, level + 1, depth, threadLevels); };
    if (level < threadLevels && end - begin >= 65536) {
        std::thread worker;
        try {
            worker = std::thread(left);
        } catch (const std::system_error&) { // no thread to be had: this one splits both
            left();
        }
        right();
        if (worker.joinable()) worker.join();
    } else {
        left();
        right();
    }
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

// Either split reorders the HitPoints into leaf order, reading the 80-byte HitPoints once for
// their positions and moving them once; the rest works on 16-byte entries.
void HitPointTreeBuilder::build(std::vector<HitPoint>& hitPoints, HitPointTree& tree, HitPointTreeSplit split) {
    size_t n = hitPoints.size();
    tree.depth = 0;
    while ((n >> tree.depth) > size_t(kLeafSize)) ++tree.depth;
    // The nodes and, after them, the leaf points, in one allocation (growing it later would
    // copy the nodes and leave the old block to the heap each SPPM iteration).
    tree.nodes.resize(size_t(tree.nodeCount()) + (n + 1) / 2);
    entries_.resize(n);
    // A NaN coordinate becomes infinite: the splits' comparisons need a strict weak order, and
    // no photon lands within a radius of it.
    auto ordered = [](float x) { return std::isnan(x) ? INFINITY : x; };
    forStretches(n, [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) {
            const float4& p = hitPoints[i].position;
            entries_[i] = Entry{{ordered(p.x), ordered(p.y), ordered(p.z)}, uint32_t(i)};
        }
    });
    if (split == HitPointTreeSplit::Median) {
        int threadLevels = 0;
        while ((1u << threadLevels) < std::clamp(std::thread::hardware_concurrency(), 1u, 8u)) ++threadLevels;
        splitAtMedians(entries_.data(), 0, int(n), 0, tree.depth, threadLevels);
    } else {
        sortByMortonCode();
    }
    ordered_.resize(n);
    static_assert(sizeof(KdNode) == 2 * sizeof(float4), "two leaf points to a node");
    float4* leafPoints = tree.leafPoints();
    forStretches(n, [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) {
            const Entry& e = entries_[i];
            ordered_[i] = hitPoints[e.index];
            leafPoints[i] = float4{e.position[0], e.position[1], e.position[2], kdStateBits(uint32_t(ordered_[i].state))};
        }
    });
    hitPoints.swap(ordered_);
    // The unused half of the last node, zero as a fresh tree's (the nodes are reused).
    if (n % 2) leafPoints[n] = float4{0, 0, 0, 0};
    buildNode(leafPoints, tree.nodes, 0, 0, int(n), 0, tree.depth);
}

// Morton order, halved by count (buildNode): every subtree is a run of the Z-order curve,
// built in linear time.
void HitPointTreeBuilder::sortByMortonCode() {
    size_t n = entries_.size();
    std::array<float, 3> lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (const Entry& e : entries_)
        for (int k = 0; k < 3; ++k)
            if (std::isfinite(e.position[k])) { lo[k] = std::min(lo[k], e.position[k]); hi[k] = std::max(hi[k], e.position[k]); }
    double cellsPerUnit[3];
    for (int k = 0; k < 3; ++k) {
        double extent = double(hi[k]) - double(lo[k]);
        cellsPerUnit[k] = extent > 0 ? kCellsPerAxis / extent : 0.0;
    }
    keys_.resize(n);
    forStretches(n, [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) {
            uint32_t code = 0;
            for (int k = 0; k < 3; ++k) {
                // In double: the box may span more than float's range.
                double cell = (double(entries_[i].position[k]) - double(lo[k])) * cellsPerUnit[k];
                if (!(cell >= 0.0)) cell = 0.0; // also NaN: an infinite coordinate on a flat axis
                code |= spreadBits(uint32_t(std::min(cell, double(kCellsPerAxis - 1)))) << k;
            }
            keys_[i] = Key{code, uint32_t(i)};
        }
    });
    radixSort(keys_, scratch_, offsets_);
    sorted_.resize(n);
    forStretches(n, [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) sorted_[i] = entries_[keys_[i].index];
    });
    entries_.swap(sorted_);
}

bool HitPointTree::operator==(const HitPointTree& other) const {
    return depth == other.depth && nodes.size() == other.nodes.size() &&
           std::memcmp(nodes.data(), other.nodes.data(), nodes.size() * sizeof(KdNode)) == 0;
}

HitPointTreeSplit stochasticTreeSplit(double lastPhotonPassSeconds, double lastMortonBuildSeconds) {
    constexpr double kMedianPaysAt = 8;
    return lastMortonBuildSeconds > 0 && lastPhotonPassSeconds >= kMedianPaysAt * lastMortonBuildSeconds ? HitPointTreeSplit::Median
                                                                                                         : HitPointTreeSplit::Morton;
}

HitPointTree buildHitPointTree(std::vector<HitPoint>& hitPoints, HitPointTreeSplit split) {
    HitPointTree tree;
    HitPointTreeBuilder().build(hitPoints, tree, split);
    return tree;
}

} // namespace ppmcl
