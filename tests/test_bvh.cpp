// The SAH scene BVH (host/accel/bvh.cpp) against brute force, its structure, its depth on
// degenerate inputs (and the fallback that bounds it by the device's traversal stack), and its
// cost against the median split it replaced. Traversal is the shared (C++ and OpenCL) code.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "accel/bvh.h"
#include "kernels/shared/geometry.h"

using namespace ppmcl;

namespace {

float4 f4(float x, float y, float z, float w = 0) { return float4{x, y, z, w}; }

// `material` carries each primitive's input index, so it can be found after the reordering.
Primitive triangle(int index, float3 a, float3 edge1, float3 edge2) {
    Primitive p{};
    p.type = PRIMITIVE_TRIANGLE;
    p.material = index;
    p.a = f4(a.x, a.y, a.z);
    p.edge1 = f4(edge1.x, edge1.y, edge1.z);
    p.edge2 = f4(edge2.x, edge2.y, edge2.z);
    return p;
}

Primitive sphere(int index, float3 centre, float radius) {
    Primitive p{};
    p.type = PRIMITIVE_SPHERE;
    p.material = index;
    p.a = f4(centre.x, centre.y, centre.z, radius);
    return p;
}

// Triangles of sizes spread over three decades, anywhere in a 10 m box.
std::vector<Primitive> triangleSoup(std::mt19937& rng, int n) {
    std::uniform_real_distribution<float> u(-5, 5), exponent(-2.5f, 0.5f);
    std::vector<Primitive> primitives;
    for (int i = 0; i < n; ++i) {
        float size = std::pow(10.0f, exponent(rng));
        primitives.push_back(triangle(i, MAKE_FLOAT3(u(rng), u(rng), u(rng)), MAKE_FLOAT3(u(rng), u(rng), u(rng)) * (size / 5),
                                      MAKE_FLOAT3(u(rng), u(rng), u(rng)) * (size / 5)));
    }
    return primitives;
}

// Spheres, quads and triangles, with a few large walls among small shapes.
std::vector<Primitive> shapeMix(std::mt19937& rng, int n) {
    std::uniform_real_distribution<float> u(-5, 5), r(0.05f, 0.6f);
    std::vector<Primitive> primitives;
    for (int i = 0; i < n; ++i) {
        float scale = i % 37 == 0 ? 20.0f : 1.0f;
        if (i % 3 == 0) {
            primitives.push_back(sphere(i, MAKE_FLOAT3(u(rng), u(rng), u(rng)), r(rng) * scale));
            continue;
        }
        Primitive p = triangle(i, MAKE_FLOAT3(u(rng), u(rng), u(rng)), MAKE_FLOAT3(r(rng), r(rng), -r(rng)) * scale,
                               MAKE_FLOAT3(-r(rng), r(rng), r(rng)) * scale);
        if (i % 3 == 1) p.type = PRIMITIVE_QUAD;
        primitives.push_back(p);
    }
    return primitives;
}

// Walks the flattened tree: the layout the traversal assumes (first child right after its
// parent, children's boxes inside the parent's, leaves tiling the primitives in order) and
// the deepest leaf, counted here rather than taken from the builder.
int checkStructure(const Bvh& bvh, int maxLeafSize) {
    int deepest = 0, covered = 0;
    std::function<void(int, int)> visit = [&](int node, int level) {
        const BvhNode& n = bvh.nodes.at(node);
        deepest = std::max(deepest, level);
        if (n.count >= 0) {
            EXPECT_EQ(n.next, covered) << "leaf " << node << " out of order";
            EXPECT_LE(n.count, maxLeafSize) << "leaf " << node;
            EXPECT_TRUE(n.count > 0 || bvh.primitives.empty()) << "empty leaf " << node;
            covered = n.next + n.count;
            return;
        }
        EXPECT_GE(n.count, -3) << "interior node " << node << " names no axis";
        for (int child : {node + 1, n.next}) {
            for (int k = 0; k < 3; ++k) {
                EXPECT_GE(bvh.nodes.at(child).lo[k], n.lo[k]) << "child " << child << " leaves its parent " << node;
                EXPECT_LE(bvh.nodes.at(child).hi[k], n.hi[k]) << "child " << child << " leaves its parent " << node;
            }
            visit(child, level + 1);
        }
    };
    visit(0, 0);
    EXPECT_EQ(covered, int(bvh.primitives.size()));
    EXPECT_EQ(bvh.depth, deepest);
    return deepest;
}

void expectEachPrimitiveOnce(const Bvh& bvh, size_t n) {
    ASSERT_EQ(bvh.primitives.size(), n);
    std::vector<int> seen(n, 0);
    for (const Primitive& p : bvh.primitives) ++seen.at(size_t(p.material));
    EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), long(n));
}

// Rays from anywhere in the scene's box, half of them aimed at a primitive: the nearest hit
// (distance and primitive) and any-hit's verdict must be brute force's. Returns the hits.
int expectBruteForceHits(const std::vector<Primitive>& primitives, const Bvh& bvh, std::mt19937& rng, int rays, float reach) {
    std::uniform_real_distribution<float> u(-1, 1);
    int hits = 0;
    for (int ray = 0; ray < rays; ++ray) {
        float3 origin = MAKE_FLOAT3(u(rng), u(rng), u(rng)) * reach;
        float3 direction = MAKE_FLOAT3(u(rng), u(rng), u(rng));
        if (ray % 2 == 0) {
            const Primitive& aim = primitives[rng() % primitives.size()];
            direction = XYZ(aim.a) + (XYZ(aim.edge1) + XYZ(aim.edge2)) * 0.3f - origin;
        }
        if (!(length(direction) > 0)) continue;
        direction = normalize(direction);
        float best = NO_HIT;
        int bestIndex = -1;
        for (const Primitive& p : primitives) {
            float t = intersectPrimitive(&p, origin, direction, 1e-4f, NO_HIT);
            if (t < best) { best = t; bestIndex = p.material; }
        }
        int index, instanceMet;
        float t = traceRay(bvh.nodes.data(), bvh.primitives.data(), bvh.instances.data(), origin, direction, 1e-4f, NO_HIT, 0, &index, &instanceMet);
        if (t != best) {
            ADD_FAILURE() << "ray " << ray << ": t " << t << ", brute force " << best;
            return hits;
        }
        if (best == NO_HIT) {
            EXPECT_EQ(index, -1);
            continue;
        }
        ++hits;
        // Equal distances to two primitives may pick either: only a different distance is wrong.
        const Primitive& found = bvh.primitives.at(size_t(index));
        if (found.material != bestIndex) {
            EXPECT_EQ(intersectPrimitive(&found, origin, direction, 1e-4f, NO_HIT), best) << "ray " << ray;
        }
        EXPECT_NE(traceRay(bvh.nodes.data(), bvh.primitives.data(), bvh.instances.data(), origin, direction, 1e-4f, NO_HIT, 1, &index, &instanceMet), NO_HIT);
    }
    return hits;
}

} // namespace

TEST(SahBvh, NearestHitsMatchBruteForceOnTriangleSoups) {
    std::mt19937 rng(11);
    for (int n : {1, 2, 9, 100, 3000}) {
        std::vector<Primitive> primitives = triangleSoup(rng, n);
        Bvh bvh = buildBvh(primitives);
        expectEachPrimitiveOnce(bvh, primitives.size());
        checkStructure(bvh, 8);
        int hits = expectBruteForceHits(primitives, bvh, rng, 1000, 6);
        EXPECT_GT(hits, 100) << n << " triangles: the rays must hit, not only miss";
    }
}

TEST(SahBvh, NearestHitsMatchBruteForceOnSpheresQuadsAndTriangles) {
    std::mt19937 rng(12);
    for (int leafSize : {1, 4, 8}) {
        std::vector<Primitive> primitives = shapeMix(rng, 1500);
        Bvh bvh = buildBvh(primitives, BvhSplit::SurfaceArea, leafSize);
        expectEachPrimitiveOnce(bvh, primitives.size());
        checkStructure(bvh, leafSize);
        EXPECT_GT(expectBruteForceHits(primitives, bvh, rng, 1500, 6), 500);
    }
}

TEST(SahBvh, NoPrimitivesMakeOneEmptyLeafThatNothingHits) {
    Bvh bvh = buildBvh({});
    ASSERT_EQ(bvh.nodes.size(), 1u);
    checkStructure(bvh, 8);
    int index, instanceMet;
    EXPECT_EQ(traceRay(bvh.nodes.data(), bvh.primitives.data(), bvh.instances.data(), MAKE_FLOAT3(0, 0, 0), MAKE_FLOAT3(0, 0, 1), 0.0f, NO_HIT, 0, &index, &instanceMet), NO_HIT);
    EXPECT_EQ(index, -1);
}

TEST(SahBvh, MedianSplitStillMatchesBruteForce) {
    std::mt19937 rng(13);
    std::vector<Primitive> primitives = shapeMix(rng, 1000);
    Bvh bvh = buildBvh(primitives, BvhSplit::Median);
    expectEachPrimitiveOnce(bvh, primitives.size());
    checkStructure(bvh, 8);
    EXPECT_GT(expectBruteForceHits(primitives, bvh, rng, 1000, 6), 300);
}

// Inputs that drive a pure SAH build deep: one centroid for everything, nested shapes over
// tens of decades of size (the SAH splits a few sizes off per level), a million triangles on
// a line. Every tree must stay within the device's traversal stack (which drops the nodes it
// cannot push); a tighter limit shows the fallback (halving by count) at work, since the
// binned SAH alone stays under 64 levels even on the nested triangles (47 levels unbounded).
TEST(SahBvh, DepthStaysWithinTheTraversalStackOnDegenerateInputs) {
    std::mt19937 rng(14);
    struct Input {
        const char* what;
        std::vector<Primitive> primitives;
        int rays; // brute force comparisons; 0 where the sizes are below float's resolution at the rays' origins
    };
    std::vector<Input> inputs;
    {
        std::vector<Primitive> same;
        for (int i = 0; i < 20000; ++i) same.push_back(triangle(i, MAKE_FLOAT3(0, 0, 0), MAKE_FLOAT3(1, 0, 0), MAKE_FLOAT3(0, 1, 0)));
        inputs.push_back({"identical triangles", same, 100});
    }
    {
        std::vector<Primitive> nested;
        for (int i = 0; i < 5000; ++i) nested.push_back(sphere(i, MAKE_FLOAT3(1, 2, 3), 1e-3f * std::pow(1e9f, i / 4999.0f)));
        inputs.push_back({"nested spheres, radii 1e-3 to 1e6", nested, 0});
    }
    {
        // Eight triangles at each size 2^(-k / 8), k < 960: sharing a corner, 36 decades.
        std::vector<Primitive> nested;
        for (int k = 0; k < 960; ++k)
            for (int j = 0; j < 8; ++j) {
                float size = std::exp2(-k / 8.0f);
                nested.push_back(triangle(int(nested.size()), MAKE_FLOAT3(0, 0, 0), MAKE_FLOAT3(2, 1, 0) * size,
                                          MAKE_FLOAT3(0, 1, 1 + j * 0.01f) * size));
            }
        inputs.push_back({"nested triangles", nested, 0});
    }
    {
        std::vector<Primitive> million;
        std::uniform_real_distribution<float> exponent(-4, 2);
        for (int i = 0; i < 1000000; ++i) {
            float size = std::pow(10.0f, exponent(rng));
            million.push_back(triangle(i, MAKE_FLOAT3(i * 1e-3f, 0, 0), MAKE_FLOAT3(size, 0, 0), MAKE_FLOAT3(0, size, 0)));
        }
        inputs.push_back({"a million triangles on a line, sizes 1e-4 to 100", million, 30});
    }
    for (const Input& input : inputs) {
        Bvh bvh = buildBvh(input.primitives);
        expectEachPrimitiveOnce(bvh, input.primitives.size());
        EXPECT_LE(checkStructure(bvh, 8), BVH_MAX_DEPTH) << input.what;
        if (input.rays > 0) expectBruteForceHits(input.primitives, bvh, rng, input.rays, 2);
        Bvh limited = buildBvh(input.primitives, BvhSplit::SurfaceArea, 8, 24);
        expectEachPrimitiveOnce(limited, input.primitives.size());
        EXPECT_LE(checkStructure(limited, 8), 24) << input.what;
    }
    EXPECT_GT(buildBvh(inputs[2].primitives, BvhSplit::SurfaceArea, 8, 100000).depth, 40);
    // The trees the fallback shapes find the same hits.
    std::vector<Primitive> mix = shapeMix(rng, 3000);
    Bvh shallow = buildBvh(mix, BvhSplit::SurfaceArea, 8, 12);
    EXPECT_LE(checkStructure(shallow, 8), 12);
    EXPECT_GT(expectBruteForceHits(mix, shallow, rng, 1000, 6), 300);
}

// Most triangles in a small cluster in one corner, a few spread over the whole box: the median
// split cuts the cluster in half at every level and leaves the sparse ones in huge boxes; the
// SAH isolates the cluster first.
TEST(SahBvh, CostsLessThanTheMedianSplitOnASkewedScene) {
    std::mt19937 rng(15);
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<Primitive> primitives;
    for (int i = 0; i < 20000; ++i) {
        bool clustered = i % 50 != 0;
        float3 at = clustered ? MAKE_FLOAT3(u(rng), u(rng), u(rng)) * 0.5f : MAKE_FLOAT3(u(rng), u(rng), u(rng)) * 100.0f;
        float size = clustered ? 0.01f : 0.5f;
        primitives.push_back(triangle(i, at, MAKE_FLOAT3(u(rng), u(rng), 0) * size, MAKE_FLOAT3(0, u(rng), u(rng)) * size));
    }
    double surfaceArea = surfaceAreaCost(buildBvh(primitives, BvhSplit::SurfaceArea));
    double median = surfaceAreaCost(buildBvh(primitives, BvhSplit::Median));
    EXPECT_GT(surfaceArea, 0);
    EXPECT_LT(surfaceArea, 0.8 * median) << "SAH " << surfaceArea << ", median " << median;
}
