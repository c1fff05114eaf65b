// End to end through the Renderer API: against the closed form, between modes, and repeatably.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "film/metrics.h"
#include "opencl_fixture.h"
#include "render/renderer.h"
#include "scene/emission_guide.h"
#include "scene/scene_loader.h"
#include "test_scenes.h"

using namespace ppmcl;
using nlohmann::json;
using ppmcl::testing::smallSphere;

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

// A sphere light 2 mm across, 2 m up, lights the floor as a point light of intensity P / 4 pi.
// Its cone is 1 - cos = 1e-7 to 5e-7 wide, under float's step at 1 (6e-8) by a few: computed as
// 1 - sqrt(1 - sin^2) in float, the shadow rays' solid angle was off by up to 15 % per HitPoint.
TEST(Render, TinySphereLightShinesLikeAPointLight) {
    Scene point = floorScene(), sphere = floorScene();
    Light& light = sphere.lights[0];
    light.type = LIGHT_SPHERE;
    light.position.w = 0.001f;
    light.radiance = float4{float(light.power.x / (M_PI * 4 * M_PI * 1e-6)), 0, 0, 0};
    light.radiance.y = light.radiance.z = light.radiance.x;
    RenderSettings settings = point.render;
    settings.photons = 1'000'000;
    settings.direct = DirectLight::Rays;
    settings.directSamplesPerBatch = 1; // the cone is so narrow that one sample is exact
    Image a = blockMeans(render(point, settings), 4), b = blockMeans(render(sphere, settings), 4);
    double worst = 0;
    for (size_t i = 0; i < a.rgb.size(); ++i) worst = std::max(worst, std::fabs(double(b.rgb[i]) / a.rgb[i] - 1));
    EXPECT_LT(worst, 0.002);
}

TEST(Render, UpdateRulesAndDirectModesAgreeOnSphere) {
    Scene scene = smallSphere();
    RenderSettings base = scene.render;
    base.direct = DirectLight::Rays;
    Image reference = blockMeans(render(scene, base), 8);
    // Bounds about 2.5x the measured differences: 3.3e-4 (batch rule), 4.4e-4 (direct by
    // photons: the modes' radius blur differs), 8.8e-6 (alpha counting); seed noise 4.2e-6.
    struct Variant { const char* name; RenderSettings settings; double bound; };
    std::vector<Variant> variants;
    RenderSettings v = base;
    v.update = UpdateRule::Batch;
    variants.push_back({"batch update", v, 1e-3});
    v = base;
    v.direct = DirectLight::Photons;
    variants.push_back({"direct by photons", v, 1e-3});
    v = base;
    v.counting = CountingRule::Alpha;
    variants.push_back({"alpha counting", v, 3e-5});
    for (const Variant& variant : variants) {
        Image other = blockMeans(render(scene, variant.settings), 8);
        ImageError error = compareImages(other, reference);
        std::printf("8x8 block relMSE, %s against the default: %.2e\n", variant.name, error.relMse);
        EXPECT_LT(error.relMse, variant.bound) << variant.name;
    }
    // The comparison can fail: a light 6 % dimmer in every channel is outside 1e-3.
    Scene dimmer = scene;
    for (Light& light : dimmer.lights) {
        light.radiance = float4{light.radiance.x * 0.94f, light.radiance.y * 0.94f, light.radiance.z * 0.94f, 0};
        light.power = float4{light.power.x * 0.94f, light.power.y * 0.94f, light.power.z * 0.94f, 0};
    }
    double dimmerRelMse = compareImages(blockMeans(render(dimmer, base), 8), reference).relMse;
    std::printf("8x8 block relMSE, 6%% dimmer light: %.2e\n", dimmerRelMse);
    EXPECT_GT(dimmerRelMse, 1e-3);
}

// PoCL's x86 CPU device updates HitPoints under a lock word, other devices by an atomic per
// field (kernels/hitpoint_update.h); on the former both forms run here, and the exchange form
// must give the locked form's image as closely as the same seed does (elsewhere both images
// are the exchange form's).
TEST(Render, SameSeedSameImage) {
    Scene scene = smallSphere();
    scene.render.photons = 1'000'000;
    scene.render.batch = 250'000;
    for (UpdateRule rule : {UpdateRule::Batch, UpdateRule::PerPhoton}) {
        RenderSettings settings = scene.render;
        settings.update = rule;
        RenderSettings exchange = settings, otherSeed = settings;
        exchange.updateLocks = false;
        otherSeed.seed += 1;
        Image a = render(scene, settings), b = render(scene, settings);
        double sameSeed = compareImages(a, b).relMse, otherSeedError = compareImages(render(scene, otherSeed), a).relMse;
        double otherForm = compareImages(render(scene, exchange), a).relMse;
        std::printf("%s rule: same seed %.2e, compare-exchange updates %.2e, another seed %.2e\n", toString(rule), sameSeed,
                    otherForm, otherSeedError);
        EXPECT_GT(otherSeedError, 1e-5) << "the seed must matter";
        // Batch rule: the same photons reach the same HitPoints; only the order of the float
        // atomic additions differs, so the images agree to float rounding.
        // Per-photon rule: which photon gets which count k depends on the race between
        // work-items, so the same seed agrees far better than another seed, but not bitwise.
        for (double difference : {sameSeed, otherForm}) {
            if (rule == UpdateRule::Batch) EXPECT_LT(difference, 1e-9);
            else EXPECT_LT(difference, 0.25 * otherSeedError) << "same seed " << sameSeed << ", other form " << otherForm
                                                             << ", other seed " << otherSeedError;
        }
    }
}

// The HitPoint tree's split changes where HitPoints sit in it, not which photons and shadow
// samples they get (direct.cl: a stochastic pass's samples by pixel; a fixed pass's by the
// HitPoint's statistics, whose index is its place in the tree): under the batch rule, whose sums do not depend on the photons' order, either split gives
// the same image to float rounding, for the stochastic eye pass with shadow rays to an area
// light (random samples) and for the fixed one with photons only (whose statistics follow
// the tree's order).
TEST(Render, TreeSplitDoesNotChangeTheImage) {
    Scene scene = loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/cornell-box.json");
    scene.camera.width = 96;
    scene.camera.height = 96;
    scene.render.photons = 400'000;
    scene.render.batch = 100'000;
    scene.render.update = UpdateRule::Batch;
    for (EyeMode eye : {EyeMode::Stochastic, EyeMode::Fixed}) {
        RenderSettings median = scene.render;
        median.eye = eye;
        median.direct = eye == EyeMode::Stochastic ? DirectLight::Rays : DirectLight::Photons;
        RenderSettings morton = median, otherSeed = median;
        median.treeSplit = HitPointTreeSplit::Median;
        morton.treeSplit = HitPointTreeSplit::Morton;
        otherSeed.treeSplit = HitPointTreeSplit::Median;
        otherSeed.seed += 1;
        auto renderWithTree = [&](const RenderSettings& settings, HitPointTree* tree) {
            Renderer renderer(scene, settings, ppmcl::testing::context());
            renderer.begin();
            while (!renderer.finished()) renderer.step(settings.batch);
            *tree = renderer.hitPointTree();
            return renderer.snapshot();
        };
        HitPointTree medianTree, mortonTree;
        Image a = renderWithTree(median, &medianTree), b = renderWithTree(morton, &mortonTree);
        EXPECT_FALSE(medianTree == mortonTree) << "the setting must reach the " << toString(eye) << " eye pass's tree";
        double split = compareImages(b, a).relMse, noise = compareImages(render(scene, otherSeed), a).relMse;
        std::printf("%s eye pass: Morton against median %.2e, another seed %.2e\n", toString(eye), split, noise);
        EXPECT_GT(noise, 1e-5) << "the seed must matter";
        EXPECT_LT(split, 1e-9) << toString(eye);
    }
}

// Devices without fp64 or 64-bit atomics sum in float and drain into compensated float pairs
// on the device; on this device both paths run, and must give the same image as double sums
// (closer than another seed's image, which differs by the noise).
TEST(Render, FloatSumsGiveTheDoubleSumsImage) {
    Scene scene = smallSphere();
    RenderSettings doubles = scene.render, floats = scene.render, otherSeed = scene.render;
    floats.doubleSums = false;
    otherSeed.seed += 1;
    Image a = render(scene, doubles), c = render(scene, otherSeed);
    double noise = compareImages(c, a).relMse;
    // Both forms of the update (kernels/hitpoint_update.h) have a float sum of their own (both
    // run where the device takes locks: kernel_options.h, takesUpdateLocks).
    for (bool locks : {true, false}) {
        floats.updateLocks = locks;
        double same = compareImages(render(scene, floats), a).relMse;
        EXPECT_LT(same, 1e-6) << (locks ? "locked" : "compare-exchange");
        EXPECT_LT(same, noise / 100) << (locks ? "locked" : "compare-exchange") << ": float " << same << ", another seed " << noise;
    }
}

TEST(Render, BatchSizeDoesNotChangeTheImage) {
    // Photon i gets the same random numbers whatever the batch it falls in; the batch rule's
    // shrink schedule differs, which the estimate must not notice beyond the noise. Direct light
    // by photons, so that the photons make the image (by shadow rays this floor has no photon pass).
    Scene scene = floorScene();
    RenderSettings a = scene.render, b = scene.render;
    a.photons = b.photons = 2'000'000;
    a.batch = 2'000'000;
    b.batch = 100'000;
    b.update = a.update = UpdateRule::Batch;
    a.direct = b.direct = DirectLight::Photons;
    Renderer renderer(scene, b, ppmcl::testing::context());
    renderer.begin();
    while (!renderer.finished()) renderer.step(b.batch);
    EXPECT_GT(renderer.stats().photonsAccepted, 0u);
    Image small = renderer.snapshot(), large = render(scene, a);
    // Measured 3.0e-6 with independent photons, 2.7e-5 with the emission strata of
    // kernels/emission.h (a batch that ends inside a block has its photons over part of the
    // tiles, and the batch rule shrinks by each HitPoint's share), where another seed differs
    // by 1.8e-4; bound 3e-5.
    double error = compareImages(blockMeans(small, 4), blockMeans(large, 4)).relMse;
    std::printf("4x4 block relMSE: batch 100k vs 2M %.2e\n", error);
    EXPECT_LT(error, 3e-5);
}

TEST(Skips, NoSkipGivesTheSameImage) {
    Scene scene = smallSphere();
    RenderSettings skipping = scene.render, everything = scene.render;
    everything.skips = Skips::none();
    Image a = blockMeans(render(scene, skipping), 8), b = blockMeans(render(scene, everything), 8);
    EXPECT_LT(compareImages(a, b).relMse, 2e-3);
}

TEST(Skips, PhotonPassIsSkippedWhereNothingCanBounceLight) {
    Scene floor = floorScene(); // one plane under a point light: no indirect light exists
    ASSERT_FALSE(floor.canInterreflect());
    EXPECT_TRUE(smallSphere().canInterreflect());
    Scene ball = loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/lit-ball.json");
    EXPECT_FALSE(ball.canInterreflect()) << "a lone sphere lit from outside";
    ball.lights[0].position = float4{0, 0.5f, 0, 0};
    EXPECT_TRUE(ball.canInterreflect()) << "lit from inside, the sphere lights itself";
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
    // A black diffuse ball on a grey floor: the ball's HitPoints are not stored, the floor's
    // image (lit by photons, direct light included) must not change.
    Scene scene = parseScene(R"({
      "camera": {"eye": [0, 2.2, 6.5], "look_at": [0, 0.8, 0], "fov_y": 40, "width": 64, "height": 48},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.75, 0.75, 0.75]}, "black": {"type": "diffuse", "albedo": [0, 0, 0]}},
      "shapes": [{"type": "quad", "corner": [-8, 0, -8], "edge1": [0, 0, 16], "edge2": [16, 0, 0], "material": "floor"},
                 {"type": "sphere", "center": [0, 1, 0], "radius": 1, "material": "black"}],
      "lights": [{"type": "point", "position": [4, 6, 3], "intensity": [100, 100, 100]}],
      "render": {"initial_radius": 0.1, "batch": 100000, "update": "batch", "direct": "photons", "eye": "fixed"}})", "black-ball.json");
    // The fixed eye pass, where the images must be the same to the bit. In a stochastic one a
    // black HitPoint would also count its pixel's photons, shrinking its radius: the same image
    // only within the noise.
    RenderSettings skipping = scene.render, storing = scene.render;
    skipping.photons = storing.photons = 200'000;
    storing.skips.zeroWeight = false;
    Renderer a(scene, skipping, ppmcl::testing::context()), b(scene, storing, ppmcl::testing::context());
    a.begin();
    b.begin();
    EXPECT_GT(a.stats().hitPoints, 0u);
    EXPECT_LT(a.stats().hitPoints, b.stats().hitPoints * 0.9) << "the ball covers about a sixth of the image";
    while (!a.finished()) a.step(skipping.batch);
    while (!b.finished()) b.step(storing.batch);
    Image skipped = a.snapshot(), stored = b.snapshot();
    double sum = 0;
    for (float v : skipped.rgb) sum += v;
    EXPECT_GT(sum, 0.0) << "the floor is lit: the comparison is not of two black images";
    EXPECT_GT(a.stats().photonsAccepted, 0u);
    EXPECT_LT(compareImages(skipped, stored).relMse, 1e-9);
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
    std::vector<Light> guided = guideEmission(scene, Skips{}, 4).lights;
    ASSERT_EQ(guided.size(), 1u);
    // The light is above everything (y 6 > 2) but inside the floor's x and z range.
    EXPECT_EQ(guided[0].emissionSigns.y, -1.0f);
    EXPECT_EQ(guided[0].emissionSigns.x, 0.0f);
    EXPECT_EQ(guided[0].emissionSigns.w, 0.5f);
    RenderSettings on = scene.render, off = scene.render;
    on.skips.causticGuiding = off.skips.causticGuiding = false;
    off.skips.guiding = false;
    EXPECT_LT(compareImages(blockMeans(render(scene, on), 8), blockMeans(render(scene, off), 8)).relMse, 2e-3);

    // Geometry all around the light: nothing to skip, emission stays uniform.
    Scene enclosed = parseScene(R"({
      "camera": {"eye": [0, 0, 0.5], "look_at": [0, 0, -1], "fov_y": 60, "width": 8, "height": 8},
      "materials": {"wall": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
      "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 2, "material": "wall"}],
      "lights": [{"type": "point", "position": [0, 0, 0], "intensity": [10, 10, 10]}]})", "enclosed.json");
    Light uniform = guideEmission(enclosed, Skips{}, 4).lights[0];
    EXPECT_EQ(uniform.emissionSigns.w, 1.0f);
    EXPECT_EQ(uniform.emissionSigns.x, 0.0f);
}

// Caustic guiding aims half of a point light's photons at the glass: the image must not move
// beyond the noise, on sphere and where diffuse geometry surrounds the light (a glass ball
// beside the light inside a closed diffuse sphere, seen from inside).
TEST(Skips, CausticGuidingKeepsTheImage) {
    Scene sphere = smallSphere();
    ASSERT_EQ(guideEmission(sphere, Skips{}, 4).causticLights, 1);
    RenderSettings on = sphere.render, off = sphere.render;
    off.skips.causticGuiding = false;
    Image guided = render(sphere, on), uniform = render(sphere, off);
    double relMse = compareImages(blockMeans(guided, 8), blockMeans(uniform, 8)).relMse;
    EXPECT_LT(relMse, 5e-4);
    // A 5 % dimmer image is caught: the check can fail.
    Image dimmer = uniform;
    for (float& v : dimmer.rgb) v *= 0.95f;
    double dimmerRelMse = compareImages(blockMeans(guided, 8), blockMeans(dimmer, 8)).relMse;
    EXPECT_GT(dimmerRelMse, 2 * relMse);
    std::printf("sphere, 8x8 block relMSE: caustic guiding on vs off %.2e; vs off and 5%% dimmer %.2e\n", relMse, dimmerRelMse);

    Scene room = parseScene(R"({
      "camera": {"eye": [0, 0, 2.5], "look_at": [0, -1, 0], "fov_y": 70, "width": 48, "height": 48},
      "materials": {"wall": {"type": "diffuse", "albedo": [0.6, 0.6, 0.6]},
                    "glass": {"type": "glass", "ior": 1.5, "tint": [1, 1, 1]}},
      "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 3, "material": "wall"},
                 {"type": "sphere", "center": [0.8, -1.2, 0], "radius": 0.6, "material": "glass"}],
      "lights": [{"type": "point", "position": [0, 1.5, 0], "intensity": [10, 10, 10]}],
      "render": {"photons": 4000000, "batch": 1000000, "initial_radius": 0.15}})", "room.json");
    EmissionGuide guide = guideEmission(room, Skips{}, 4);
    ASSERT_EQ(guide.causticLights, 1);
    EXPECT_EQ(guide.lights[0].emissionSigns.w, 1.0f) << "geometry all around: no half-space to skip";
    on = off = room.render;
    off.skips.causticGuiding = false;
    relMse = compareImages(blockMeans(render(room, on), 8), blockMeans(render(room, off), 8)).relMse;
    EXPECT_LT(relMse, 5e-4);
    std::printf("room, 8x8 block relMSE: caustic guiding on vs off %.2e\n", relMse);

    // A sphere light's cosine-weighted directions are guided as a bounce's are.
    Scene clear = loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/sphere-clear.json");
    clear.camera.width = 160;
    clear.camera.height = 120;
    clear.render.photons = 4'000'000;
    clear.render.initialRadius = 0.1;
    on = off = clear.render;
    off.skips.causticGuiding = false;
    relMse = compareImages(blockMeans(render(clear, on), 8), blockMeans(render(clear, off), 8)).relMse;
    EXPECT_LT(relMse, 5e-4);
    std::printf("sphere-clear, 8x8 block relMSE: caustic guiding on vs off %.2e\n", relMse);
}

// A diffuse ball under a point light, nothing else: the ball's far side faces no light and no
// surface, so its HitPoints are not stored, and the image does not change at all.
TEST(Skips, HitPointsFacingAwayFromAllLightAreNotStored) {
    Scene ball = parseScene(R"({
      "camera": {"eye": [3, 0, 0], "look_at": [0, 0, 0], "fov_y": 40, "width": 48, "height": 48},
      "materials": {"white": {"type": "diffuse", "albedo": [0.8, 0.8, 0.8]}},
      "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "white"}],
      "lights": [{"type": "point", "position": [0, 4, 0], "intensity": [10, 10, 10]}],
      "render": {"photons": 1000000, "batch": 500000, "initial_radius": 0.1}})", "ball.json");
    for (DirectLight direct : {DirectLight::Photons, DirectLight::Rays}) {
        RenderSettings skipping = ball.render, storing = ball.render;
        skipping.direct = storing.direct = direct;
        storing.skips.facingAway = false;
        Renderer a(ball, skipping, ppmcl::testing::context()), b(ball, storing, ppmcl::testing::context());
        a.begin();
        b.begin();
        // The light at height 4 sees the cap above y = 1/4 of the unit ball; from the side the
        // camera sees about that share of the ball lit, the rest facing away.
        EXPECT_GT(a.stats().hitPointsFacingAway, b.stats().hitPoints / 3) << toString(direct);
        EXPECT_EQ(a.stats().hitPoints + a.stats().hitPointsFacingAway, b.stats().hitPoints);
        while (!a.finished()) a.step(skipping.batch);
        while (!b.finished()) b.step(storing.batch);
        Image skipped = a.snapshot(), stored = b.snapshot();
        if (direct == DirectLight::Rays) {
            // Shadow rays and bounced photons alike never reach the far side: same image.
            EXPECT_EQ(a.stats().photonsAccepted, b.stats().photonsAccepted);
            EXPECT_LT(compareImages(skipped, stored).relMse, 1e-9);
            continue;
        }
        // With direct light by photons, a far-side HitPoint within its radius of the
        // terminator takes photons landing on the lit side: blur, which shrinks with the
        // radius, since its exact radiance is zero. Not storing it removes only that light.
        EXPECT_LE(a.stats().photonsAccepted, b.stats().photonsAccepted);
        EXPECT_GT(a.stats().photonsAccepted, b.stats().photonsAccepted * 0.95);
        EXPECT_LT(compareImages(skipped, stored).relMse, 1e-4);
        // Per pixel the compare-exchange race reorders photons (see Render.SameSeedSameImage), so
        // only the total is checked: it can only lose that blur.
        double skippedTotal = 0, storedTotal = 0;
        for (size_t i = 0; i < skipped.rgb.size(); ++i) { skippedTotal += skipped.rgb[i]; storedTotal += stored.rgb[i]; }
        EXPECT_LT(skippedTotal, storedTotal * 1.0001);
    }
}
