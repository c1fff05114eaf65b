// Auxiliary images (AOVs, render --aov): the albedo, normal and depth of the first surface an
// eye path would leave a HitPoint on, against the scene's own numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "render_to_end.h"
#include "scene/scene_loader.h"

namespace ppmcl {
namespace {

using nlohmann::json;

// Looking straight down at a floor that fills the view, half of it seen through a mirror
// standing on it would complicate the closed form: instead, a mirror tilted 45 degrees fills
// the right half of the view, and shows a wall of another albedo.
json floorScene(const std::string& eye) {
    return {{"camera", {{"eye", {0.0, 2.0, 0.0}}, {"look_at", {0.0, 0.0, 0.0}}, {"up", {0, 0, -1}}, {"fov_y", 30}, {"width", 32u},
                        {"height", 24u}}},
            {"materials",
             {{"floor", {{"type", "diffuse"}, {"albedo", {0.6, 0.5, 0.4}}}},
              {"wall", {{"type", "diffuse"}, {"albedo", {0.2, 0.3, 0.9}}}},
              {"mirror", {{"type", "mirror"}, {"reflectance", {0.8, 0.8, 0.8}}}}}},
            {"shapes",
             json::array({{{"type", "quad"}, {"corner", {-5, 0, -5}}, {"edge1", {0, 0, 10}}, {"edge2", {10, 0, 0}}, {"material", "floor"}},
                          // Over x > 0.05 a mirror at 45 degrees (normal (-1, 1, 0) / sqrt 2) sends rays
                          // from above toward -x, onto a wall at x = -3.
                          {{"type", "quad"}, {"corner", {0.05, 0.5, -3}}, {"edge1", {0, 0, 6}}, {"edge2", {3, 3, 0}}, {"material", "mirror"}},
                          {{"type", "quad"}, {"corner", {-3, 0, -5}}, {"edge1", {0, 10, 0}}, {"edge2", {0, 0, 10}}, {"material", "wall"}}})},
            {"lights", json::array({{{"type", "point"}, {"position", {0.0, 1.5, 0.5}}, {"intensity", {1, 1, 1}}}})},
            {"render", {{"photons", 20000u}, {"eye", eye}, {"seed", 2u}}}};
}

const ImageLayer* layerNamed(const Image& image, const std::string& name) {
    for (const ImageLayer& layer : image.layers)
        if (layer.name == name) return &layer;
    return nullptr;
}

class AuxiliaryImages : public ::testing::TestWithParam<const char*> {};

TEST_P(AuxiliaryImages, AreTheFirstDiffuseSurfacesAlbedoNormalAndDistance) {
    Scene scene = parseSceneDocument(floorScene(GetParam()), "aov.json");
    scene.render.auxiliaryImages = AUXILIARY_ALBEDO | AUXILIARY_NORMAL | AUXILIARY_DEPTH;
    Image image = testing::renderToEnd(scene);
    const ImageLayer *albedo = layerNamed(image, "albedo"), *normal = layerNamed(image, "normal"), *depth = layerNamed(image, "depth");
    ASSERT_TRUE(albedo && normal && depth);
    ASSERT_EQ(albedo->channels.size(), 3u);
    ASSERT_EQ(depth->values.size(), size_t(image.width) * image.height);
    int floorPixels = 0, mirrorPixels = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
            size_t i = size_t(y) * image.width + x;
            // The pixel's filter spans 1/32 of the view: pixels away from the mirror's edge (x = 0.05 on the floor) see one surface.
            double d[3];
            testing::pixelCentreDirection(makeCamera(scene.camera), image.width, image.height, x, y, d);
            double along = 2.0 / -d[1], floorX = d[0] * along;
            if (std::fabs(floorX - 0.05) < 0.12) continue;
            const float* a = &albedo->values[3 * i];
            const float* n = &normal->values[3 * i];
            if (floorX < 0.05) {
                ++floorPixels;
                EXPECT_NEAR(a[0], 0.6, 1e-4) << x << "," << y;
                EXPECT_NEAR(a[2], 0.4, 1e-4) << x << "," << y;
                EXPECT_NEAR(n[1], 1.0, 1e-3) << x << "," << y;
                // Depth: the distance to the floor along the pixel's rays (the filter's spread is a few percent of it).
                EXPECT_NEAR(depth->values[i], along * std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), 0.03) << x << "," << y;
            } else {
                // Through the mirror: the wall's albedo times the mirror's reflectance, the wall's normal (+x).
                ++mirrorPixels;
                EXPECT_NEAR(a[0], 0.8 * 0.2, 2e-3) << x << "," << y;
                EXPECT_NEAR(a[2], 0.8 * 0.9, 2e-3) << x << "," << y;
                EXPECT_NEAR(n[0], 1.0, 1e-3) << x << "," << y;
            }
        }
    EXPECT_GT(floorPixels, 100);
    EXPECT_GT(mirrorPixels, 100);
}

INSTANTIATE_TEST_SUITE_P(EyePasses, AuxiliaryImages, ::testing::Values("stochastic", "fixed"));

TEST(AuxiliaryImages, AreOnlyAddedWhenAsked) {
    Image image = testing::renderToEnd(parseSceneDocument(floorScene("stochastic"), "aov.json"));
    EXPECT_TRUE(image.layers.empty());
}

TEST(AuxiliaryImages, BadRequestsAreUsageErrors) {
    std::string scene = testing::writeTestFile("aov-scene.json", floorScene("stochastic").dump());
    std::string out = testing::writeTestFile("aov-out.png", "");
    auto bogus = testing::runPpmcl("render " + scene + " --aov albedo,shine -o " + out + ".exr");
    EXPECT_EQ(bogus.exitCode, 2);
    EXPECT_NE(bogus.output.find("--aov"), std::string::npos) << bogus.output;
    EXPECT_NE(bogus.output.find("shine"), std::string::npos) << bogus.output;
    auto pngOnly = testing::runPpmcl("render " + scene + " --aov normal -o " + out);
    EXPECT_EQ(pngOnly.exitCode, 2);
    EXPECT_NE(pngOnly.output.find(".exr"), std::string::npos) << pngOnly.output;
}

} // namespace
} // namespace ppmcl
