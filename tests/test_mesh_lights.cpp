// Emitting meshes: the loader (one light of all the triangles, cumulative areas), the choice
// of a triangle by area, and the quad light's scene with its emitter written as an OBJ mesh of
// three unequal triangles: shadow rays, photons and eye rays against the integrated irradiance
// and the radiance, as for the quad itself (tests/test_lights.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "area_light_scene.h"
#include "kernels/shared/lights.h"
#include "opencl_fixture.h"
#include "scene/scene_loader.h"
#include "scratch_files.h"

using namespace ppmcl;
using namespace ppmcl::testing;
using nlohmann::json;

namespace {

// The quad light's rectangle, x in [-0.5, 0.5], z in [-0.25, 0.25] at y = 1, as a fan from
// (0.2, 1, -0.25) into three triangles of areas 0.175, 0.25 and 0.075, wound to face -y.
std::string writeEmitterMesh() {
    std::filesystem::path file = freshDirectory("mesh-light") / "emitter.obj";
    std::ofstream out(file);
    out << "v 0.2 1 -0.25\nv -0.5 1 -0.25\nv -0.5 1 0.25\nv 0.5 1 0.25\nv 0.5 1 -0.25\n"
           "f 1 3 2\nf 1 4 3\nf 1 5 4\n";
    return file.string();
}

json meshLightScene(const std::string& direct, const std::string& eye) {
    json scene = quadLightScene(direct, eye);
    scene["shapes"][1] = {{"type", "mesh"}, {"file", writeEmitterMesh()}, {"emission", {10, 10, 10}}};
    return scene;
}

} // namespace

TEST(MeshLights, LoaderMakesOneLightOfAllTheTriangles) {
    Scene scene = parseScene(meshLightScene("rays", "fixed").dump(), "mesh-light.json");
    ASSERT_EQ(scene.lights.size(), 1u);
    const Light& light = scene.lights[0];
    EXPECT_EQ(light.type, LIGHT_MESH);
    EXPECT_EQ(light.isShape, 1);
    EXPECT_NEAR(light.position.w, 0.5, 1e-6); // its area
    EXPECT_NEAR(light.power.y, M_PI * 10 * 0.5, 1e-4);
    ASSERT_EQ(light.triangleCount, 3);
    ASSERT_EQ(scene.emitterTriangles.size(), 3u);
    const double cumulative[3] = {0.175 / 0.5, 0.425 / 0.5, 1};
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(scene.emitterTriangles[size_t(light.firstTriangle + i)].corner.w, cumulative[i], 1e-6);
    EXPECT_EQ(scene.emitterTriangles[2].corner.w, 1.0f) << "the last share is exactly 1";
    int emitters = 0;
    for (const Primitive& p : scene.primitives) emitters += p.emitter == 1;
    EXPECT_EQ(emitters, 3);
    EXPECT_TRUE(scene.hasAreaLight());

    json dark = meshLightScene("rays", "fixed");
    dark["shapes"][1]["emission"] = {0, 0, 0};
    EXPECT_THROW(parseScene(dark.dump(), "mesh-light.json"), SceneError) << "no light at all";
    json negative = meshLightScene("rays", "fixed");
    negative["shapes"][1]["emission"] = {1, -1, 1};
    try {
        parseScene(negative.dump(), "mesh-light.json");
        ADD_FAILURE() << "a negative emission loaded";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("shapes[1].emission: expected 3 components in [0, "), std::string::npos) << e.what();
    }
}

// One number chooses the triangle in proportion to its area and, rescaled, stays uniform.
TEST(MeshLights, ATriangleIsChosenByAreaAndTheNumberStaysUniform) {
    Scene scene = parseScene(meshLightScene("rays", "fixed").dump(), "mesh-light.json");
    const int n = 100000;
    std::vector<int> chosen(3, 0);
    std::vector<int> rescaledBins(10, 0);
    for (int i = 0; i < n; ++i) {
        float u = (i + 0.5f) / n;
        int t = chooseEmitterTriangle(scene.emitterTriangles.data(), &scene.lights[0], &u);
        ASSERT_GE(t, 0);
        ASSERT_LT(t, 3);
        ASSERT_GE(u, 0.0f);
        ASSERT_LT(u, 1.0f);
        ++chosen[size_t(t)];
        ++rescaledBins[size_t(u * 10)];
    }
    const double areas[3] = {0.175, 0.25, 0.075};
    for (int t = 0; t < 3; ++t) EXPECT_NEAR(chosen[size_t(t)] / double(n), areas[t] / 0.5, 1e-4) << "triangle " << t;
    for (int b = 0; b < 10; ++b) EXPECT_NEAR(rescaledBins[size_t(b)] / double(n), 0.1, 1e-3) << "bin " << b;
}

// Shadow rays toward points drawn by area over the mesh: as the quad's, per 8x8 block.
TEST(MeshLights, ShadowRaysGiveTheIntegratedIrradiance) {
    Scene scene = parseScene(meshLightScene("rays", "fixed").dump(), "mesh-light.json");
    Renderer renderer(scene, scene.render, context());
    IntegralAgreement agreement = compareWithTheIntegral(scene, renderToEnd(renderer));
    std::printf("mesh light, shadow rays: mean ratio %.4f, worst 8x8 block %.4f off\n", agreement.meanRatio,
                agreement.worstBlock);
    EXPECT_NEAR(agreement.meanRatio, 1.0, 0.01);
    EXPECT_LT(agreement.worstBlock, 0.03);
}

// Photons alone (no shadow rays) leave the mesh's triangles by area, cosine-weighted.
TEST(MeshLights, PhotonsFromTheMeshGiveTheIntegratedIrradiance) {
    Scene scene = parseScene(meshLightScene("photons", "stochastic").dump(), "mesh-light.json");
    Renderer renderer(scene, scene.render, context());
    double ratio = compareWithTheIntegral(scene, renderToEnd(renderer)).ratioOfSums;
    std::printf("mesh light, photons: ratio of sums %.4f\n", ratio);
    EXPECT_NEAR(ratio, 1.0, 0.03);
}

// Eye rays see L on the mesh's front (its winding's side) and nothing on its back.
TEST(MeshLights, EyeRaysSeeTheWindingsSideOnly) {
    std::filesystem::path directory = freshDirectory("mesh-light-facing");
    std::ofstream(directory / "front.obj") << "v -1 1 -1\nv 1 1 -1\nv 1 1 1\nv -1 1 1\nf 1 2 3\nf 1 3 4\n";
    std::ofstream(directory / "back.obj") << "v -1 1 -1\nv 1 1 -1\nv 1 1 1\nv -1 1 1\nf 1 3 2\nf 1 4 3\n";
    auto mesh = [&](const char* name) {
        return json{{"type", "mesh"}, {"file", (directory / name).string()}, {"emission", {3, 2, 1}}};
    };
    expectSeenFromTheFrontOnly(mesh("front.obj"), mesh("back.obj"));
}
