// The scene of the area-light tests (tests/test_lights.cpp, tests/test_mesh_lights.cpp): a
// floor under a rectangular emitter, and its irradiance integrated on the host in double.
#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "opencl_fixture.h"
#include "render/renderer.h"
#include "render_to_end.h"
#include "scene/scene_loader.h"
#include "scene/scene.h"

namespace ppmcl::testing {

// A floor (albedo 0.5) under a 1 m x 0.5 m quad at height 1 emitting radiance 10 downward
// (edge1 x edge2 = -y). The camera, at 0.9 m, looks down at the floor; the emitter is behind it.
inline nlohmann::json quadLightScene(const std::string& direct, const std::string& eye) {
    nlohmann::json scene = nlohmann::json::parse(R"({
      "camera": {"eye": [0, 0.9, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 60, "width": 32, "height": 32},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
      "shapes": [{"type": "quad", "corner": [-5, 0, -5], "edge1": [0, 0, 10], "edge2": [10, 0, 0], "material": "floor"},
                 {"type": "quad", "corner": [-0.5, 1, -0.25], "edge1": [1, 0, 0], "edge2": [0, 0, 0.5], "emission": [10, 10, 10]}]})");
    scene["render"] = {{"photons", 2000000}, {"initial_radius", 0.05}, {"direct", direct}, {"eye", eye}};
    return scene;
}

// E at a floor point from the quad: the integral of L cos cos' / d^2 over its area, by the
// midpoint rule on 256 x 128 cells in double (the integrand is smooth: 1e-5 here).
inline double quadIrradiance(double x, double z) {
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

// Pixel (x, y)'s floor point through its centre (fixed eye pass): the camera looks straight down.
inline void floorPoint(const Scene& scene, int x, int y, double* px, double* pz) {
    double t = std::tan(scene.camera.fovY * M_PI / 360);
    double ndcX = 2 * (x + 0.5) / scene.camera.width - 1, ndcY = 1 - 2 * (y + 0.5) / scene.camera.height;
    // right = forward x up = (0,-1,0) x (0,0,-1) = (1, 0, 0); up on the image is -z.
    *px = 0.9 * t * ndcX;
    *pz = -0.9 * t * ndcY;
}

// The floor's image against albedo / pi times the integrated irradiance at each pixel centre
// (fixed eye pass): the mean of the per-pixel ratios, the worst 8x8 block's mean ratio off 1,
// and the ratio of sums over the inner 24 x 24 pixels.
struct IntegralAgreement {
    double meanRatio, worstBlock, ratioOfSums;
};

inline IntegralAgreement compareWithTheIntegral(const Scene& scene, const Image& image) {
    IntegralAgreement agreement{0, 0, 0};
    double sum = 0, expectedSum = 0;
    for (int by = 0; by < 4; ++by)
        for (int bx = 0; bx < 4; ++bx) {
            double blockSum = 0;
            for (int y = by * 8; y < by * 8 + 8; ++y)
                for (int x = bx * 8; x < bx * 8 + 8; ++x) {
                    double px, pz;
                    floorPoint(scene, x, y, &px, &pz);
                    double expected = 0.5 / M_PI * quadIrradiance(px, pz), value = image.pixel(x, y)[0];
                    blockSum += value / expected;
                    if (x >= 4 && x < 28 && y >= 4 && y < 28) sum += value, expectedSum += expected;
                }
            agreement.meanRatio += blockSum / (16 * 64);
            agreement.worstBlock = std::max(agreement.worstBlock, std::fabs(blockSum / 64 - 1));
        }
    agreement.ratioOfSums = sum / expectedSum;
    return agreement;
}

// A camera at the origin looks up (+y) at an emitter of radiance (3, 2, 1) filling its view at
// y = 1 over a grey floor: facing the camera, every pixel is exactly the radiance; facing
// away, black (its back emits nothing, and a pure emitter reflects nothing).
inline void expectSeenFromTheFrontOnly(const nlohmann::json& facing, const nlohmann::json& away) {
    for (bool front : {true, false}) {
        nlohmann::json scene = nlohmann::json::parse(R"({
          "camera": {"eye": [0, 0, 0], "look_at": [0, 1, 0], "up": [0, 0, -1], "fov_y": 10, "width": 8, "height": 8},
          "materials": {"grey": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
          "shapes": [{"type": "quad", "corner": [-50, -5, -50], "edge1": [0, 0, 100], "edge2": [100, 0, 0], "material": "grey"}],
          "render": {"photons": 10000, "eye": "fixed"}})");
        scene["shapes"].push_back(front ? facing : away);
        Scene parsed = parseScene(scene.dump(), "facing.json");
        Renderer renderer(parsed, parsed.render, context());
        Image image = renderToEnd(renderer);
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

} // namespace ppmcl::testing
