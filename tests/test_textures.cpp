// The checkerboard albedo: the loader, materialAlbedo against a double computation, and
// renders of a checkered floor (shadow rays per pixel, photons on average) and a checkered ball.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "kernels/shared/materials.h"
#include "kernels/shared/textures.h"
#include "opencl_fixture.h"
#include "render_to_end.h"
#include "render/renderer.h"
#include "scene/scene_loader.h"

using namespace ppmcl;
using namespace ppmcl::testing;
using nlohmann::json;

namespace {

// A 2 m floor quad, corner (-1, 0, -1): u runs along +z (edge1), v along +x (edge2), normal +y.
// The camera, 0.9 m up, looks straight down (60 degrees: 1.04 m across, 32 pixels); a point
// light of intensity 5 W/sr stands 2 m up, off the axis.
json floorScene(const std::string& direct, const std::string& eye) {
    json scene = json::parse(R"({
      "camera": {"eye": [0, 0.9, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 60, "width": 32, "height": 32},
      "materials": {"floor": {"type": "diffuse",
                              "albedo": {"checkerboard": {"color0": [0.8, 0.8, 0.8], "color1": [0.2, 0.2, 0.2], "scale": 8}}}},
      "shapes": [{"type": "quad", "corner": [-1, 0, -1], "edge1": [0, 0, 2], "edge2": [2, 0, 0], "material": "floor"}],
      "lights": [{"type": "point", "position": [0.3, 2, -0.2], "intensity": [5, 5, 5]}]})");
    scene["render"] = {{"photons", 1000000}, {"initial_radius", 0.02}, {"direct", direct}, {"eye", eye}};
    return scene;
}

const double kScale = 8, kLight[3] = {0.3, 2, -0.2}, kIntensity = 5;

double checkerboard(double u, double v, double scale, double color0, double color1) {
    return (long long)(std::floor(u * scale) + std::floor(v * scale)) % 2 == 0 ? color0 : color1;
}

// Distance of t * scale from the nearest integer, in units of t.
double toBoundary(double t, double scale) { return std::fabs(t * scale - std::round(t * scale)) / scale; }

// Pixel (x, y)'s floor point through its centre: right is +x, the image's up is -z.
void floorPoint(int x, int y, double* px, double* pz) {
    double t = std::tan(M_PI / 6);
    *px = 0.9 * t * (2 * (x + 0.5) / 32 - 1);
    *pz = -0.9 * t * (1 - 2 * (y + 0.5) / 32);
}

// Radiance toward the camera: albedo / pi * I cos / d^2, in double.
double floorRadiance(double px, double pz) {
    double dx = kLight[0] - px, dy = kLight[1], dz = kLight[2] - pz, d2 = dx * dx + dy * dy + dz * dz;
    double albedo = checkerboard((pz + 1) / 2, (px + 1) / 2, kScale, 0.8, 0.2);
    return albedo / M_PI * kIntensity * (dy / std::sqrt(d2)) / d2;
}

std::string errorOf(const json& scene) {
    try {
        parseScene(scene.dump(), "textures.json");
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

} // namespace

TEST(Textures, LoaderReadsTheCheckerboardAndItsDefaults) {
    Scene scene = parseScene(floorScene("rays", "fixed").dump(), "textures.json");
    const Material& floor = scene.materials[scene.primitives[0].material];
    EXPECT_EQ(floor.type, MATERIAL_DIFFUSE);
    EXPECT_EQ(floor.texture, TEXTURE_CHECKERBOARD);
    EXPECT_FLOAT_EQ(floor.color.x, 0.8f);
    EXPECT_FLOAT_EQ(floor.color1.z, 0.2f);
    EXPECT_FLOAT_EQ(floor.color1.w, 8.0f);
    EXPECT_TRUE(scene.hasTexture());

    json defaults = floorScene("rays", "fixed");
    defaults["materials"]["floor"]["albedo"] = json::parse(R"({"checkerboard": {}})");
    Scene plain = parseScene(defaults.dump(), "textures.json");
    const Material& m = plain.materials[0];
    EXPECT_FLOAT_EQ(m.color.y, 0.4f); // Mitsuba's defaults
    EXPECT_FLOAT_EQ(m.color1.y, 0.2f);
    EXPECT_FLOAT_EQ(m.color1.w, 2.0f);

    json array = floorScene("rays", "fixed");
    array["materials"]["floor"]["albedo"] = {0.5, 0.25, 0};
    Scene untextured = parseScene(array.dump(), "textures.json");
    EXPECT_EQ(untextured.materials[0].texture, TEXTURE_NONE);
    EXPECT_FLOAT_EQ(untextured.materials[0].color.y, 0.25f);
    EXPECT_FALSE(untextured.hasTexture());
}

TEST(Textures, LoaderRefusesBadCheckerboards) {
    auto edited = [](const char* albedo) {
        json scene = floorScene("rays", "fixed");
        scene["materials"]["floor"]["albedo"] = json::parse(albedo);
        return errorOf(scene);
    };
    const std::string field = "materials.floor.albedo.checkerboard.";
    struct Case {
        const char* albedo;
        std::string expected;
    } cases[] = {
        {R"({"checkerboard": {"scale": 0}})", field + "scale: expected a finite number > 0"},
        {R"({"checkerboard": {"scale": -2}})", field + "scale: expected a finite number > 0"},
        {R"({"checkerboard": {"scale": "big"}})", field + "scale: expected a number > 0"},
        {R"({"checkerboard": {"scale": 1e7}})", field + "scale: expected a number in (0, 1e6]"},
        {R"({"checkerboard": {"color0": [0.5, 1.5, 0]}})", field + "color0: expected 3 components in [0, 1]"},
        {R"({"checkerboard": {"color1": [0.5]}})", field + "color1: expected an array of 3 numbers"},
        {R"({"checkerboard": {"colour0": [0, 0, 0]}})", field + "colour0: unknown field"},
        {R"({"checkerboard": 3})", "materials.floor.albedo.checkerboard: expected an object"},
        {R"({"checker": {}})", "materials.floor.albedo.checker: unknown field"},
        {R"({})", "materials.floor.albedo.checkerboard: missing"},
    };
    for (const Case& c : cases) {
        std::string error = edited(c.albedo);
        EXPECT_NE(error.find("textures.json: " + c.expected), std::string::npos) << c.albedo << ": " << error;
    }

    // A checkered mesh needs texture coordinates on every face.
    std::filesystem::path obj = std::filesystem::path(::testing::TempDir()) / ("checkered-" + std::to_string(getpid()) + ".obj");
    std::ofstream(obj) << "v 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 3 2\n";
    json mesh = floorScene("rays", "fixed");
    mesh["shapes"][0] = {{"type", "mesh"}, {"file", obj.string()}, {"material", "floor"}};
    std::string error = errorOf(mesh);
    EXPECT_NE(error.find("shapes[0].file: " + obj.string() + ": a face without texture coordinates, under a textured material"),
              std::string::npos)
        << error;
}

// Exact agreement with floor(u s) + floor(v s) in double (the product of two floats is exact
// there), at random points and on each side of every check boundary.
TEST(Textures, MaterialAlbedoMatchesTheDoubleCheckerboard) {
    std::mt19937_64 rng(7);
    int compared = 0, mismatches = 0;
    for (float scale : {2.0f, 3.0f, 8.0f, 10.0f, 0.7f, 7.3f, 1000.0f}) {
        Material m{};
        m.type = MATERIAL_DIFFUSE;
        m.texture = TEXTURE_CHECKERBOARD;
        m.color = float4{0.8f, 0.5f, 0.1f, 0};
        m.color1 = float4{0.2f, 0.3f, 0.9f, scale};
        auto check = [&](float u, float v) {
            double expected = checkerboard(u, v, scale, 0.8, 0.2);
            float3 albedo = materialAlbedo(&m, u, v, nullptr, nullptr);
            ++compared;
            if (albedo.x != float(expected) || albedo.y != float(expected == 0.8 ? 0.5 : 0.3)) {
                if (++mismatches < 10) ADD_FAILURE() << "scale " << scale << " at (" << u << ", " << v << ")";
            }
        };
        std::uniform_real_distribution<float> unit(0.0f, 1.0f);
        for (int i = 0; i < 20000; ++i) check(unit(rng), unit(rng));
        for (int n = 0; n <= int(std::ceil(scale)) && n <= 64; ++n) {
            float boundary = float(n / double(scale));
            for (float t : {std::nextafter(boundary, 0.0f), boundary, std::nextafter(boundary, 2.0f)})
                for (int i = 0; i < 16; ++i) {
                    float other = unit(rng);
                    check(t, other);
                    check(other, t);
                }
        }
    }
    EXPECT_EQ(mismatches, 0) << "of " << compared;
    std::printf("materialAlbedo: %d lookups, %d off the double checkerboard\n", compared, mismatches);

    Material plain{};
    plain.type = MATERIAL_DIFFUSE;
    plain.color = float4{0.3f, 0.6f, 0.9f, 0};
    EXPECT_EQ(materialAlbedo(&plain, 0.7f, 0.1f, nullptr, nullptr).y, 0.6f);
    EXPECT_FLOAT_EQ(hitPointWeight(&plain, materialAlbedo(&plain, 0.7f, 0.1f, nullptr, nullptr)).z, 0.9f / float(M_PI));
}

// Fixed eye pass through pixel centres, direct light by one shadow ray: each pixel is the
// closed form for its floor point, away from the check boundaries.
TEST(Textures, CheckerboardFloorByShadowRaysPerPixel) {
    Scene scene = parseScene(floorScene("rays", "fixed").dump(), "textures.json");
    Image image = renderToEnd(scene);
    double worst = 0;
    int compared = 0, dark = 0, bright = 0;
    const double halfPixel = 0.9 * std::tan(M_PI / 6) / 32;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            double px, pz;
            floorPoint(x, y, &px, &pz);
            // u = (z + 1) / 2, v = (x + 1) / 2: half a pixel is halfPixel / 2 in u or v.
            if (toBoundary((pz + 1) / 2, kScale) < halfPixel / 2 || toBoundary((px + 1) / 2, kScale) < halfPixel / 2) continue;
            double expected = floorRadiance(px, pz);
            (checkerboard((pz + 1) / 2, (px + 1) / 2, kScale, 0, 1) == 0 ? bright : dark) += 1;
            for (int c = 0; c < 3; ++c) worst = std::max(worst, std::fabs(image.pixel(x, y)[c] / expected - 1));
            ++compared;
        }
    std::printf("shadow rays: %d pixels (%d on color0, %d on color1), worst relative error %.2e\n", compared, bright, dark,
                worst);
    EXPECT_GT(compared, 600);
    EXPECT_GT(dark, 200);
    EXPECT_GT(bright, 200);
    EXPECT_LT(worst, 1e-4);
}

// Pure photon mapping (SPPM): the image's mean against the closed form's, which the density
// estimate's blur across check boundaries leaves unchanged to first order.
TEST(Textures, CheckerboardFloorByPhotonsOnAverage) {
    Scene scene = parseScene(floorScene("photons", "stochastic").dump(), "textures.json");
    Image image = renderToEnd(scene);
    double sum = 0, expectedSum = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            double px, pz;
            floorPoint(x, y, &px, &pz);
            sum += image.pixel(x, y)[0];
            expectedSum += floorRadiance(px, pz);
        }
    std::printf("photons: image mean over the closed form's %.4f\n", sum / expectedSum);
    EXPECT_NEAR(sum / expectedSum, 1.0, 0.03);
}

// A checkered ball (red and blue checks) lit from the camera: every pixel finite, and where a
// pixel's centre ray meets the ball away from a boundary, its colour is the check that the
// spherical (u, v) of that point, computed in double, names. Scale 6: an even scale tells
// u from 1 - u and v from 1 - v, and one not a multiple of 4 tells phi from pi / 2 - phi.
TEST(Textures, CheckerboardSphereShowsBothColours) {
    json scene = json::parse(R"({
      "camera": {"eye": [0, 0, 4], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_y": 35, "width": 32, "height": 32},
      "materials": {"ball": {"type": "diffuse",
                             "albedo": {"checkerboard": {"color0": [0.9, 0.1, 0.1], "color1": [0.1, 0.1, 0.9], "scale": 6}}}},
      "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "ball"}],
      "lights": [{"type": "point", "position": [0.5, 1, 4], "intensity": [10, 10, 10]}],
      "render": {"photons": 10000, "eye": "fixed", "direct": "rays"}})");
    Scene parsed = parseScene(scene.dump(), "ball.json");
    Image image = renderToEnd(parsed);
    int red = 0, blue = 0, compared = 0, wrong = 0;
    double t = std::tan(35 * M_PI / 360);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            const float* p = image.pixel(x, y);
            for (int c = 0; c < 3; ++c) ASSERT_TRUE(std::isfinite(p[c]) && p[c] >= 0) << x << "," << y;
            // The centre ray: forward -z, right +x, up +y; its first meeting with the unit ball.
            double d[3] = {t * (2 * (x + 0.5) / 32 - 1), t * (1 - 2 * (y + 0.5) / 32), -1};
            double norm = std::sqrt(d[0] * d[0] + d[1] * d[1] + 1);
            for (double& c : d) c /= norm;
            double b = 4 * d[2], discriminant = b * b - 15;
            if (discriminant < 0.5) continue; // misses, or grazes the silhouette
            double s = -b - std::sqrt(discriminant), n[3] = {s * d[0], s * d[1], 4 + s * d[2]};
            double phi = std::atan2(n[2], n[0]);
            if (phi < 0) phi += 2 * M_PI;
            double u = phi / (2 * M_PI), v = std::acos(n[1]) / M_PI;
            if (toBoundary(u, 6) < 0.01 || toBoundary(v, 6) < 0.01) continue;
            if (p[0] + p[2] == 0) continue; // turned away from the light
            bool expectRed = checkerboard(u, v, 6, 1, 0) == 1;
            bool isRed = p[0] > p[2];
            ++compared;
            wrong += expectRed != isRed;
            (isRed ? red : blue) += 1;
        }
    std::printf("sphere: %d pixels compared, %d red, %d blue, %d in the wrong check\n", compared, red, blue, wrong);
    EXPECT_GT(compared, 150);
    EXPECT_GT(red, 50);
    EXPECT_GT(blue, 50);
    EXPECT_EQ(wrong, 0);
}
