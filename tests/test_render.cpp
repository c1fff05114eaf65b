// End to end through the Renderer API: against the closed form, between modes, and repeatably.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "film/metrics.h"
#include "opencl_fixture.h"
#include "render/renderer.h"
#include "scene/scene_loader.h"

using namespace ppmcl;
using nlohmann::json;

namespace {

Image render(const Scene& scene, const RenderSettings& settings) {
    Renderer renderer(scene, settings, ppmcl::testing::context());
    renderer.begin();
    while (!renderer.finished()) renderer.step(settings.batch);
    return renderer.snapshot();
}

// A diffuse floor (albedo 0.5) under a point light 2 m above it, seen from straight above.
Scene floorScene() {
    json scene = json::parse(R"({
      "camera": {"eye": [0, 4, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 40, "width": 32, "height": 32},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
      "shapes": [{"type": "quad", "corner": [-10, 0, -10], "edge1": [0, 0, 20], "edge2": [20, 0, 0], "material": "floor"}],
      "lights": [{"type": "point", "position": [0, 2, 0], "intensity": [10, 10, 10]}],
      "render": {"photons": 10000000, "alpha": 0.9, "initial_radius": 0.2, "batch": 2000000}
    })");
    return parseScene(scene.dump(), "floor.json");
}

Scene smallSphere() {
    Scene scene = loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/sphere.json");
    scene.camera.width = 160;
    scene.camera.height = 120;
    scene.render.photons = 4'000'000;
    scene.render.batch = 1'000'000;
    scene.render.initialRadius = 0.1;
    return scene;
}

} // namespace

class FloorUnderPointLight : public ::testing::TestWithParam<DirectLight> {};

TEST_P(FloorUnderPointLight, MatchesTheClosedForm) {
    Scene scene = floorScene();
    RenderSettings settings = scene.render;
    settings.direct = GetParam();
    Image image = render(scene, settings);
    Camera camera = makeCamera(scene.camera);
    Image expectedImage(32, 32);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            // Where the pixel-centre ray meets the floor, and the radiance (albedo/pi) I cos / d^2 there.
            double ndcX = 2.0 * (x + 0.5) / 32 - 1, ndcY = 1 - 2.0 * (y + 0.5) / 32;
            double dx = camera.forward.x + camera.right.x * ndcX + camera.up.x * ndcY;
            double dy = camera.forward.y + camera.right.y * ndcX + camera.up.y * ndcY;
            double dz = camera.forward.z + camera.right.z * ndcX + camera.up.z * ndcY;
            double t = -4.0 / dy, px = t * dx, pz = t * dz;
            double d2 = px * px + 4 + pz * pz;
            for (int c = 0; c < 3; ++c) expectedImage.pixel(x, y)[c] = float(0.5 / M_PI * 10 * (2 / std::sqrt(d2)) / d2);
        }
    // Per pixel the photon estimate has ~1% noise at 10M photons; 4x4 block means bring it
    // well under the 2% asked, while a bias of 0.5% still shows in the mean.
    Image blocks = blockMeans(image, 4), expectedBlocks = blockMeans(expectedImage, 4);
    double worst = 0, bias = 0;
    int n = 0;
    for (int y = 1; y < 7; ++y) // away from the image edges
        for (int x = 1; x < 7; ++x)
            for (int c = 0; c < 3; ++c) {
                double error = blocks.pixel(x, y)[c] / expectedBlocks.pixel(x, y)[c] - 1;
                worst = std::max(worst, std::fabs(error));
                bias += error;
                ++n;
            }
    EXPECT_LT(worst, 0.02) << "direct " << toString(GetParam());
    EXPECT_LT(std::fabs(bias / n), 0.005) << "direct " << toString(GetParam());
}

INSTANTIATE_TEST_SUITE_P(DirectModes, FloorUnderPointLight, ::testing::Values(DirectLight::Photons, DirectLight::Rays));

TEST(Render, UpdateRulesAndDirectModesAgreeOnSphere) {
    Scene scene = smallSphere();
    RenderSettings base = scene.render;
    base.direct = DirectLight::Rays;
    Image reference = blockMeans(render(scene, base), 8);
    struct Variant { const char* name; RenderSettings settings; };
    std::vector<Variant> variants;
    RenderSettings v = base;
    v.update = UpdateRule::Batch;
    variants.push_back({"batch update", v});
    v = base;
    v.direct = DirectLight::Photons;
    variants.push_back({"direct by photons", v});
    v = base;
    v.counting = CountingRule::Alpha;
    variants.push_back({"alpha counting", v});
    for (const Variant& variant : variants) {
        Image other = blockMeans(render(scene, variant.settings), 8);
        ImageError error = compareImages(other, reference);
        EXPECT_LT(error.relMse, 2e-3) << variant.name;
    }
    // The comparison can fail: a scene with a dimmer light is far outside that tolerance.
    Scene dimmer = scene;
    for (Light& light : dimmer.lights) light.radiance.x *= 0.8f, light.power.x *= 0.8f;
    EXPECT_GT(compareImages(blockMeans(render(dimmer, base), 8), reference).relMse, 5e-3);
}

TEST(Render, SameSeedSameImage) {
    Scene scene = smallSphere();
    scene.render.photons = 1'000'000;
    scene.render.batch = 250'000;
    for (UpdateRule rule : {UpdateRule::Batch, UpdateRule::PerPhoton}) {
        RenderSettings settings = scene.render;
        settings.update = rule;
        Image a = render(scene, settings), b = render(scene, settings);
        settings.seed += 1;
        double sameSeed = compareImages(a, b).relMse, otherSeed = compareImages(render(scene, settings), a).relMse;
        EXPECT_GT(otherSeed, 1e-5) << "the seed must matter";
        // Batch rule: the same photons reach the same HitPoints; only the order of the float
        // atomic additions differs, so the images agree to float rounding.
        // Per-photon rule: which photon gets which count k depends on the race between
        // work-items, so the same seed agrees far better than another seed, but not bitwise.
        if (rule == UpdateRule::Batch) EXPECT_LT(sameSeed, 1e-9);
        else EXPECT_LT(sameSeed, 0.25 * otherSeed) << "same seed " << sameSeed << ", other seed " << otherSeed;
    }
}

TEST(Render, BatchSizeDoesNotChangeTheImage) {
    // Photon i gets the same random numbers whatever the batch it falls in; the batch rule's
    // shrink schedule differs, which the estimate must not notice beyond the noise.
    Scene scene = floorScene();
    RenderSettings a = scene.render, b = scene.render;
    a.photons = b.photons = 2'000'000;
    a.batch = 2'000'000;
    b.batch = 100'000;
    b.update = a.update = UpdateRule::Batch;
    ImageError error = compareImages(blockMeans(render(scene, b), 4), blockMeans(render(scene, a), 4));
    EXPECT_LT(error.relMse, 1e-3);
}

TEST(Skips, NoSkipGivesTheSameImage) {
    Scene scene = smallSphere();
    RenderSettings skipping = scene.render, everything = scene.render;
    everything.skips = Skips{false, false, false, false, false};
    Image a = blockMeans(render(scene, skipping), 8), b = blockMeans(render(scene, everything), 8);
    EXPECT_LT(compareImages(a, b).relMse, 2e-3);
}

TEST(Skips, PhotonPassIsSkippedWhereNothingCanBounceLight) {
    Scene floor = floorScene(); // one plane under a point light: no indirect light exists
    ASSERT_FALSE(floor.canInterreflect());
    EXPECT_TRUE(smallSphere().canInterreflect());
    RenderSettings skipping = floor.render, tracing = floor.render;
    skipping.direct = tracing.direct = DirectLight::Rays;
    skipping.photons = tracing.photons = 1'000'000;
    tracing.skips.photonPass = false;
    Renderer renderer(floor, skipping, ppmcl::testing::context());
    renderer.begin();
    EXPECT_FALSE(renderer.photonPassNeeded());
    while (!renderer.finished()) renderer.step(skipping.batch);
    EXPECT_EQ(renderer.stats().photonsAccepted, 0u);
    Image skipped = renderer.snapshot(), traced = render(floor, tracing);
    EXPECT_LT(compareImages(skipped, traced).relMse, 1e-9); // photons carried nothing: identical
}

TEST(Skips, BlackSurfacesStoreNoHitPoints) {
    Scene scene = smallSphere();
    scene.materials[scene.primitives[0].type == PRIMITIVE_QUAD ? scene.primitives[0].material : scene.primitives[1].material].color =
        float4{0, 0, 0, 0};
    RenderSettings skipping = scene.render, storing = scene.render;
    skipping.photons = storing.photons = 200'000;
    storing.skips.zeroWeight = false;
    Renderer a(scene, skipping, ppmcl::testing::context()), b(scene, storing, ppmcl::testing::context());
    a.begin();
    b.begin();
    EXPECT_LT(a.stats().hitPoints, b.stats().hitPoints / 10);
    while (!a.finished()) a.step(skipping.batch);
    while (!b.finished()) b.step(storing.batch);
    EXPECT_LT(compareImages(a.snapshot(), b.snapshot()).relMse, 1e-9);
}

TEST(Skips, SecondBuildComesFromTheProgramCache) {
    std::string directory = ::testing::TempDir() + "/ppmcl-program-cache";
    std::filesystem::remove_all(directory);
    setenv("XDG_CACHE_HOME", directory.c_str(), 1);
    OpenClContext& opencl = ppmcl::testing::context();
    opencl.buildProgram("ppmcl.cl", "-D EYE_STACK_SIZE=8 -D MIN_PATH_WEIGHT=1e-4f -D HAS_SPHERES");
    EXPECT_FALSE(opencl.lastBuildWasCached());
    opencl.buildProgram("ppmcl.cl", "-D EYE_STACK_SIZE=8 -D MIN_PATH_WEIGHT=1e-4f -D HAS_SPHERES");
    EXPECT_TRUE(opencl.lastBuildWasCached());
    opencl.buildProgram("ppmcl.cl", "-D EYE_STACK_SIZE=16 -D MIN_PATH_WEIGHT=1e-4f -D HAS_SPHERES");
    EXPECT_FALSE(opencl.lastBuildWasCached()) << "other options, another program";
    unsetenv("XDG_CACHE_HOME");
}

TEST(Skips, EmissionGuidingKeepsTheImage) {
    Scene scene = smallSphere();
    std::vector<Light> guided = guidedLights(scene, true);
    ASSERT_EQ(guided.size(), 1u);
    // The light is above everything (y 6 > 2) but inside the floor's x and z range.
    EXPECT_EQ(guided[0].emissionSigns.y, -1.0f);
    EXPECT_EQ(guided[0].emissionSigns.x, 0.0f);
    EXPECT_EQ(guided[0].emissionSigns.w, 0.5f);
    RenderSettings on = scene.render, off = scene.render;
    off.skips.guiding = false;
    EXPECT_LT(compareImages(blockMeans(render(scene, on), 8), blockMeans(render(scene, off), 8)).relMse, 2e-3);

    // Geometry all around the light: nothing to skip, emission stays uniform.
    Scene enclosed = parseScene(R"({
      "camera": {"eye": [0, 0, 0.5], "look_at": [0, 0, -1], "fov_y": 60, "width": 8, "height": 8},
      "materials": {"wall": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
      "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 2, "material": "wall"}],
      "lights": [{"type": "point", "position": [0, 0, 0], "intensity": [10, 10, 10]}]})", "enclosed.json");
    Light uniform = guidedLights(enclosed, true)[0];
    EXPECT_EQ(uniform.emissionSigns.w, 1.0f);
    EXPECT_EQ(uniform.emissionSigns.x, 0.0f);
}
