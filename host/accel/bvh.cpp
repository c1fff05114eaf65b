#include "accel/bvh.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <thread>
#include <glm/glm.hpp>

#include "scene/scene.h"

namespace ppmcl {
namespace {

using Box = Bounds;

// Sixteen bins lose little against an exact sweep (Wald 2007) and keep the build linear per level.
constexpr int BinCount = 16;
// A node visit against one primitive test: the traversal's box test costs about what a
// triangle test does on the device.
constexpr double TraversalCost = 1.0;
// Two primitives share a leaf even where the SAH would split them: a split adds two box tests
// to rays that mostly meet both (sphere.json's ball and floor: its eye pass traced 11 % slower
// split), and meshes' SAH leaves hold two triangles anyway.
constexpr int AlwaysLeaf = 2;
// Subtrees of fewer primitives are not worth a thread of their own.
constexpr int ParallelMinimum = 1 << 16;

Box paddedBounds(const Primitive& p) {
    Box box = primitiveBounds(p);
    // Flat shapes get a little thickness so the slab test sees them at every angle.
    glm::vec3 extent = box.hi - box.lo;
    glm::vec3 pad = glm::max(glm::abs(box.lo), glm::abs(box.hi)) * 1e-6f +
                    glm::vec3(std::max({extent.x, extent.y, extent.z}) * 1e-5f);
    box.lo -= pad;
    box.hi += pad;
    return box;
}

double halfArea(const Box& box) {
    if (box.empty()) return 0;
    glm::dvec3 d = glm::dvec3(box.hi) - glm::dvec3(box.lo);
    return d.x * d.y + d.y * d.z + d.z * d.x;
}

int longestAxis(glm::vec3 size) { return size.x > size.y ? (size.x > size.z ? 0 : 2) : (size.y > size.z ? 1 : 2); }

int ceilLog2(long long n) {
    int k = 0;
    while ((1LL << k) < n) ++k;
    return k;
}

// A primitive's box and its index in the input, sorted in place while building (sequential
// reads at every level; the primitives themselves move once, at the end).
struct Reference {
    Box box;
    int index;
    glm::vec3 centroid() const { return (box.lo + box.hi) * 0.5f; }
};

struct Bin {
    Box box, centroids;
    int count = 0;
};

// A node's range with its primitives' bounds and their centroids' bounds.
struct Range {
    int begin, end;
    Box box, centroids;
};

struct SplitChoice {
    int axis = -1;
    int bin = 0;     // binned: the left side holds bins [0, bin]
    int middle = -1; // swept: the left side is [begin, middle) in the range's order
    double cost = INFINITY;
    Box left, leftCentroids, right, rightCentroids;
};

struct Builder {
    std::vector<Reference>& references;
    std::vector<BvhNode>& nodes;
    BvhSplit split;
    int maxLeafSize;
    int maxDepth;
    int spareThreads; // threads this builder may still start for big subtrees
    int depth = 0;

    // The bin of a centroid coordinate; the binning and the partition must agree exactly.
    static int binOf(float coordinate, float lo, float scale) {
        return std::min(BinCount - 1, std::max(0, int((coordinate - lo) * scale)));
    }

    Range measure(int begin, int end) const {
        Range range{begin, end, {}, {}};
        for (int i = begin; i < end; ++i) {
            range.box.grow(references[i].box);
            range.centroids.grow(references[i].centroid());
        }
        return range;
    }

    // At most BinCount primitives: every split between neighbours in centroid order along the
    // longest axis (the exact SAH there, cheaper than sixteen bins).
    SplitChoice bestSweptSplit(const Range& range) {
        int count = range.end - range.begin, axis = longestAxis(range.centroids.hi - range.centroids.lo);
        double nodeArea = std::max(halfArea(range.box), 1e-300), rightArea[BinCount];
        std::sort(references.begin() + range.begin, references.begin() + range.end,
                  [&](const Reference& a, const Reference& b) { return a.centroid()[axis] < b.centroid()[axis]; });
        Box right, left;
        for (int i = count - 1; i > 0; --i) {
            right.grow(references[range.begin + i].box);
            rightArea[i] = halfArea(right);
        }
        SplitChoice best;
        for (int i = 0; i + 1 < count; ++i) {
            left.grow(references[range.begin + i].box);
            double cost = TraversalCost + ((i + 1) * halfArea(left) + (count - i - 1) * rightArea[i + 1]) / nodeArea;
            if (cost < best.cost) {
                best.axis = axis;
                best.middle = range.begin + i + 1;
                best.cost = cost;
            }
        }
        return best;
    }

    // Bins along the centroids' longest axis only (as pbrt-v4 does): three axes cost three
    // times the build for a few per cent of SAH cost on meshes.
    SplitChoice bestBinnedSplit(const Range& range) const {
        glm::vec3 extent = range.centroids.hi - range.centroids.lo;
        int axis = longestAxis(extent);
        float lo = range.centroids.lo[axis], scale = BinCount / extent[axis];
        Bin bins[BinCount];
        for (int i = range.begin; i < range.end; ++i) {
            const Reference& r = references[i];
            glm::vec3 c = r.centroid();
            Bin& bin = bins[binOf(c[axis], lo, scale)];
            bin.box.grow(r.box);
            bin.centroids.grow(c);
            ++bin.count;
        }
        double nodeArea = std::max(halfArea(range.box), 1e-300);
        int count = range.end - range.begin;
        SplitChoice best;
        // Right sides swept from the top bin down, then left sides from the bottom up.
        double rightCost[BinCount];
        Box right;
        int rightCount = 0;
        for (int b = BinCount - 1; b > 0; --b) {
            right.grow(bins[b].box);
            rightCount += bins[b].count;
            rightCost[b - 1] = rightCount * halfArea(right);
        }
        Box left;
        int leftCount = 0;
        for (int b = 0; b < BinCount - 1; ++b) {
            left.grow(bins[b].box);
            leftCount += bins[b].count;
            if (leftCount == 0 || leftCount == count) continue;
            double cost = TraversalCost + (leftCount * halfArea(left) + rightCost[b]) / nodeArea;
            if (cost < best.cost) {
                best.axis = axis;
                best.bin = b;
                best.cost = cost;
            }
        }
        if (best.axis >= 0)
            for (int b = 0; b < BinCount; ++b) {
                (b <= best.bin ? best.left : best.right).grow(bins[b].box);
                (b <= best.bin ? best.leftCentroids : best.rightCentroids).grow(bins[b].centroids);
            }
        return best;
    }

    void build(const Range& range, int level) {
        depth = std::max(depth, level);
        int index = int(nodes.size());
        nodes.push_back({});
        int begin = range.begin, end = range.end, count = end - begin;
        BvhNode node{};
        for (int k = 0; k < 3; ++k) { node.lo[k] = range.box.lo[k]; node.hi[k] = range.box.hi[k]; }
        glm::vec3 size = range.centroids.hi - range.centroids.lo;
        int axis = longestAxis(size);
        // Halving by count reaches leaves of maxLeafSize in ceilLog2(count / maxLeafSize)
        // levels; the SAH may split only while a halving from its children would still end
        // within the traversal stack.
        long long leaves = (count + maxLeafSize - 1) / maxLeafSize;
        bool surfaceArea = split == BvhSplit::SurfaceArea && level + 1 + ceilLog2(leaves) <= maxDepth;
        // Bins need a centroid extent whose reciprocal is finite (not 0, nor a denormal).
        if (surfaceArea && count > 1 && std::isfinite(BinCount / size[axis])) {
            SplitChoice choice = count <= BinCount ? bestSweptSplit(range) : bestBinnedSplit(range);
            if (count <= std::min(maxLeafSize, AlwaysLeaf) || (count <= maxLeafSize && !(choice.cost < count)))
                return makeLeaf(index, node, begin, count);
            if (choice.middle >= 0)
                return makeInterior(index, node, choice.axis, measure(begin, choice.middle), measure(choice.middle, end), level);
            if (choice.axis >= 0) {
                float lo = range.centroids.lo[choice.axis], scale = BinCount / size[choice.axis];
                int middle = int(std::partition(references.begin() + begin, references.begin() + end, [&](const Reference& r) {
                                     return binOf(r.centroid()[choice.axis], lo, scale) <= choice.bin;
                                 }) - references.begin());
                return makeInterior(index, node, choice.axis, {begin, middle, choice.left, choice.leftCentroids},
                                    {middle, end, choice.right, choice.rightCentroids}, level);
            }
        } else if (count <= maxLeafSize) {
            return makeLeaf(index, node, begin, count);
        }
        // The median split, also where the SAH has no split (all centroids equal: any
        // halving is as good) or the depth nears the stack's size.
        int middle = begin + count / 2;
        std::nth_element(references.begin() + begin, references.begin() + middle, references.begin() + end,
                         [&](const Reference& a, const Reference& b) { return a.centroid()[axis] < b.centroid()[axis]; });
        makeInterior(index, node, axis, measure(begin, middle), measure(middle, end), level);
    }

    void makeInterior(int index, BvhNode node, int axis, const Range& first, const Range& second, int level) {
        node.count = -1 - axis;
        if (spareThreads > 0 && std::min(first.end - first.begin, second.end - second.begin) >= ParallelMinimum) {
            // The second subtree is built on another thread into its own nodes, appended after the first's.
            std::vector<BvhNode> secondNodes;
            secondNodes.reserve(size_t(second.end - second.begin) + 1);
            int spare = spareThreads - 1;
            Builder other{references, secondNodes, split, maxLeafSize, maxDepth, spare / 2};
            spareThreads = spare - spare / 2;
            std::exception_ptr failure;
            std::thread worker([&] {
                try {
                    other.build(second, level + 1);
                } catch (...) {
                    failure = std::current_exception();
                }
            });
            try {
                build(first, level + 1);
            } catch (...) {
                worker.join();
                throw;
            }
            worker.join();
            if (failure) std::rethrow_exception(failure);
            node.next = int(nodes.size());
            for (BvhNode n : secondNodes) {
                if (n.count < 0) n.next += node.next;
                nodes.push_back(n);
            }
            depth = std::max(depth, other.depth);
        } else {
            build(first, level + 1);
            node.next = int(nodes.size());
            build(second, level + 1);
        }
        nodes[index] = node;
    }

    void makeLeaf(int index, BvhNode node, int begin, int count) {
        node.next = begin;
        node.count = count;
        nodes[index] = node;
    }
};

} // namespace

Bvh buildBvh(const std::vector<Primitive>& primitives, BvhSplit split, int maxLeafSize, int maxDepth) {
    Bvh bvh;
    std::vector<Reference> references(primitives.size());
    for (size_t i = 0; i < primitives.size(); ++i) references[i] = {paddedBounds(primitives[i]), int(i)};
    // SAH leaves hold about two primitives on meshes: one node per primitive, grown if need be.
    bvh.nodes.reserve(primitives.size() + 1);
    maxLeafSize = std::max(1, maxLeafSize);
    // Halving alone needs this many levels; a smaller limit could not be kept.
    maxDepth = std::max(maxDepth, ceilLog2((static_cast<long long>(primitives.size()) + maxLeafSize - 1) / maxLeafSize));
    Builder builder{references, bvh.nodes, split, maxLeafSize, maxDepth, int(std::thread::hardware_concurrency()) - 1};
    builder.build(builder.measure(0, int(references.size())), 0);
    bvh.nodes.shrink_to_fit();
    bvh.depth = builder.depth;
    // The primitives move once, at the end: a gather of independent reads.
    bvh.primitives.resize(primitives.size());
    for (size_t i = 0; i < references.size(); ++i) bvh.primitives[i] = primitives[size_t(references[i].index)];
    return bvh;
}

Bvh buildSceneBvh(const Scene& scene, BvhSplit split) {
    int levelDepth = scene.instances.empty() ? BVH_MAX_DEPTH : BVH_MAX_DEPTH / 2;
    Bvh bvh = buildBvh(scene.primitives, split, 8, levelDepth);
    bvh.topLevelNodes = bvh.nodes.size();
    std::vector<int> roots;
    int meshDepth = 0;
    for (const InstancedMesh& mesh : scene.instancedMeshes) {
        Bvh own = buildBvh(mesh.triangles, split, 8, levelDepth);
        int nodeBase = int(bvh.nodes.size()), primitiveBase = int(bvh.primitives.size());
        roots.push_back(nodeBase);
        for (BvhNode node : own.nodes) {
            node.next += node.count >= 0 ? primitiveBase : nodeBase; // a leaf's first primitive, or the second child
            bvh.nodes.push_back(node);
        }
        bvh.primitives.insert(bvh.primitives.end(), own.primitives.begin(), own.primitives.end());
        meshDepth = std::max(meshDepth, own.depth);
    }
    if (!scene.instances.empty()) bvh.depth += meshDepth + 1; // the instance's box is one more level
    bvh.instances = scene.instances;
    for (Instance& instance : bvh.instances) instance.root = roots[size_t(instance.mesh)];
    return bvh;
}

double surfaceAreaCost(const Bvh& bvh) {
    if (bvh.nodes.empty()) return 0;
    auto area = [&](const BvhNode& n) {
        Box box;
        box.grow(glm::vec3(n.lo[0], n.lo[1], n.lo[2]));
        box.grow(glm::vec3(n.hi[0], n.hi[1], n.hi[2]));
        return halfArea(box);
    };
    double rootArea = std::max(area(bvh.nodes[0]), 1e-300), cost = 0;
    for (const BvhNode& n : bvh.nodes) cost += area(n) / rootArea * (n.count >= 0 ? n.count : TraversalCost);
    return cost;
}

} // namespace ppmcl
