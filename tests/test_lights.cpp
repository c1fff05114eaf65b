// Emitting shapes (quad and sphere area lights): the loader, and renders against irradiance integrated on
// the host in double, by shadow rays and by photons alone, and the emitter as eye rays see it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "area_light_scene.h"
#include "opencl_fixture.h"
#include "render/renderer.h"
#include "scene/scene_loader.h"

using namespace ppmcl;
using namespace ppmcl::testing;
using nlohmann::json;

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
    Image image = renderToEnd(renderer);
    IntegralAgreement agreement = compareWithTheIntegral(scene, image);
    std::printf("shadow rays: mean ratio to the integral %.4f, worst 8x8 block %.4f off\n", agreement.meanRatio,
                agreement.worstBlock);
    EXPECT_NEAR(agreement.meanRatio, 1.0, 0.01);
    EXPECT_LT(agreement.worstBlock, 0.03);
}

// No shadow rays: the floor's light is what photons leaving the quad (uniform points,
// cosine-weighted directions, flux pi L A / N) deposit. Stochastic eye pass.
TEST(QuadLights, PhotonsFromTheQuadGiveTheIntegratedIrradiance) {
    Scene scene = parseScene(quadLightScene("photons", "stochastic").dump(), "quad-light.json");
    Renderer renderer(scene, scene.render, context());
    double ratio = compareWithTheIntegral(scene, renderToEnd(renderer)).ratioOfSums;
    std::printf("photons: ratio of sums to the integral %.4f\n", ratio);
    EXPECT_NEAR(ratio, 1.0, 0.03);
}

// Eye rays see the emitter's radiance from its front and nothing from its back.
TEST(QuadLights, EyeRaysSeeTheEmittingSideOnly) {
    json quad = {{"type", "quad"}, {"corner", {-1, 1, -1}}, {"edge1", {2, 0, 0}}, {"edge2", {0, 0, 2}}, {"emission", {3, 2, 1}}};
    json away = quad; // edge1 x edge2 = -y faces the camera below; swapped, +y faces away from it
    away["edge1"] = {0, 0, 2}, away["edge2"] = {2, 0, 0};
    expectSeenFromTheFrontOnly(quad, away);
}

// The Cornell box (scenes/cornell-box.json) lights itself through its quad alone: the image
// is finite, lit, and its red and green walls bleed onto the white ones.
TEST(QuadLights, CornellBoxRendersWithItsCeilingLight) {
    Scene scene = loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/cornell-box.json");
    scene.camera.width = scene.camera.height = 64;
    scene.render.photons = 400'000;
    Renderer renderer(scene, scene.render, context());
    Image image = renderToEnd(renderer);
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
    Image image = renderToEnd(renderer);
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
    Image image = renderToEnd(renderer);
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
    Image image = renderToEnd(renderer);
    for (int i = 0; i < 64; ++i) EXPECT_FLOAT_EQ(image.rgb[3 * size_t(i) + 1], 10.0f) << "pixel " << i;
}

namespace {

// A 4 m floor (albedo 0.5) seen from 2 m straight above (fov 60), lit by one light.
json floorUnder(const json& light, const std::string& direct, const std::string& eye) {
    json scene = json::parse(R"({
      "camera": {"eye": [0, 2, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 60, "width": 32, "height": 32},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}, "black": {"type": "diffuse", "albedo": [0, 0, 0]}},
      "shapes": [{"type": "quad", "corner": [-2, 0, -2], "edge1": [0, 0, 4], "edge2": [4, 0, 0], "material": "floor"}]})");
    scene["lights"] = json::array({light});
    scene["render"] = {{"photons", 2000000}, {"initial_radius", 0.04}, {"direct", direct}, {"eye", eye}};
    return scene;
}

void floorPointFromAbove(int x, int y, double* px, double* pz) {
    double t = std::tan(30 * M_PI / 180);
    *px = 2 * t * (2 * (x + 0.5) / 32 - 1);
    *pz = -2 * t * (1 - 2 * (y + 0.5) / 32);
}

// The spot of SpotLights below: at (0.3, 1.5, 0) aimed at (0.3, 0, 0.2), cutoff 30, beam 20
// degrees, 5 W/sr. Its falloff in double, as Mitsuba's: linear in the angle between.
double spotRadiance(double x, double z) {
    double dx = x - 0.3, dy = -1.5, dz = z, d2 = dx * dx + dy * dy + dz * dz, d = std::sqrt(d2);
    double ax = 0, ay = -1.5, az = 0.2, al = std::sqrt(ay * ay + az * az);
    double angle = std::acos((dx * ax + dy * ay + dz * az) / (d * al));
    double cutoff = 30 * M_PI / 180, beam = 20 * M_PI / 180;
    double falloff = angle <= beam ? 1 : angle >= cutoff ? 0 : (cutoff - angle) / (cutoff - beam);
    return 0.5 / M_PI * 5 * falloff * (1.5 / d) / d2;
}

const char* const kSpot = R"({"type": "spot", "position": [0.3, 1.5, 0], "look_at": [0.3, 0, 0.2], "intensity": [5, 5, 5],
                              "cutoff_angle": 30, "beam_width": 20})";

} // namespace

TEST(SpotLights, LoaderGivesThePowerOfItsFalloff) {
    Scene scene = parseScene(floorUnder(json::parse(kSpot), "rays", "fixed").dump(), "spot.json");
    ASSERT_EQ(scene.lights.size(), 1u);
    const Light& l = scene.lights[0];
    EXPECT_EQ(l.type, LIGHT_SPOT);
    // P = 2 pi I (integral of falloff sin theta), by the midpoint rule here.
    double integral = 0, cutoff = 30 * M_PI / 180, beam = 20 * M_PI / 180;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
        double theta = (i + 0.5) * cutoff / n;
        integral += (theta <= beam ? 1 : (cutoff - theta) / (cutoff - beam)) * std::sin(theta) * cutoff / n;
    }
    EXPECT_NEAR(l.power.x, 2 * M_PI * 5 * integral, 1e-5 * l.power.x);
    EXPECT_NEAR(l.edge1.w, std::cos(cutoff), 1e-7);
    auto errorOf = [](const json& light) {
        try {
            parseScene(floorUnder(light, "rays", "fixed").dump(), "spot.json");
        } catch (const SceneError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    json wide = json::parse(kSpot);
    wide["beam_width"] = 40;
    EXPECT_NE(errorOf(wide).find("lights[0].beam_width: expected a number in [0, 30]"), std::string::npos) << errorOf(wide);
    json both = json::parse(kSpot);
    both["direction"] = {0, -1, 0};
    EXPECT_NE(errorOf(both).find("lights[0].direction"), std::string::npos) << errorOf(both);
    json neither = json::parse(kSpot);
    neither.erase("look_at");
    EXPECT_NE(errorOf(neither).find("lights[0].direction: missing"), std::string::npos) << errorOf(neither);
    json flat = json::parse(kSpot);
    flat["cutoff_angle"] = 180;
    EXPECT_NE(errorOf(flat).find("lights[0].cutoff_angle"), std::string::npos) << errorOf(flat);
}

// Shadow rays at pixel centres (fixed eye pass): each pixel is I falloff cos / d^2 exactly, up
// to float. Photons alone (uniform in the cutoff cone, weighted by the falloff): the sum over
// the pixels, within their noise. Measured: worst pixel 2e-6 of the brightest off; photons
// 0.995x.
TEST(SpotLights, ShadowRaysAndPhotonsGiveTheFalloff) {
    Scene exact = parseScene(floorUnder(json::parse(kSpot), "rays", "fixed").dump(), "spot.json");
    Renderer rays(exact, exact.render, context());
    Image image = renderToEnd(rays);
    double worst = 0, sum = 0, expectedSum = 0;
    int lit = 0, dark = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            double px, pz;
            floorPointFromAbove(x, y, &px, &pz);
            double expected = spotRadiance(px, pz), value = image.pixel(x, y)[0];
            expectedSum += expected;
            if (expected == 0) {
                ++dark;
                EXPECT_EQ(value, 0.0f) << x << " " << y;
                continue;
            }
            ++lit;
            // Relative to the spot's brightest: near the cutoff the falloff is a small
            // difference of angles, acos of a float cosine there carries 1e-7 rad.
            worst = std::max(worst, std::fabs(value - expected) / spotRadiance(0.3, 0.2));
        }
    std::printf("spot by rays: %d pixels lit, %d outside the cone, worst %.2e off\n", lit, dark, worst);
    EXPECT_GT(lit, 200);
    EXPECT_GT(dark, 100);
    EXPECT_LT(worst, 1e-4);

    Scene photonsOnly = parseScene(floorUnder(json::parse(kSpot), "photons", "stochastic").dump(), "spot.json");
    Renderer photons(photonsOnly, photonsOnly.render, context());
    image = renderToEnd(photons);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) sum += image.pixel(x, y)[0];
    std::printf("spot by photons: ratio of sums %.4f\n", sum / expectedSum);
    EXPECT_NEAR(sum / expectedSum, 1.0, 0.03);
}

// A directional light (3 W/m^2 along (0.6, -1, 0.4)) and a black ball that shades the floor:
// E cos where the way to the light is free, 0 in the ball's shadow; by rays per pixel, by
// photons (a disc over the scene's bounding sphere) in sum. Measured: 24 pixels shadowed, every
// pixel within 1e-5 by rays; photons 0.9975x.
TEST(DirectionalLights, ShadowRaysAndPhotonsGiveTheIrradiance) {
    json light = json::parse(R"({"type": "directional", "direction": [0.6, -1, 0.4], "irradiance": [3, 3, 3]})");
    auto scene = [&](const std::string& direct, const std::string& eye) {
        json s = floorUnder(light, direct, eye);
        s["shapes"].push_back(json::parse(R"({"type": "sphere", "center": [-0.6, 0.5, -0.4], "radius": 0.2, "material": "black"})"));
        return parseScene(s.dump(), "directional.json");
    };
    double length = std::sqrt(0.36 + 1 + 0.16), cosine = 1 / length;
    double ux = -0.6 / length, uy = 1 / length, uz = -0.4 / length; // toward the light
    const double bx = -0.6, by = 0.5, bz = -0.4; // the ball's centre
    // Expected radiance, and whether the point is near the shadow's edge (2 cm).
    auto expected = [&](double x, double z, bool* edge) {
        // Closest approach of the ray from (x, 0, z) toward the light to the ball's centre.
        double cx = bx - x, cy = by, cz = bz - z, t = cx * ux + cy * uy + cz * uz;
        double mx = cx - t * ux, my = cy - t * uy, mz = cz - t * uz, miss = std::sqrt(mx * mx + my * my + mz * mz);
        *edge = std::fabs(miss - 0.2) < 0.02;
        return miss < 0.2 && t > 0 ? 0.0 : 0.5 / M_PI * 3 * cosine;
    };
    Scene exact = scene("rays", "fixed");
    ASSERT_EQ(exact.lights.size(), 1u);
    EXPECT_NEAR(exact.lights[0].power.x, 3 * M_PI * exact.lights[0].sceneSphere.w * exact.lights[0].sceneSphere.w,
                1e-4 * exact.lights[0].power.x);
    Renderer rays(exact, exact.render, context());
    Image image = renderToEnd(rays);
    Scene photonScene = scene("photons", "stochastic");
    Renderer photons(photonScene, photonScene.render, context());
    Image photonImage = renderToEnd(photons);
    int shadowed = 0;
    double sum = 0, expectedSum = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            double px, pz;
            bool edge;
            floorPointFromAbove(x, y, &px, &pz);
            // Pixels that see the ball itself (the camera ray passes within 2.5 cm of it) hold none of the floor.
            // The ray from the camera (0, 2, 0) to the floor point, at its closest to the ball.
            double along = (bx * px + (by - 2) * -2 + bz * pz) / (px * px + 4 + pz * pz);
            double mx = along * px - bx, my = 2 - 2 * along - by, mz = along * pz - bz;
            if (std::sqrt(mx * mx + my * my + mz * mz) < 0.225) continue;
            double e = expected(px, pz, &edge);
            expectedSum += e;
            sum += photonImage.pixel(x, y)[0];
            if (edge) continue;
            shadowed += e == 0;
            EXPECT_NEAR(image.pixel(x, y)[0], e, 1e-5) << x << " " << y;
        }
    EXPECT_GT(shadowed, 10);
    std::printf("directional: %d pixels in the ball's shadow; photons: ratio of sums %.4f\n", shadowed, sum / expectedSum);
    EXPECT_NEAR(sum / expectedSum, 1.0, 0.03);
}

// A diffuse ball (albedo 0.5) in a constant environment (radiance 2): every point of a convex
// shape sees the sky over its whole hemisphere, so the ball's radiance is 0.5 x 2 everywhere
// (a white furnace), and the pixels beside it see the sky itself. By shadow rays (cosine
// directions: each unshadowed sample is pi L exactly) at pixel centres, and by photons (from
// a disc covering the scene, directions uniform) in sum over the ball. Measured: photons
// 1.0056x on the ball.
TEST(EnvironmentLights, ADiffuseBallInAConstantSkyIsAWhiteFurnace) {
    auto scene = [](const std::string& direct, const std::string& eye) {
        json s = json::parse(R"({
          "camera": {"eye": [0, 0, 3], "look_at": [0, 0, 0], "fov_y": 50, "width": 32, "height": 32},
          "materials": {"grey": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
          "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "grey"}],
          "lights": [{"type": "environment", "radiance": [2, 2, 2]}]})");
        s["render"] = {{"photons", 2000000}, {"initial_radius", 0.05}, {"direct", direct}, {"eye", eye}};
        return parseScene(s.dump(), "furnace.json");
    };
    // Whether pixel (x, y)'s centre ray meets the ball, and whether it passes near its rim.
    auto hitsBall = [](int x, int y, bool* rim) {
        double t = std::tan(25 * M_PI / 180);
        double dx = t * (2 * (x + 0.5) / 32 - 1), dy = t * (1 - 2 * (y + 0.5) / 32), dz = -1;
        double length = std::sqrt(dx * dx + dy * dy + dz * dz);
        // Distance from the centre to the ray from (0, 0, 3): |(0, 0, -3) x d| / |d|.
        double miss = 3 * std::sqrt(dx * dx + dy * dy) / length;
        *rim = std::fabs(miss - 1) < 0.1; // more than a pixel: the stochastic pass samples its whole box
        return miss < 1;
    };
    Scene exact = scene("rays", "fixed");
    Renderer rays(exact, exact.render, context());
    Image image = renderToEnd(rays);
    Scene photonScene = scene("photons", "stochastic");
    Renderer photons(photonScene, photonScene.render, context());
    Image photonImage = renderToEnd(photons);
    int ball = 0, sky = 0;
    double sum = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            bool rim;
            bool onBall = hitsBall(x, y, &rim);
            if (rim) continue;
            if (onBall) {
                ++ball;
                sum += photonImage.pixel(x, y)[1];
                EXPECT_NEAR(image.pixel(x, y)[1], 1.0, 1e-5) << x << " " << y;
            } else {
                ++sky;
                EXPECT_FLOAT_EQ(image.pixel(x, y)[1], 2.0f) << x << " " << y;
                // Summed over the iterations in float (at the brightest light's scale), then averaged.
                EXPECT_NEAR(photonImage.pixel(x, y)[1], 2.0f, 1e-4) << x << " " << y;
            }
        }
    std::printf("environment: %d ball pixels, %d sky pixels; photons on the ball: mean %.4f (1 expected)\n", ball, sky, sum / ball);
    EXPECT_GT(ball, 300);
    EXPECT_GT(sky, 200);
    EXPECT_NEAR(sum / ball, 1.0, 0.03);
}

// A directional or environment light's power is its irradiance (or 4 pi radiance) over the
// disc covering the scene: beyond float's range it is refused, naming the field (it made a
// NaN image: 1e36 W/m^2 over a 200 m floor).
TEST(DirectionalLights, PowerBeyondFloatsRangeIsRefused) {
    for (const char* light : {R"({"type": "directional", "direction": [0, -1, 0], "irradiance": [1e36, 1, 1]})",
                              R"({"type": "environment", "radiance": [1e36, 1, 1]})"}) {
        json scene = floorUnder(json::parse(light), "rays", "fixed");
        scene["shapes"][0] = json::parse(R"({"type": "quad", "corner": [-100, 0, -100], "edge1": [0, 0, 200], "edge2": [200, 0, 0], "material": "floor"})");
        try {
            parseScene(scene.dump(), "distant.json");
            ADD_FAILURE() << light << " must be refused";
        } catch (const SceneError& e) {
            EXPECT_NE(std::string(e.what()).find("lights[0]."), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find("must stay below 1e+37 W"), std::string::npos) << e.what();
        }
    }
}
