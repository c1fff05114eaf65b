// The host-built HitPoint kd-tree against brute force, walked by the shared (C++ and OpenCL)
// code (the scene BVH's tests are in test_bvh.cpp).
#include <gtest/gtest.h>

#include <random>

#include "accel/kdtree.h"
#include "kernels/shared/kdtree.h"

using namespace ppmcl;

static float4 f4(float x, float y, float z, float w = 0) { return float4{x, y, z, w}; }

TEST(HitPointTree, WalkFindsExactlyTheHitPointsWithinTheirRadius) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0, 1);
    for (int n : {0, 1, 7, 100, 5000}) {
        std::vector<HitPoint> points(n);
        for (int i = 0; i < n; ++i) {
            points[i].position = f4(u(rng), u(rng) * 0.2f, u(rng));
            points[i].pixel = i; // identifies the point after reordering
        }
        HitPointTree tree = buildHitPointTree(points);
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
