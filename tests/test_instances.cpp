// Instances: copies of a named mesh placed by their own transforms, the mesh stored once and
// traced through a two-level BVH. Each is checked against the same copies given as meshes of
// their own (flattened on the host in double).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>

#include "accel/bvh.h"
#include "film/metrics.h"
#include "render_to_end.h"
#include "scene/scene_loader.h"

namespace ppmcl {
namespace {

using nlohmann::json;

const std::string kRing = std::string(PPMCL_SOURCE_DIR) + "/scenes/tumbler/ring.obj";

// Placements that turn, scale unevenly and move, so that a normal moved by the matrix instead
// of its inverse transpose, or a ray moved by the wrong map, shows.
json placement(int k) {
    return json::array({{{"scale", {1.0 + 0.3 * k, 0.7, 1.2}}},
                        {{"rotate", {{"axis", {0.3, 1, 0.2}}, {"angle", std::fmod(40.0 * k + 15, 360.0)}}}},
                        {{"translate", {-0.12 + 0.11 * k, 0.02, 0.05 * (k % 2)}}}});
}

// The ring on a floor under a point light and a glass-free sky; `copies` placements of it,
// as instances of one named mesh or as meshes of their own.
json ringScene(int copies, bool instanced) {
    json shapes = json::array({{{"type", "quad"}, {"corner", {-0.6, 0, -0.6}}, {"edge1", {0, 0, 1.2}}, {"edge2", {1.2, 0, 0}},
                                {"material", "table"}}});
    for (int k = 0; k < copies; ++k) {
        if (instanced && k > 0) {
            shapes.push_back({{"type", "instance"}, {"mesh", "ring"}, {"transform", placement(k)}});
            continue;
        }
        json mesh = {{"type", "mesh"}, {"file", kRing}, {"material", "gold"}, {"transform", placement(k)}};
        if (instanced) mesh["name"] = "ring";
        shapes.push_back(mesh);
    }
    return {{"camera", {{"eye", {0.0, 0.35, 0.5}}, {"look_at", {0.0, 0.0, 0.0}}, {"up", {0, 1, 0}}, {"fov_y", 40}, {"width", 64u},
                        {"height", 48u}}},
            {"materials",
             {{"table", {{"type", "diffuse"}, {"albedo", {0.7, 0.7, 0.7}}}},
              {"gold", {{"type", "conductor"}, {"metal", "Au"}, {"roughness", 0.2}}}}},
            {"shapes", shapes},
            {"lights", json::array({{{"type", "point"}, {"position", {-0.35, 0.45, -0.3}}, {"intensity", {1.8, 1.7, 1.5}}}})},
            {"render", {{"photons", 300000u}, {"seed", 3u}}}};
}

Scene load(const json& scene) { return parseSceneDocument(scene, "rings.json"); }

TEST(Instances, StoreTheMeshOnceHoweverManyCopies) {
    Scene flat = load(ringScene(1, false));
    Scene many = load(ringScene(1000, true));
    size_t ring = flat.storedTriangleCount();
    EXPECT_EQ(many.instancedMeshes.size(), 1u);
    EXPECT_EQ(many.instances.size(), 1000u);
    EXPECT_EQ(many.storedTriangleCount(), ring);
    EXPECT_EQ(size_t(many.triangleCount()), 1000 * ring);
    // The floor and one box per copy in the top level; the mesh's own tree once.
    EXPECT_EQ(many.primitives.size(), 1001u);
    Bvh bvh = buildSceneBvh(many);
    Bvh one = buildBvh(flat.primitives);
    EXPECT_LT(bvh.primitives.size(), one.primitives.size() + 1001);
    EXPECT_LE(bvh.depth, BVH_STACK_SIZE);
}

// Every ray's closest hit through the two-level tree equals the closest of all the copies'
// triangles placed on the host in double: same distance, same copy, same triangle of the mesh.
TEST(Instances, TwoLevelTraversalFindsTheClosestCopy) {
    const int copies = 40;
    Scene scene = load(ringScene(copies, true));
    Bvh bvh = buildSceneBvh(scene);
    ASSERT_EQ(bvh.instances.size(), size_t(copies));
    const InstancedMesh& mesh = scene.instancedMeshes[0];
    std::mt19937 random(11);
    std::uniform_real_distribution<float> u(-1, 1);
    int hits = 0, compared = 0;
    for (int ray = 0; ray < 3000; ++ray) {
        // From anywhere above the floor toward a point of a random copy's box.
        float3 origin = MAKE_FLOAT3(u(random) * 0.5f, 0.15f + 0.1f * u(random), u(random) * 0.5f);
        const Primitive* box = nullptr;
        for (const Primitive& p : scene.primitives)
            if (p.type == PRIMITIVE_INSTANCE && p.attributes == (ray % copies)) box = &p;
        ASSERT_NE(box, nullptr);
        float3 target = MAKE_FLOAT3(box->a.x + (box->edge1.x - box->a.x) * (0.5f + 0.5f * u(random)),
                                    box->a.y + (box->edge1.y - box->a.y) * (0.5f + 0.5f * u(random)),
                                    box->a.z + (box->edge1.z - box->a.z) * (0.5f + 0.5f * u(random)));
        float3 direction = normalize(target - origin);
        // Brute force: each copy's triangles, the ray moved into the mesh's coordinates in double.
        double best = NO_HIT;
        int bestInstance = -1, bestTriangle = -1;
        for (int i = 0; i < copies; ++i) {
            const Instance& instance = scene.instances[size_t(i)];
            auto row = [&](int r, double x, double y, double z, double w) {
                const float4& m = instance.toObject[r];
                return double(m.x) * x + double(m.y) * y + double(m.z) * z + double(m.w) * w;
            };
            float3 o = MAKE_FLOAT3(row(0, origin.x, origin.y, origin.z, 1), row(1, origin.x, origin.y, origin.z, 1),
                                   row(2, origin.x, origin.y, origin.z, 1));
            float3 d = MAKE_FLOAT3(row(0, direction.x, direction.y, direction.z, 0), row(1, direction.x, direction.y, direction.z, 0),
                                   row(2, direction.x, direction.y, direction.z, 0));
            for (size_t t = 0; t < mesh.triangles.size(); ++t) {
                float hit = intersectPrimitive(&mesh.triangles[t], o, d, 0.0f, NO_HIT);
                if (hit < best) {
                    best = hit;
                    bestInstance = i;
                    bestTriangle = int(t);
                }
            }
        }
        for (const Primitive& p : scene.primitives)
            if (p.type != PRIMITIVE_INSTANCE && intersectPrimitive(&p, origin, direction, 0.0f, NO_HIT) < best) best = NO_HIT; // the floor first: not compared
        int primitive, instance;
        float t = traceRay(bvh.nodes.data(), bvh.primitives.data(), bvh.instances.data(), origin, direction, 0.0f, NO_HIT, 0, &primitive, &instance);
        if (best == NO_HIT) continue;
        ++compared;
        ASSERT_NE(t, NO_HIT) << "ray " << ray;
        hits += instance >= 0;
        EXPECT_NEAR(t, best, 1e-5 * best) << "ray " << ray;
        EXPECT_EQ(instance, bestInstance) << "ray " << ray;
        // The triangle found is one of the mesh's, and a closest one (at an edge two tie).
        ASSERT_GE(primitive, int(bvh.primitives.size() - mesh.triangles.size()));
        const Instance& placed = scene.instances[size_t(instance)];
        auto toObject = [&](float3 v, float w) {
            auto row = [&](int r) { return placed.toObject[r].x * v.x + placed.toObject[r].y * v.y + placed.toObject[r].z * v.z + placed.toObject[r].w * w; };
            return MAKE_FLOAT3(row(0), row(1), row(2));
        };
        float again = intersectPrimitive(&bvh.primitives[size_t(primitive)], toObject(origin, 1), toObject(direction, 0), 0.0f, NO_HIT);
        EXPECT_NEAR(again, best, 1e-5 * best) << "ray " << ray;
        (void)bestTriangle;
    }
    EXPECT_GT(compared, 1000); // enough rays meet a ring for the comparison to mean something
    EXPECT_EQ(hits, compared);
    // An any-hit ray (a shadow ray) sees an instance too.
    int primitive, instance;
    EXPECT_NE(traceRay(bvh.nodes.data(), bvh.primitives.data(), bvh.instances.data(), MAKE_FLOAT3(-0.12f, 0.5f, 0.0f),
                       MAKE_FLOAT3(0, -1, 0), 0.0f, NO_HIT, 1, &primitive, &instance),
              NO_HIT);
}

// On the device: copies of a smooth rough-gold ring as instances render as the same copies as
// meshes of their own (same seed; float rounding of the placements apart).
TEST(Instances, RenderAsTheSameMeshesFlattened) {
    Image flat = testing::renderToEnd(load(ringScene(3, false)));
    Image instanced = testing::renderToEnd(load(ringScene(3, true)));
    ImageError error = compareImages(instanced, flat);
    std::printf("3 rings, instanced against flattened: relMSE %.3g, RMSE %.3g\n", error.relMse, error.rmse);
    // Another seed's image differs by its noise: the instances' by far less.
    json reseeded = ringScene(3, false);
    reseeded["render"]["seed"] = 4u;
    ImageError noise = compareImages(testing::renderToEnd(load(reseeded)), flat);
    std::printf("3 rings, another seed against flattened: relMSE %.3g\n", noise.relMse);
    // Paths that graze a copy diverge with the placements' rounding, and the floor's photons
    // after them: noise, of the same kind as another seed's but less of it. Measured: 1.6e-4
    // against another seed's 5.6e-4 (1.2e-3 before photons were emitted in strata,
    // kernels/emission.h, which left the grazing paths' share as it was; 2.7e-4 with an
    // earlier form of the strata).
    EXPECT_LT(error.relMse, noise.relMse);
    // A negative control: the instances' image differs from one with the copies elsewhere.
    json moved = ringScene(3, true);
    moved["shapes"][3]["transform"] = placement(5);
    ImageError elsewhere = compareImages(testing::renderToEnd(load(moved)), flat);
    EXPECT_GT(elsewhere.relMse, 3 * noise.relMse);
}

std::string errorOf(const json& scene) {
    try {
        load(scene);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

TEST(Instances, BadInstancesAreRefusedByField) {
    json unknown = ringScene(2, true);
    unknown["shapes"][2]["mesh"] = "bunny";
    EXPECT_NE(errorOf(unknown).find("shapes[2].mesh"), std::string::npos) << errorOf(unknown);
    EXPECT_NE(errorOf(unknown).find("\"ring\""), std::string::npos) << errorOf(unknown);

    json missing = ringScene(2, true);
    missing["shapes"][2].erase("mesh");
    EXPECT_NE(errorOf(missing).find("shapes[2].mesh"), std::string::npos) << errorOf(missing);

    json twice = ringScene(2, true);
    json second = twice["shapes"][1];
    twice["shapes"].push_back(second);
    EXPECT_NE(errorOf(twice).find("shapes[3].name"), std::string::npos) << errorOf(twice);

    json emitting = ringScene(2, true);
    emitting["shapes"][1]["emission"] = {1, 1, 1};
    EXPECT_NE(errorOf(emitting).find("shapes[1].emission"), std::string::npos) << errorOf(emitting);

    json extra = ringScene(2, true);
    extra["shapes"][2]["material"] = "table";
    EXPECT_NE(errorOf(extra).find("shapes[2]"), std::string::npos) << errorOf(extra);

    json far = ringScene(2, true);
    far["shapes"][2]["transform"] = {{"translate", {1e16, 0, 0}}};
    EXPECT_NE(errorOf(far).find("shapes[2].transform"), std::string::npos) << errorOf(far);

    json singular = ringScene(2, true);
    singular["shapes"][2]["transform"] = {{"scale", {1, 0, 1}}};
    EXPECT_NE(errorOf(singular).find("shapes[2].transform"), std::string::npos) << errorOf(singular);

    // An instance may come before the mesh it places; a named mesh nobody instances is flattened.
    json early = ringScene(2, true);
    std::swap(early["shapes"][1], early["shapes"][2]);
    EXPECT_EQ(errorOf(early), "");
    json lone = ringScene(1, true);
    EXPECT_TRUE(load(lone).instances.empty());
}

} // namespace
} // namespace ppmcl
