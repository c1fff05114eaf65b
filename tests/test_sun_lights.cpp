// A directional light with an angular diameter (a sun): the loader, the irradiance E cos on a
// tilted plane from shadow rays and from photons (a uniform disc keeps it exactly), and the
// disc of radiance E / (pi sin^2 theta) that eye rays leaving the scene see.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "opencl_fixture.h"
#include "render_to_end.h"
#include "scene/scene_loader.h"

using namespace ppmcl;
using namespace ppmcl::testing;
using nlohmann::json;

namespace {

// A floor seen from above, under a sun of 10 degrees travelling along (0.6, -1, 0.4).
json sunScene(double angularDiameter, const std::string& direct, const std::string& eye) {
    json scene = json::parse(R"({
      "camera": {"eye": [0, 2, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 60, "width": 32, "height": 32},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
      "shapes": [{"type": "quad", "corner": [-2, 0, -2], "edge1": [0, 0, 4], "edge2": [4, 0, 0], "material": "floor"}]})");
    scene["lights"] = {{{"type", "directional"}, {"direction", {0.6, -1, 0.4}}, {"irradiance", {3, 3, 3}},
                        {"angular_diameter", angularDiameter}}};
    scene["render"] = {{"photons", 2000000}, {"initial_radius", 0.04}, {"direct", direct}, {"eye", eye}};
    return scene;
}

const double kCosine = 1 / std::sqrt(0.36 + 1 + 0.16); // the floor's normal against the sun's axis

} // namespace

TEST(SunLights, LoaderGivesTheConeAndTheGrownDisc) {
    Scene scene = parseScene(sunScene(10, "rays", "fixed").dump(), "sun.json");
    const Light& sun = scene.lights[0];
    double theta = 5 * M_PI / 180;
    EXPECT_NEAR(sun.edge2.x, 1 - std::cos(theta), 1e-9);
    double grow = 2 * std::tan(theta) + 1 / std::cos(theta);
    EXPECT_NEAR(sun.edge2.y, grow, 1e-6);
    EXPECT_NEAR(sun.edge2.z, 1 / (M_PI * std::sin(theta) * std::sin(theta)), 1e-3);
    double radius = sun.sceneSphere.w * grow;
    EXPECT_NEAR(sun.power.x, 3 * M_PI * radius * radius, 1e-4 * sun.power.x);
    EXPECT_TRUE(scene.hasAreaLight()) << "a sun's shadow rays need several samples";

    Scene point = parseScene(sunScene(0, "rays", "fixed").dump(), "sun.json");
    EXPECT_EQ(point.lights[0].edge2.x, 0.0f) << "angular diameter 0: the point-like directional light";
    EXPECT_THROW(parseScene(sunScene(40, "rays", "fixed").dump(), "sun.json"), SceneError);
    EXPECT_THROW(parseScene(sunScene(-1, "rays", "fixed").dump(), "sun.json"), SceneError);
}

// Every floor point sees the whole sun: E cos phi, whichever way the light reaches it.
TEST(SunLights, ShadowRaysAndPhotonsGiveTheIrradianceOfTheDisc) {
    const double expected = 0.5 / M_PI * 3 * kCosine;
    // A 30-degree sun (1 - cos of its half-angle 0.034): weighing its shadow rays by their
    // cosine to the axis, as its photons are, would take 1.7 % off E, far beyond the 0.2 %
    // allowed. The whole disc stays above the floor's horizon, so E cos is exact for it too.
    for (const char* direct : {"rays", "photons"}) {
        Scene scene = parseScene(sunScene(30, direct, std::string(direct) == "rays" ? "fixed" : "stochastic").dump(), "sun.json");
        Image image = renderToEnd(scene);
        double sum = 0, worst = 0;
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 32; ++x) {
                sum += image.pixel(x, y)[0];
                worst = std::max(worst, std::fabs(image.pixel(x, y)[0] / expected - 1));
            }
        double mean = sum / (32 * 32) / expected;
        std::printf("sun, direct %s: mean %.4f of E cos / pi x albedo, worst pixel %.4f off\n", direct, mean, worst);
        EXPECT_NEAR(mean, 1, std::string(direct) == "rays" ? 0.002 : 0.02) << direct;
        if (std::string(direct) == "rays") {
            // A few shadow samples per pixel, each at its own cosine across the 30-degree disc.
            EXPECT_LT(worst, 0.15) << "a few shadow samples per pixel";
        }
    }
}

namespace {

// Looking up along the sun's axis (a field of view `fieldOfView` degrees): pixel centres within
// its disc see E / (pi sin^2 theta), the rest nothing (no sky); pixels within `rim` radians of
// its edge are not judged (in float, either way is right).
void expectEyeRaysSeeTheDisc(double angularDiameter, double fieldOfView, double rim) {
    json file = sunScene(angularDiameter, "rays", "fixed");
    file["camera"] = {{"eye", {0, 1, 0}}, {"look_at", {-0.6, 2, -0.4}}, {"fov_y", fieldOfView}, {"width", 32}, {"height", 32}};
    Scene scene = parseScene(file.dump(), "sun.json");
    Image image = renderToEnd(scene);
    Camera camera = makeCamera(scene.camera);
    double theta = angularDiameter / 2 * M_PI / 180, radiance = 3 / (M_PI * std::sin(theta) * std::sin(theta));
    double axis[3] = {-0.6 * kCosine, kCosine, -0.4 * kCosine};
    int inside = 0, outside = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            double d[3];
            pixelCentreDirection(camera, 32, 32, x, y, d);
            double length = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            // The angle from the axis by the chord (acos loses it near 0).
            double chord = std::sqrt(std::pow(d[0] / length - axis[0], 2) + std::pow(d[1] / length - axis[1], 2) +
                                     std::pow(d[2] / length - axis[2], 2));
            double angle = 2 * std::asin(chord / 2);
            if (std::fabs(angle - theta) < rim) continue;
            bool sun = angle < theta;
            inside += sun;
            outside += !sun;
            EXPECT_NEAR(image.pixel(x, y)[1], sun ? radiance : 0.0, 1e-4 * radiance) << angularDiameter << ": " << x << " " << y;
        }
    EXPECT_GT(inside, 50) << angularDiameter;
    EXPECT_GT(outside, 200) << angularDiameter;
}

} // namespace

TEST(SunLights, EyeRaysSeeItsDisc) { expectEyeRaysSeeTheDisc(10, 30, 2e-3); }

// A sun far smaller than the real one: within float's step of 1 + cos near -1 (1 - cos theta
// = 1e-9 here), the disc eye rays saw was once about 0.03 degrees across, whatever was asked.
TEST(SunLights, EyeRaysSeeATinyDiscAtItsSize) { expectEyeRaysSeeTheDisc(0.005, 0.015, 3e-6); }
