// Environment images (latitude-longitude, Mitsuba's envmap convention): the loader's CDFs and
// integral, importance sampling against the radiance it samples, eye rays seeing the image,
// and a floor's irradiance under it from shadow rays and from photons, against a double sum.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>

#include "kernels/shared/environment.h"
#include "opencl_fixture.h"
#include "render_to_end.h"
#include "scene/scene_loader.h"
#include "scratch_files.h"

using namespace ppmcl;
using namespace ppmcl::testing;
using nlohmann::json;

namespace {

const int kWidth = 16, kHeight = 8;

// Radiance of texel (x, y): bright patches in the upper hemisphere, a dim rest.
double radiance(int x, int y, int c) {
    double base = 0.05 + 0.02 * c;
    if (y == 1 && x >= 3 && x < 6) return 20 + c;
    if (y == 2 && x == 11) return 8;
    return base + 0.01 * x;
}

std::string writeMap() {
    std::string path = (freshDirectory("environment-maps") / "sky.exr").string();
    std::vector<float> pixels;
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x)
            for (int c = 0; c < 3; ++c) pixels.push_back(float(radiance(x, y, c)));
    auto out = OIIO::ImageOutput::create(path);
    OIIO::ImageSpec spec(kWidth, kHeight, 3, OIIO::TypeDesc::FLOAT);
    EXPECT_TRUE(out->open(path, spec));
    EXPECT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()));
    out->close();
    return path;
}

json floorScene(const std::string& direct, const std::string& eye) {
    json scene = json::parse(R"({
      "camera": {"eye": [0, 2, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 20, "width": 16, "height": 16},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
      "shapes": [{"type": "quad", "corner": [-1, 0, -1], "edge1": [0, 0, 2], "edge2": [2, 0, 0], "material": "floor"}]})");
    scene["lights"] = {{{"type", "environment"}, {"file", writeMap()}, {"scale", 2}}};
    scene["render"] = {{"photons", 2000000}, {"initial_radius", 0.05}, {"direct", direct}, {"eye", eye}};
    return scene;
}

// Irradiance on an upward plane: each upper texel's radiance times the integral of cos over
// it, (2 pi / W)(sin^2 theta1 - sin^2 theta0) / 2, in double; times the scale.
double upwardIrradiance(int c) {
    double sum = 0;
    for (int y = 0; y < kHeight / 2; ++y) {
        double t0 = M_PI * y / kHeight, t1 = M_PI * (y + 1) / kHeight;
        for (int x = 0; x < kWidth; ++x)
            sum += radiance(x, y, c) * 2 * M_PI / kWidth * (std::sin(t1) * std::sin(t1) - std::sin(t0) * std::sin(t0)) / 2;
    }
    return 2 * sum;
}

} // namespace

TEST(EnvironmentMaps, SamplingIsByLuminanceAndItsDensityIsExact) {
    Scene scene = parseScene(floorScene("rays", "fixed").dump(), "environment.json");
    ASSERT_EQ(scene.lights.size(), 1u);
    const Light& sky = scene.lights[0];
    ASSERT_GE(sky.image, 0);
    // Its integral over the sphere, exactly, in edge1 (per channel).
    double integral = 0;
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x)
            integral += radiance(x, y, 1) * 2 * M_PI / kWidth * (std::cos(M_PI * y / kHeight) - std::cos(M_PI * (y + 1) / kHeight));
    EXPECT_NEAR(sky.edge1.y, 2 * integral, 1e-4 * integral);
    EXPECT_NEAR(sky.power.y, 2 * integral * M_PI * sky.sceneSphere.w * sky.sceneSphere.w, 1e-3 * sky.power.y);
    // L / density over uniform numbers is an unbiased estimate of the integral, with little
    // variance since the density follows the luminance.
    std::mt19937 random(3);
    std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
    const int n = 200000;
    double sum = 0, bright = 0;
    for (int i = 0; i < n; ++i) {
        float density;
        float3 d = sampleEnvironment(&sky, scene.textureImages.data(), scene.texels.data(), uniform(random), uniform(random), &density);
        ASSERT_NEAR(std::sqrt(double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z), 1, 1e-5);
        ASSERT_GT(density, 0.0f);
        float3 l = environmentRadiance(&sky, scene.textureImages.data(), scene.texels.data(), d);
        sum += l.y / density;
        bright += l.y > 30;
    }
    EXPECT_NEAR(sum / n, 2 * integral, 0.005 * integral);
    std::printf("environment: L / density averages %.4f of the integral; %.1f %% of the samples in the bright patch\n",
                sum / n / (2 * integral), 100.0 * bright / n);
    EXPECT_GT(bright / n, 0.5) << "the bright patch holds most of the luminance, so most samples";
}

TEST(EnvironmentMaps, EyeRaysSeeTheImage) {
    json file = floorScene("rays", "fixed");
    file["camera"] = {{"eye", {0, 5, 0}}, {"look_at", {0, 6, -1}}, {"fov_y", 90}, {"width", 32}, {"height", 32}};
    Scene scene = parseScene(file.dump(), "environment.json");
    Image image = renderToEnd(scene);
    Camera camera = makeCamera(scene.camera);
    int compared = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            double d[3];
            pixelCentreDirection(camera, 32, 32, x, y, d);
            double length = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            double u = std::atan2(d[0], -d[2]) / (2 * M_PI), v = std::acos(d[1] / length) / M_PI;
            if (u < 0) u += 1;
            double fx = u * kWidth, fy = v * kHeight;
            if (std::fabs(fx - std::round(fx)) < 1e-3 || std::fabs(fy - std::round(fy)) < 1e-3) continue; // a texel edge
            EXPECT_NEAR(image.pixel(x, y)[1], 2 * radiance(int(fx), int(fy), 1), 1e-4) << x << " " << y;
            ++compared;
        }
    EXPECT_GT(compared, 900);
}

TEST(EnvironmentMaps, FloorIrradianceFromShadowRaysAndPhotons) {
    for (const char* direct : {"rays", "photons"}) {
        Scene scene = parseScene(floorScene(direct, std::string(direct) == "rays" ? "fixed" : "stochastic").dump(), "environment.json");
        Image image = renderToEnd(scene);
        for (int c = 0; c < 3; ++c) {
            double sum = 0;
            for (int i = 0; i < 16 * 16; ++i) sum += image.rgb[3 * size_t(i) + size_t(c)];
            double mean = sum / 256 / (0.5 / M_PI * upwardIrradiance(c));
            std::printf("environment, direct %s, channel %d: mean %.4f of the double sum\n", direct, c, mean);
            EXPECT_NEAR(mean, 1, std::string(direct) == "rays" ? 0.01 : 0.03) << direct << " channel " << c;
        }
    }
}

TEST(EnvironmentMaps, BadFieldsAreRefused) {
    json both = floorScene("rays", "fixed");
    both["lights"][0]["radiance"] = {1, 1, 1};
    EXPECT_THROW(parseScene(both.dump(), "environment.json"), SceneError);
    json scaleAlone = floorScene("rays", "fixed");
    scaleAlone["lights"][0].erase("file");
    EXPECT_THROW(parseScene(scaleAlone.dump(), "environment.json"), SceneError);
    json missing = floorScene("rays", "fixed");
    missing["lights"][0]["file"] = "nowhere.exr";
    try {
        parseScene(missing.dump(), "environment.json");
        ADD_FAILURE() << "a missing image loaded";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("lights[0].file: expected a readable image file"), std::string::npos) << e.what();
    }
}
