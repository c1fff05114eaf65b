// Emitting shapes (quad and sphere area lights): the loader, and renders against irradiance integrated on
// the host in double, by shadow rays and by photons alone, and the emitter as eye rays see it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "opencl_fixture.h"
#include "render/renderer.h"
#include "scene/scene_loader.h"

using namespace ppmcl;
using namespace ppmcl::testing;
using nlohmann::json;

namespace {

// A floor (albedo 0.5) under a 1 m x 0.5 m quad at height 1 emitting radiance 10 downward
// (edge1 x edge2 = -y). The camera, at 0.9 m, looks down at the floor; the emitter is behind it.
json quadLightScene(const std::string& direct, const std::string& eye) {
    json scene = json::parse(R"({
      "camera": {"eye": [0, 0.9, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 60, "width": 32, "height": 32},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
      "shapes": [{"type": "quad", "corner": [-5, 0, -5], "edge1": [0, 0, 10], "edge2": [10, 0, 0], "material": "floor"},
                 {"type": "quad", "corner": [-0.5, 1, -0.25], "edge1": [1, 0, 0], "edge2": [0, 0, 0.5], "emission": [10, 10, 10]}]})");
    scene["render"] = {{"photons", 2000000}, {"initial_radius", 0.05}, {"direct", direct}, {"eye", eye}};
    return scene;
}

// E at a floor point from the quad: the integral of L cos cos' / d^2 over its area, by the
// midpoint rule on 256 x 128 cells in double (the integrand is smooth: 1e-5 here).
double quadIrradiance(double x, double z) {
    const int nx = 256, nz = 128;
    double sum = 0, cell = (1.0 / nx) * (0.5 / nz);
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < nz; ++j) {
            double px = -0.5 + (i + 0.5) / nx, pz = -0.25 + 0.5 * (j + 0.5) / nz;
            double dx = px - x, dy = 1.0, dz = pz - z, d2 = dx * dx + dy * dy + dz * dz;
            sum += 10.0 * (dy * dy / d2) / d2 * cell; // cos at the floor = cos at the light = dy / d
        }
    return sum;
}

Image renderScene(Renderer& renderer) {
    renderer.begin();
    while (renderer.step(0) > 0) {
    }
    return renderer.snapshot();
}

// Pixel (x, y)'s floor point through its centre (fixed eye pass): the camera looks straight down.
void floorPoint(const Scene& scene, int x, int y, double* px, double* pz) {
    double t = std::tan(scene.camera.fovY * M_PI / 360);
    double ndcX = 2 * (x + 0.5) / scene.camera.width - 1, ndcY = 1 - 2 * (y + 0.5) / scene.camera.height;
    // right = forward x up = (0,-1,0) x (0,0,-1) = (1, 0, 0); up on the image is -z.
    *px = 0.9 * t * ndcX;
    *pz = -0.9 * t * ndcY;
}

} // namespace

TEST(QuadLights, LoaderMakesALightOfTheEmittingQuad) {
    Scene scene = parseScene(quadLightScene("rays", "fixed").dump(), "quad-light.json");
    ASSERT_EQ(scene.lights.size(), 1u) << "no \"lights\" array: the emitting quad lights the scene";
    const Light& light = scene.lights[0];
    EXPECT_EQ(light.type, LIGHT_QUAD);
    EXPECT_FLOAT_EQ(light.radiance.x, 10.0f);
    EXPECT_NEAR(light.power.x, M_PI * 10 * 0.5, 1e-4); // pi L A
    int emitters = 0;
    for (const Primitive& p : scene.primitives) emitters += p.emitter > 0;
    EXPECT_EQ(emitters, 1);
    EXPECT_EQ(scene.materials[scene.primitives[1].material].color.x, 0.0f) << "a pure emitter is black";

    auto errorOf = [](json edited) {
        try {
            parseScene(edited.dump(), "quad-light.json");
        } catch (const SceneError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    json base = quadLightScene("rays", "fixed");
    json mesh = base;
    mesh["shapes"][1] = json::parse(R"({"type": "mesh", "file": "x.obj", "emission": [1, 1, 1]})");
    EXPECT_NE(errorOf(mesh).find("shapes[1].emission: expected a sphere or a quad"), std::string::npos) << errorOf(mesh);
    json negative = base;
    negative["shapes"][1]["emission"] = {1, -1, 1};
    EXPECT_NE(errorOf(negative).find("shapes[1].emission: expected 3 components in [0, "), std::string::npos) << errorOf(negative);
    json dark = base;
    dark["shapes"][1]["emission"] = {0, 0, 0};
    EXPECT_NE(errorOf(dark).find("lights"), std::string::npos) << "no light at all must be refused: " << errorOf(dark);
    json noMaterial = base;
    noMaterial["shapes"][0].erase("material");
    EXPECT_NE(errorOf(noMaterial).find("shapes[0].material: missing"), std::string::npos) << errorOf(noMaterial);
}

// Direct light by shadow rays toward uniform points of the quad, fixed eye pass: each pixel
// against the host's integral. Measured: mean ratio 1.000x, worst 8x8 block within x %.
TEST(QuadLights, ShadowRaysGiveTheIntegratedIrradiance) {
    Scene scene = parseScene(quadLightScene("rays", "fixed").dump(), "quad-light.json");
    Renderer renderer(scene, scene.render, context());
    Image image = renderScene(renderer);
    double sum = 0;
    int count = 0;
    double worstBlock = 0;
    for (int by = 0; by < 4; ++by)
        for (int bx = 0; bx < 4; ++bx) {
            double blockSum = 0;
            for (int y = by * 8; y < by * 8 + 8; ++y)
                for (int x = bx * 8; x < bx * 8 + 8; ++x) {
                    double px, pz;
                    floorPoint(scene, x, y, &px, &pz);
                    double expected = 0.5 / M_PI * quadIrradiance(px, pz);
                    double ratio = image.pixel(x, y)[0] / expected;
                    blockSum += ratio;
                    sum += ratio;
                    ++count;
                }
            worstBlock = std::max(worstBlock, std::fabs(blockSum / 64 - 1));
        }
    std::printf("shadow rays: mean ratio to the integral %.4f, worst 8x8 block %.4f off\n", sum / count, worstBlock);
    EXPECT_NEAR(sum / count, 1.0, 0.01);
    EXPECT_LT(worstBlock, 0.03);
}

// No shadow rays: the floor's light is what photons leaving the quad (uniform points,
// cosine-weighted directions, flux pi L A / N) deposit. Stochastic eye pass.
TEST(QuadLights, PhotonsFromTheQuadGiveTheIntegratedIrradiance) {
    Scene scene = parseScene(quadLightScene("photons", "stochastic").dump(), "quad-light.json");
    Renderer renderer(scene, scene.render, context());
    Image image = renderScene(renderer);
    double sum = 0, expectedSum = 0;
    for (int y = 4; y < 28; ++y)
        for (int x = 4; x < 28; ++x) {
            double px, pz;
            floorPoint(scene, x, y, &px, &pz);
            sum += image.pixel(x, y)[0];
            expectedSum += 0.5 / M_PI * quadIrradiance(px, pz);
        }
    std::printf("photons: ratio of sums to the integral %.4f\n", sum / expectedSum);
    EXPECT_NEAR(sum / expectedSum, 1.0, 0.03);
}

// Eye rays see the emitter's radiance from its front and nothing from its back.
TEST(QuadLights, EyeRaysSeeTheEmittingSideOnly) {
    for (bool front : {true, false}) {
        json scene = json::parse(R"({
          "camera": {"eye": [0, 0, 0], "look_at": [0, 1, 0], "up": [0, 0, -1], "fov_y": 10, "width": 8, "height": 8},
          "materials": {"grey": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
          "shapes": [{"type": "quad", "corner": [-1, 1, -1], "edge1": [2, 0, 0], "edge2": [0, 0, 2], "emission": [3, 2, 1]},
                     {"type": "quad", "corner": [-50, -5, -50], "edge1": [0, 0, 100], "edge2": [100, 0, 0], "material": "grey"}],
          "render": {"photons": 10000, "eye": "fixed"}})");
        // edge1 x edge2 = -y faces the camera below; swapped, +y faces away from it.
        if (!front) scene["shapes"][0]["edge1"] = {0, 0, 2}, scene["shapes"][0]["edge2"] = {2, 0, 0};
        Scene parsed = parseScene(scene.dump(), "facing.json");
        Renderer renderer(parsed, parsed.render, context());
        Image image = renderScene(renderer);
        for (int i = 0; i < 64; ++i) {
            const float* pixel = &image.rgb[3 * size_t(i)];
            if (front) {
                EXPECT_FLOAT_EQ(pixel[0], 3.0f) << "pixel " << i;
                EXPECT_FLOAT_EQ(pixel[2], 1.0f) << "pixel " << i;
            } else {
                EXPECT_EQ(pixel[0], 0.0f) << "pixel " << i << ": its back emits nothing and reflects nothing";
            }
        }
    }
}

// The Cornell box (scenes/cornell-box.json) lights itself through its quad alone: the image
// is finite, lit, and its red and green walls bleed onto the white ones.
TEST(QuadLights, CornellBoxRendersWithItsCeilingLight) {
    Scene scene = loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/cornell-box.json");
    scene.camera.width = scene.camera.height = 64;
    scene.render.photons = 400'000;
    Renderer renderer(scene, scene.render, context());
    Image image = renderScene(renderer);
    double red = 0, green = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const float* p = image.pixel(x, y);
            for (int c = 0; c < 3; ++c) ASSERT_TRUE(std::isfinite(p[c]) && p[c] >= 0) << x << "," << y;
            if (x < 6) red += p[0] - p[1];    // left wall: red
            if (x >= 58) green += p[1] - p[0]; // right wall: green
        }
    EXPECT_GT(red, 0.0);
    EXPECT_GT(green, 0.0);
    const float* lightPixel = image.pixel(32, 9); // the light, seen from below (rows 8-10, columns 27-37)
    EXPECT_GT(lightPixel[0], 1.0f);
}

namespace {

// A floor (albedo 0.5) under an emitting sphere (radiance 10, radius 0.3, centre 1 m up), with a
// point light 3 m up whose light the sphere blocks: the camera, 0.6 m up, looks down between
// them (fov 100 degrees: the sphere's shadow, 0.455 m across, and light around it).
json sphereShapeScene(const std::string& direct, const std::string& eye) {
    json scene = json::parse(R"({
      "camera": {"eye": [0, 0.6, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 100, "width": 32, "height": 32},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
      "shapes": [{"type": "quad", "corner": [-5, 0, -5], "edge1": [0, 0, 10], "edge2": [10, 0, 0], "material": "floor"},
                 {"type": "sphere", "center": [0, 1, 0], "radius": 0.3, "emission": [10, 10, 10]}],
      "lights": [{"type": "point", "position": [0, 3, 0], "intensity": [2, 2, 2]}]})");
    scene["render"] = {{"photons", 2000000}, {"initial_radius", 0.03}, {"direct", direct}, {"eye", eye}};
    return scene;
}

// E at floor point (x, 0, z): the sphere's pi L (r / d)^2 cos(beta) (exact for a sphere above
// the horizon), plus the point light's I cos / d^2 where the segment to it misses the sphere.
// *nearShadowEdge: the segment passes within 2 cm of the sphere's silhouette.
double sphereShapeIrradiance(double x, double z, bool* nearShadowEdge, bool* shadowed = nullptr) {
    double d2 = x * x + 1 + z * z;
    double sphere = M_PI * 10 * (0.09 / d2) * (1 / std::sqrt(d2));
    // Closest approach of the segment from (x, 0, z) to (0, 3, 0) to the centre (0, 1, 0).
    double dx = -x, dy = 3, dz = -z, length2 = dx * dx + dy * dy + dz * dz;
    double t = std::clamp((x * x + dy + z * z) / length2, 0.0, 1.0); // (centre - point) . (light - point)
    double cx = x + t * dx, cy = t * dy - 1, cz = z + t * dz;
    double miss = std::sqrt(cx * cx + cy * cy + cz * cz);
    *nearShadowEdge = std::fabs(miss - 0.3) < 0.02;
    if (shadowed) *shadowed = miss <= 0.3;
    double light = miss > 0.3 ? 2 * (3 / std::sqrt(length2)) / length2 : 0;
    return sphere + light;
}

void sphereFloorPoint(const Scene& scene, int x, int y, double* px, double* pz) {
    double t = std::tan(scene.camera.fovY * M_PI / 360);
    *px = 0.6 * t * (2 * (x + 0.5) / scene.camera.width - 1);
    *pz = -0.6 * t * (1 - 2 * (y + 0.5) / scene.camera.height);
}

} // namespace

TEST(SphereShapeLights, LoaderMakesABlockingLightOfTheEmittingSphere) {
    Scene scene = parseScene(sphereShapeScene("rays", "fixed").dump(), "sphere-shape.json");
    ASSERT_EQ(scene.lights.size(), 2u);
    const Light* sphere = scene.lights[0].type == LIGHT_SPHERE ? &scene.lights[0] : &scene.lights[1];
    EXPECT_EQ(sphere->isShape, 1);
    EXPECT_FLOAT_EQ(sphere->radiance.y, 10.0f);
    EXPECT_NEAR(sphere->power.y, M_PI * 10 * 4 * M_PI * 0.09, 1e-3); // pi L A
    EXPECT_TRUE(scene.hasEmittingShape());
}

// Shadow rays, fixed eye pass: every pixel against the closed form, but for those whose floor
// point sees the point light within 2 cm of the sphere's silhouette. Some pixels are in the
// sphere's shadow (the point light's rays stop at it), the rest not.
TEST(SphereShapeLights, ShadowRaysSeeTheSphereAndItsShadow) {
    Scene scene = parseScene(sphereShapeScene("rays", "fixed").dump(), "sphere-shape.json");
    Renderer renderer(scene, scene.render, context());
    Image image = renderScene(renderer);
    double worst = 0;
    int shadowed = 0, lit = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            double px, pz;
            bool edge, inShadow;
            sphereFloorPoint(scene, x, y, &px, &pz);
            double expected = 0.5 / M_PI * sphereShapeIrradiance(px, pz, &edge, &inShadow);
            if (edge) continue;
            (inShadow ? shadowed : lit) += 1;
            double off = std::fabs(image.pixel(x, y)[1] / expected - 1);
            worst = std::max(worst, off);
        }
    std::printf("sphere shape: %d pixels in its shadow, %d lit by the point light; worst ratio %.4f off\n", shadowed, lit, worst);
    EXPECT_GT(shadowed, 50);
    EXPECT_GT(lit, 300);
    EXPECT_LT(worst, 0.08); // measured 0.045: the cone samples' noise, a few per pixel
}

// Photons only: what leaves the sphere's surface and what the point light sends past it.
TEST(SphereShapeLights, PhotonsLeaveTheSphereAndAreBlockedByIt) {
    Scene scene = parseScene(sphereShapeScene("photons", "stochastic").dump(), "sphere-shape.json");
    Renderer renderer(scene, scene.render, context());
    Image image = renderScene(renderer);
    double sum = 0, expectedSum = 0, shadowSum = 0, shadowExpected = 0;
    for (int y = 2; y < 30; ++y)
        for (int x = 2; x < 30; ++x) {
            double px, pz;
            bool edge;
            sphereFloorPoint(scene, x, y, &px, &pz);
            double expected = 0.5 / M_PI * sphereShapeIrradiance(px, pz, &edge);
            sum += image.pixel(x, y)[1];
            expectedSum += expected;
            if (px * px + pz * pz < 0.15 * 0.15) {
                shadowSum += image.pixel(x, y)[1];
                shadowExpected += expected;
            }
        }
    std::printf("photons: ratio of sums %.4f, in the shadow's centre %.4f\n", sum / expectedSum, shadowSum / shadowExpected);
    // Measured 1.0005 and 1.030; a sphere that let the point light through: about 1.08 in the
    // shadow's centre.
    EXPECT_NEAR(sum / expectedSum, 1.0, 0.03);
    EXPECT_NEAR(shadowSum / shadowExpected, 1.0, 0.05);
}

// Eye rays see the sphere's radiance from outside, where its pure-emitter material is black.
TEST(SphereShapeLights, EyeRaysSeeTheEmittedRadiance) {
    json scene = sphereShapeScene("rays", "fixed");
    scene["camera"] = json::parse(R"({"eye": [0, 1, 3], "look_at": [0, 1, 0], "fov_y": 8, "width": 8, "height": 8})");
    Scene parsed = parseScene(scene.dump(), "sphere-shape.json");
    Renderer renderer(parsed, parsed.render, context());
    Image image = renderScene(renderer);
    for (int i = 0; i < 64; ++i) EXPECT_FLOAT_EQ(image.rgb[3 * size_t(i) + 1], 10.0f) << "pixel " << i;
}
