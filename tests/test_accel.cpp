// The host-built HitPoint kd-tree against brute force, walked by the shared (C++ and OpenCL)
// code (the scene BVH's tests are in test_bvh.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <random>

#include "accel/kdtree.h"
#include "kernels/shared/kdtree.h"

using namespace ppmcl;

static float4 f4(float x, float y, float z, float w = 0) { return float4{x, y, z, w}; }

class HitPointTreeSplits : public testing::TestWithParam<HitPointTreeSplit> {};

TEST_P(HitPointTreeSplits, WalkFindsExactlyTheHitPointsWithinTheirRadius) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0, 1);
    for (int n : {0, 1, 7, 9, 100, 5000}) {
        std::vector<HitPoint> points(n);
        for (int i = 0; i < n; ++i) {
            points[i].position = f4(u(rng), u(rng) * 0.2f, u(rng));
            points[i].pixel = i; // identifies the point after reordering
            points[i].state = 3 * i + 1;
        }
        // Positions that are not finite receive nothing, and must not upset the build.
        if (n == 100) {
            points[3].position.x = NAN;
            points[7].position.z = INFINITY;
            points[8].position = f4(-INFINITY, NAN, INFINITY);
        }
        HitPointTree tree = buildHitPointTree(points, GetParam());
        // Every HitPoint once, in leaf order, with its own position (a NaN as +inf, which no
        // photon comes within a radius of) and its statistics' index in the leaf points.
        std::vector<int> pixels;
        for (int i = 0; i < n; ++i) {
            pixels.push_back(points[i].pixel);
            const float4& leaf = tree.leafPoints()[i];
            const float position[3] = {points[i].position.x, points[i].position.y, points[i].position.z};
            const float stored[3] = {leaf.x, leaf.y, leaf.z};
            for (int k = 0; k < 3; ++k) {
                if (std::isnan(position[k])) {
                    EXPECT_EQ(stored[k], INFINITY) << "point " << points[i].pixel;
                } else {
                    EXPECT_EQ(stored[k], position[k]) << "point " << points[i].pixel;
                }
            }
            EXPECT_EQ(kdLeafState(leaf.w), points[i].state);
            EXPECT_EQ(points[i].state, 3 * points[i].pixel + 1);
        }
        std::sort(pixels.begin(), pixels.end());
        for (int i = 0; i < n; ++i) ASSERT_EQ(pixels[i], i) << "n " << n;
        std::vector<float> radius2(n);
        for (int i = 0; i < n; ++i) radius2[points[i].pixel] = 0.01f * u(rng) * u(rng);
        // Refit on the host, as the device's refit kernels do.
        std::vector<float> maxRadius2(tree.nodes.size(), -1.0f);
        for (int leaf = 0; leaf < tree.leafCount(); ++leaf) {
            const KdNode& node = tree.nodes[tree.firstLeaf() + leaf];
            EXPECT_LE(node.count, 9);
            for (int i = node.first; i < node.first + node.count; ++i)
                maxRadius2[tree.firstLeaf() + leaf] = std::max(maxRadius2[tree.firstLeaf() + leaf], radius2[points[i].pixel]);
        }
        for (int node = tree.firstLeaf() - 1; node >= 0; --node)
            maxRadius2[node] = std::max(maxRadius2[2 * node + 1], maxRadius2[2 * node + 2]);
        for (int q = 0; q < 300; ++q) {
            float3 p = MAKE_FLOAT3(u(rng) * 1.2f - 0.1f, u(rng) * 0.2f, u(rng) * 1.2f - 0.1f);
            std::vector<int> expected, found;
            for (const HitPoint& h : points) {
                float3 d = p - XYZ(h.position);
                if (dot(d, d) <= radius2[h.pixel]) expected.push_back(h.pixel);
            }
            for (int leaf = kdFindLeaf(0, p, tree.nodes.data(), maxRadius2.data(), tree.firstLeaf()); leaf >= 0;
                 leaf = kdFindLeaf(kdSkipSubtree(leaf), p, tree.nodes.data(), maxRadius2.data(), tree.firstLeaf()))
                for (int i = tree.nodes[leaf].first; i < tree.nodes[leaf].first + tree.nodes[leaf].count; ++i) {
                    float3 d = p - XYZ(points[i].position);
                    if (dot(d, d) <= radius2[points[i].pixel]) found.push_back(points[i].pixel);
                }
            std::sort(expected.begin(), expected.end());
            std::sort(found.begin(), found.end());
            ASSERT_EQ(found, expected) << "n " << n << " query " << q;
        }
    }
}

// The builder reuses its memory (every SPPM iteration): a tree built after a larger one is
// the tree a fresh builder makes, to the byte.
TEST_P(HitPointTreeSplits, ReusedBuilderMakesTheFreshTree) {
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> u(-1, 1);
    auto cloud = [&](int n) {
        std::vector<HitPoint> points(n);
        for (int i = 0; i < n; ++i) {
            points[i].position = f4(u(rng), u(rng) * 0.1f, u(rng));
            points[i].state = i;
        }
        return points;
    };
    HitPointTreeBuilder builder;
    HitPointTree reused;
    std::vector<HitPoint> large = cloud(70001);
    builder.build(large, reused, GetParam());
    for (int n : {101, 0, 7}) {
        std::vector<HitPoint> small = cloud(n), copy = small;
        builder.build(small, reused, GetParam());
        HitPointTree fresh = buildHitPointTree(copy, GetParam());
        EXPECT_TRUE(reused == fresh) << "n " << n;
    }
}

INSTANTIATE_TEST_SUITE_P(Splits, HitPointTreeSplits, testing::Values(HitPointTreeSplit::Median, HitPointTreeSplit::Morton),
                         [](const testing::TestParamInfo<HitPointTreeSplit>& info) {
                             return info.param == HitPointTreeSplit::Median ? "Median" : "Morton";
                         });

// Nodes the walk tests per query, on a floor and a wall seen by a 640x480 camera, radius 0.02
// (a few HitPoint spacings), with every radius the same.
static double nodesTestedPerQuery(HitPointTreeSplit split) {
    std::vector<HitPoint> points;
    for (int y = 0; y < 480; ++y)
        for (int x = 0; x < 640; ++x) {
            HitPoint h{};
            h.position = y < 200 ? f4((x - 320) / 40.0f, (200 - y) / 30.0f, 10) : f4((x - 320) / 40.0f, 0, (y - 100) / 20.0f * (1 + y / 480.0f));
            points.push_back(h);
        }
    HitPointTree tree = buildHitPointTree(points, split);
    const float radius = 0.02f;
    std::vector<float> maxRadius2(tree.nodes.size(), radius * radius);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-radius, radius);
    size_t tested = 0;
    const int queries = 5000;
    for (int q = 0; q < queries; ++q) {
        const float4& h = points[rng() % points.size()].position;
        float3 p = MAKE_FLOAT3(h.x + u(rng), h.y, h.z + u(rng));
        for (int node = 0; node >= 0; ++tested) {
            if (pointBoxDistance2(p, tree.nodes[node].lo, tree.nodes[node].hi) > maxRadius2[node])
                node = kdSkipSubtree(node);
            else if (node >= tree.firstLeaf())
                node = kdSkipSubtree(node);
            else
                node = 2 * node + 1;
        }
    }
    return double(tested) / queries;
}

// kdSkipSubtree's closed form against its definition: climb while the node is a right child
// (even, numbered from 0), then step to the right sibling; past the root the walk is over.
TEST(HitPointTree, SkipSubtreeStepsToTheNextSubtreeInWalkOrder) {
    auto climbing = [](int node) {
        while (node != 0 && node % 2 == 0) node = (node - 1) / 2;
        return node == 0 ? -1 : node + 1;
    };
    for (int node = 0; node < (1 << 22) - 1; ++node) ASSERT_EQ(kdSkipSubtree(node), climbing(node)) << "node " << node;
    // Deeper trees, to the deepest whose node count (2 << depth) - 1 is an int.
    for (int depth = 22; depth <= 29; ++depth) {
        int first = (1 << depth) - 1, last = (2 << depth) - 2;
        for (int node : {first, first + 1, first + 2, last - 1, last}) ASSERT_EQ(kdSkipSubtree(node), climbing(node)) << "node " << node;
    }
}

// The median split keeps boxes compact where the Morton curve's runs straddle its quadrants:
// measured 39 nodes a query against 115 (docs/benchmarks.md, "Fifth round").
TEST(HitPointTree, MedianSplitWalkTestsFewerNodes) {
    double median = nodesTestedPerQuery(HitPointTreeSplit::Median), morton = nodesTestedPerQuery(HitPointTreeSplit::Morton);
    std::printf("nodes tested a query: median split %.1f, Morton %.1f\n", median, morton);
    EXPECT_LT(median, 0.7 * morton) << "median " << median << ", Morton " << morton;
    EXPECT_LT(median, 45.0);
}

// A stochastic eye pass splits at medians only once a photon pass has been measured at 8 or
// more times the Morton build it would lengthen.
TEST(HitPointTree, StochasticPassesSplitAtMediansWherePhotonPassesAreLong) {
    EXPECT_EQ(stochasticTreeSplit(0, 0), HitPointTreeSplit::Morton);     // first iteration: nothing measured
    EXPECT_EQ(stochasticTreeSplit(1.0, 0), HitPointTreeSplit::Morton);   // no Morton build timed yet
    EXPECT_EQ(stochasticTreeSplit(0.041, 0.019), HitPointTreeSplit::Morton); // sphere.json's iterations
    EXPECT_EQ(stochasticTreeSplit(0.524, 0.038), HitPointTreeSplit::Median); // room.json's
    EXPECT_EQ(stochasticTreeSplit(0.08, 0.01), HitPointTreeSplit::Median);
    EXPECT_EQ(stochasticTreeSplit(0.0799, 0.01), HitPointTreeSplit::Morton);
}
