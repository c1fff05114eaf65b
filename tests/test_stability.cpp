// Numerical stability: the estimator where float32 breaks (shared/PPM-MATH.md), parameters at
// their edges, scaled scenes, geometric edge cases, energy balance, and random scenes.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <fstream>
#include <random>

#include "accel/bvh.h"
#include "film/metrics.h"
#include "kernels/shared/geometry.h"
#include "kernels/shared/estimator.h"
#include "opencl_fixture.h"
#include "render/radius_schedule.h"
#include "render/renderer.h"
#include "scene/scene_loader.h"

using namespace ppmcl;
using namespace ppmcl::testing;
using nlohmann::json;

namespace {

// Sum over k < K of 1 / R^2(k) in closed form: with R^2(k) = R0^2 G(k+a) G(b) / (G(a) G(k+b)),
// sum_{k<K} G(k+b)/G(k+a) = [G(K+b)/G(K+a-1) - G(b)/G(a-1)] / (b - a + 1)  (telescoping).
long double referenceFluxOverRadius2(double r0, double alpha, CountingRule counting, unsigned long long K) {
    long double a = counting == CountingRule::Unit ? alpha : 1.0L, b = counting == CountingRule::Unit ? 1.0L : 1.0L / alpha;
    long double head = std::exp(std::lgamma(K + b) - std::lgamma(K + a - 1));
    long double tail = a == 1.0L ? 0.0L : std::tgamma(b) / std::tgamma(a - 1); // 1/G(0) = 0
    long double sum = (head - tail) / (b - a + 1);
    return sum * std::tgamma(a) / (std::tgamma(b) * r0 * r0);
}

Image render(const Scene& scene, const RenderSettings& settings) {
    Renderer renderer(scene, settings, context());
    renderer.begin();
    while (!renderer.finished()) renderer.step(settings.batch);
    return renderer.snapshot();
}

void expectFiniteNonNegative(const Image& image, const std::string& what) {
    for (float v : image.rgb) {
        ASSERT_TRUE(std::isfinite(v)) << what;
        ASSERT_GE(v, 0.0f) << what;
    }
}

Scene smallScene(const std::string& name, int width, int height, uint64_t photons) {
    Scene scene = loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/" + name + ".json");
    scene.camera.width = width;
    scene.camera.height = height;
    scene.render.photons = photons;
    scene.render.batch = std::min<uint64_t>(photons, 500'000);
    return scene;
}

// Every length times s, intensities and powers times s^2: the same image in other units.
Scene scaled(Scene scene, float s) {
    scene.camera.eye *= s;
    scene.camera.lookAt *= s;
    for (Primitive& p : scene.primitives) {
        p.a = float4{p.a.x * s, p.a.y * s, p.a.z * s, p.a.w * s};
        p.edge1 = float4{p.edge1.x * s, p.edge1.y * s, p.edge1.z * s, 0};
        p.edge2 = float4{p.edge2.x * s, p.edge2.y * s, p.edge2.z * s, 0};
    }
    for (Light& l : scene.lights) {
        l.position = float4{l.position.x * s, l.position.y * s, l.position.z * s, l.position.w * s};
        float s2 = s * s;
        l.power = float4{l.power.x * s2, l.power.y * s2, l.power.z * s2, 0};
        if (l.type == LIGHT_POINT) l.radiance = float4{l.radiance.x * s2, l.radiance.y * s2, l.radiance.z * s2, 0};
    }
    scene.render.initialRadius *= s;
    finalizeScene(scene);
    return scene;
}

} // namespace

// 10^8 photons, one at a time, into one HitPoint, drained per chunk of 4M (a batch in which
// this HitPoint gets every photon: the worst case). Returns the largest relative error of
// the flux sum at any decade; R^2 and the count are checked on the way.
double longRunPerPhoton(CountingRule counting, bool allowDoubleSums) {
    cl::Program program = buildUnitTestProgram("-D UPDATE_PER_PHOTON", allowDoubleSums);
    cl::Kernel feed(program, "feedOneHitPoint"), endBatch(program, "endBatch");
    const double r0 = 1.0, alpha = 0.5;
    RadiusSchedule schedule = makeRadiusSchedule(r0, alpha, counting);
    cl::Buffer table = buffer(schedule.radius2), state = buffer(std::vector<HitPointState>{perPhotonState()});
    cl::Buffer totals = buffer(std::vector<cl_ulong>(4, 0));
    unsigned long long fed = 0;
    double worst = 0;
    for (unsigned long long decade = 10; decade <= 100'000'000ULL; decade *= 10) {
        while (fed < decade) {
            unsigned chunk = unsigned(std::min<unsigned long long>(decade - fed, 4'000'000));
            run(feed, chunk, state, 0.0f, float4{1, 1, 1, 0}, table, schedule.tail(),
                cl_uint(chunk));
            // The renderer's own drain (kernels/batch.cl), as between its batches.
            run(endBatch, 1, state, cl_uint(1), float(alpha), totals);
            fed += chunk;
        }
        std::vector<cl_ulong> raw = read<cl_ulong>(totals, 4);
        double drained;
        if (allowDoubleSums && doubleSums()) {
            std::memcpy(&drained, &raw[0], sizeof drained);
        } else {
            float pairs[8]; // compensated float pairs hi[0..2], lo[0..2]
            std::memcpy(pairs, raw.data(), sizeof pairs);
            drained = double(pairs[0]) + pairs[3];
        }
        HitPointState s = read<HitPointState>(state, 1)[0];
        EXPECT_EQ(s.count, fed);
        double radius2 = radius2AfterPhotons(s.count, schedule.radius2.data(), schedule.tail());
        EXPECT_NEAR(radius2 / double(referenceRadius2(r0, alpha, counting, fed)), 1.0, 1e-3) << fed << " photons";
        worst = std::max(worst, std::fabs(double(drained / referenceFluxOverRadius2(r0, alpha, counting, fed)) - 1));
    }
    // The naive update, R^2 *= (N + alpha)/(N + 1) in float, has stopped shrinking by now
    // ((1e8 + 0.5) / (1e8 + 1) rounds to 1 in float); the table and tail have not:
    EXPECT_LT(radius2AfterPhotons(100'000'000u, schedule.radius2.data(), schedule.tail()),
              radius2AfterPhotons(50'000'000u, schedule.radius2.data(), schedule.tail()));
    return worst;
}

class LongRunPerPhoton : public ::testing::TestWithParam<CountingRule> {};

TEST_P(LongRunPerPhoton, StaysOnTheDoublePrecisionReference) {
    if (!doubleSums()) GTEST_SKIP() << "device without fp64 and 64-bit atomics: see FloatSumsLoseDigits";
    EXPECT_LT(longRunPerPhoton(GetParam(), true), 1e-3);
}

// The float fallback (devices without fp64 or 64-bit atomics) and the naive renderer: a
// float sum of millions of photons at one HitPoint drifts past 1e-3. This is why the batch
// sums are doubles where the device allows, and drained every batch on the host.
TEST_P(LongRunPerPhoton, FloatSumsLoseDigits) { EXPECT_GT(longRunPerPhoton(GetParam(), false), 1e-3); }

INSTANTIATE_TEST_SUITE_P(Counting, LongRunPerPhoton, ::testing::Values(CountingRule::Unit, CountingRule::Alpha));

// 10^9 photons in batches into one HitPoint (the batch rule's shrink, batch by batch).
// alpha 0.5 alone cannot see alpha and 1 - alpha swapped in the shrink ratio; 0.7 can.
class LongRunBatch : public ::testing::TestWithParam<std::tuple<CountingRule, double>> {};

TEST_P(LongRunBatch, StaysOnTheDoublePrecisionReference) {
    auto [counting, alpha] = GetParam();
    cl::Program program = buildUnitTestProgram(std::string("-D UPDATE_BATCH") + (counting == CountingRule::Unit ? " -D COUNTING_UNIT" : ""));
    cl::Kernel add(program, "addBatch"), endBatch(program, "endBatch");
    const double r0 = 1.0;
    HitPointState initial{};
    initial.radius2 = float(r0 * r0);
    cl::Buffer state = buffer(std::vector<HitPointState>{initial});
    long double radius2 = r0 * r0, tau = 0, n = 0;
    unsigned long long fed = 0, nextDecade = 10;
    while (fed < 1'000'000'000ULL) {
        unsigned m = unsigned(std::max<unsigned long long>(1, fed / 20)); // batches grow with the count, as photons do
        m = unsigned(std::min<unsigned long long>(m, 1'000'000'000ULL - fed));
        run(add, 1, state, cl_uint(m), float4{1, 1, 1, 0});
        run(endBatch, 1, state, cl_uint(1), float(alpha), buffer(std::vector<cl_ulong>(4, 0)));
        long double ratio = (n + alpha * m) / (n + m);
        radius2 *= ratio;
        tau = (tau + m) * ratio;
        n += counting == CountingRule::Unit ? m : alpha * m;
        fed += m;
        if (fed >= nextDecade) {
            HitPointState s = read<HitPointState>(state, 1)[0];
            EXPECT_EQ(s.count, fed);
            EXPECT_NEAR(s.radius2 / double(radius2), 1.0, 1e-3) << fed << " photons";
            EXPECT_NEAR(s.flux.x / double(tau), 1.0, 1e-3) << fed << " photons";
            nextDecade *= 10;
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Counting, LongRunBatch,
                         ::testing::Combine(::testing::Values(CountingRule::Unit, CountingRule::Alpha), ::testing::Values(0.5, 0.7)));

// The per-photon rule's drain without fp64 (compensated float pairs in endBatch): 100,000
// batches, each adding a batch sum of about 0.1 (the worst case again: one HitPoint), stay
// within 1e-9 of the long-double total, where a float running total drifts past 1e-5.
TEST(FloatDrain, CompensatedPairsKeepTheDigitsThatAFloatTotalLoses) {
    cl::Program program = buildUnitTestProgram("-D UPDATE_PER_PHOTON", false);
    cl::Kernel add(program, "addBatch"), endBatch(program, "endBatch");
    cl::Buffer state = buffer(std::vector<HitPointState>(1)), totals = buffer(std::vector<cl_ulong>(4, 0));
    const int batches = 100'000;
    long double reference = 0;
    for (int b = 0; b < batches; ++b) {
        float value = 0.1f * (1.0f + float(b % 7) / 7.0f);
        setKernelArguments(add, state, cl_uint(1), float4{value, value, value, 0});
        enqueueKernel(context().queue(), add, 1);
        setKernelArguments(endBatch, state, cl_uint(1), 0.5f, totals);
        enqueueKernel(context().queue(), endBatch, 1);
        reference += value; // a float running total would drift past 1e-5 here
    }
    std::vector<cl_ulong> raw = read<cl_ulong>(totals, 4);
    float pairs[8];
    std::memcpy(pairs, raw.data(), sizeof pairs);
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR((double(pairs[c]) + pairs[3 + c]) / double(reference), 1.0, 1e-9) << "channel " << c;
}

TEST(Counters, HitPointCountsSaturateInsteadOfWrapping) {
    for (UpdateForm form : {UpdateForm::Exchange, UpdateForm::Locked}) {
        if (!formRunsHere(form)) continue; // the renderer never runs it on this device
        cl::Program program = buildUnitTestProgram("-D UPDATE_PER_PHOTON" + updateFormOptions(form));
        cl::Kernel feed(program, "feedOneHitPoint");
        RadiusSchedule schedule = makeRadiusSchedule(1.0, 0.5, CountingRule::Unit);
        HitPointState nearlyFull = perPhotonState();
        nearlyFull.count = COUNT_SATURATED - 3;
        cl::Buffer table = buffer(schedule.radius2), state = buffer(std::vector<HitPointState>{nearlyFull});
        run(feed, 100, state, 0.0f, float4{1, 1, 1, 0}, table, schedule.tail(), cl_uint(100));
        HitPointState s = read<HitPointState>(state, 1)[0];
        EXPECT_EQ(s.count, COUNT_SATURATED) << updateFormName(form);
        // All 100 photons are summed, at the frozen radius (3 of them just before it froze).
        double frozenRadius2 = radius2AfterPhotons(COUNT_SATURATED, schedule.radius2.data(), schedule.tail());
        EXPECT_NEAR(batchSum(s, 0) * frozenRadius2 / 100, 1.0, 1e-4) << updateFormName(form);
        EXPECT_EQ(s.lock, 0u) << updateFormName(form);
    }
    EXPECT_EQ(saturatingAdd(COUNT_SATURATED - 5, 10), COUNT_SATURATED);
    EXPECT_EQ(saturatingAdd(7, 10), 17u);
}

TEST(Counters, PhotonStreamsBeyondTwoToThe32AreDistinct) {
    cl::Program program = buildUnitTestProgram("");
    cl::Kernel first(program, "firstRandom");
    std::vector<cl_ulong> streams;
    for (cl_ulong i = 0; i < 1000; ++i) {
        streams.push_back(i);
        streams.push_back(i + (cl_ulong(1) << 32)); // a 32-bit index would repeat photon i here
    }
    cl::Buffer out(context().context(), CL_MEM_WRITE_ONLY, streams.size() * sizeof(cl_uint));
    run(first, streams.size(), buffer(streams), out, cl_ulong(1), cl_int(streams.size()));
    auto values = read<cl_uint>(out, streams.size());
    int same = 0;
    for (size_t i = 0; i < values.size(); i += 2) same += values[i] == values[i + 1];
    EXPECT_LE(same, 1);
    static_assert(sizeof(RenderStats::photonsEmitted) == 8, "photons emitted are counted in 64 bits");
}

// Finite and non-negative, and lit about as the default settings light the scene: a black
// or a doubled image fails (the image mean within 15 % of the default's).
TEST(Parameters, AlphaAndRadiusAtTheirEdgesGiveFiniteImages) {
    Scene scene = smallScene("sphere", 48, 36, 200'000);
    auto mean = [](const Image& image) {
        double sum = 0;
        for (float v : image.rgb) sum += v;
        return sum / image.rgb.size();
    };
    const double reference = mean(render(scene, scene.render));
    double lowest = INFINITY, highest = 0;
    auto expectLit = [&](const Image& image, const std::string& what) {
        expectFiniteNonNegative(image, what);
        double ratio = mean(image) / reference;
        lowest = std::min(lowest, ratio);
        highest = std::max(highest, ratio);
        EXPECT_NEAR(ratio, 1.0, 0.15) << what; // measured 0.956 to 1.036
    };
    for (double alpha : {0.01, 0.1, 0.5, 0.9, 0.99})
        for (CountingRule counting : {CountingRule::Unit, CountingRule::Alpha})
            for (UpdateRule update : {UpdateRule::PerPhoton, UpdateRule::Batch}) {
                RenderSettings settings = scene.render;
                settings.alpha = alpha;
                settings.counting = counting;
                settings.update = update;
                expectLit(render(scene, settings), "alpha " + std::to_string(alpha));
            }
    for (double radius : {1e-4, 1e-2, 1.0, 10.0 * scene.extent()}) {
        RenderSettings settings = scene.render;
        settings.initialRadius = radius;
        expectLit(render(scene, settings), "radius " + std::to_string(radius));
    }
    std::printf("image means / the default's: %.3f to %.3f\n", lowest, highest);
}

TEST(Parameters, EveryAlphaConvergesToTheSameFloor) {
    // Where theory says so (a smooth irradiance), every alpha gives the closed form. Direct
    // light by photons: by shadow rays this floor has no photon pass, and alpha no effect.
    json floor = json::parse(R"({
      "camera": {"eye": [0, 4, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 20, "width": 8, "height": 8},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
      "shapes": [{"type": "quad", "corner": [-10, 0, -10], "edge1": [0, 0, 20], "edge2": [20, 0, 0], "material": "floor"}],
      "lights": [{"type": "point", "position": [0, 2, 0], "intensity": [10, 10, 10]}],
      "render": {"photons": 1000000, "initial_radius": 0.2, "batch": 500000}
    })");
    Scene scene = parseScene(floor.dump(), "floor.json");
    // Measured at 1M photons: 1.0008, 0.9968, 0.9939 for alpha 0.5, 0.7, 0.9; bound 1.5 %.
    // (Alpha 0.3 is still 2.5 % low at 1M and 1.2 % at 4M photons: it converges more slowly.)
    for (double alpha : {0.5, 0.7, 0.9}) {
        RenderSettings settings = scene.render;
        settings.alpha = alpha;
        settings.direct = DirectLight::Photons;
        Renderer renderer(scene, settings, context());
        renderer.begin();
        while (!renderer.finished()) renderer.step(settings.batch);
        Image image = renderer.snapshot();
        EXPECT_GT(renderer.stats().photonsAccepted, 0u);
        double ratio = 0;
        for (const HitPoint& h : renderer.hitPoints()) {
            double d2 = h.position.x * h.position.x + 4 + h.position.z * h.position.z;
            ratio += image.rgb[size_t(h.pixel) * 3] / (0.5 / M_PI * 10 * (2 / std::sqrt(d2)) / d2) / renderer.hitPoints().size();
        }
        std::printf("alpha %.1f: mean ratio to the closed form %.5f\n", alpha, ratio);
        EXPECT_NEAR(ratio, 1.0, 0.015) << "alpha " << alpha;
    }
}

// R0 0.1 scales with the scene (scaled() multiplies it); auto R0 (0: pixel footprints) must
// scale by itself, since the scene file gives no length for it.
TEST(Scale, SphereInMillimetresAndKilometresIsTheSameImage) {
    for (double radius : {0.1, 0.0}) {
        Scene scene = smallScene("sphere", 96, 72, 2'000'000);
        scene.render.initialRadius = radius;
        scene.render.direct = DirectLight::Rays;
        Image reference = blockMeans(render(scene, scene.render), 4);
        for (float s : {1e-3f, 1e3f}) {
            Scene other = scaled(scene, s);
            Image image = blockMeans(render(other, other.render), 4);
            std::string what = "scale " + std::to_string(s) + (radius > 0 ? ", R0 0.1" : ", R0 auto");
            expectFiniteNonNegative(image, what);
            double relMse = compareImages(image, reference).relMse;
            std::printf("%s: 4x4 block relMSE against metres %.2e\n", what.c_str(), relMse);
            // Measured over 3 runs of the stochastic eye pass (the per-photon race reorders
            // photons): 5e-8 to 1.2e-7 with R0 0.1, 1.6e-8 to 5.8e-8 with auto R0 (1.6e-8 with
            // the fixed eye pass). An absolute ray epsilon gives 4.9e-4 at the kilometre scale,
            // an auto R0 of a fixed length far more. Bound 5e-7.
            EXPECT_LT(relMse, 5e-7) << what;
        }
    }
}

TEST(Energy, ClosedDiffuseSphereWithALightInside) {
    // Radiance everywhere on the inside of a closed Lambertian sphere (albedo rho, radius r)
    // with an isotropic point light I at its centre: rho I / (pi r^2 (1 - rho)), all bounces.
    json sphere = json::parse(R"({
      "camera": {"eye": [0, 0, 0.5], "look_at": [0, 0, -1], "fov_y": 60, "width": 16, "height": 16},
      "materials": {"wall": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
      "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 2, "material": "wall"}],
      "lights": [{"type": "point", "position": [0, 0, 0], "intensity": [10, 10, 10]}],
      "render": {"photons": 4000000, "initial_radius": 0.3, "alpha": 0.8, "batch": 1000000, "max_depth": 32}
    })");
    Scene scene = parseScene(sphere.dump(), "sphere.json");
    double expected = 0.5 * 10 / (M_PI * 4 * 0.5); // truncated at depth 32: rho^32 ~ 2e-10
    for (DirectLight direct : {DirectLight::Photons, DirectLight::Rays}) {
        RenderSettings settings = scene.render;
        settings.direct = direct;
        Image image = render(scene, settings);
        double mean = 0;
        for (float v : image.rgb) mean += v / image.rgb.size();
        std::printf("direct %s: mean / closed form %.5f\n", toString(direct), mean / expected);
        // Measured 0.99851 (photons) and 0.99942 (rays). The photons' own noise: seeds 1 to 4
        // give 0.9985 to 1.0008 (direct photons), so the bound is 0.25 %, about 3 of its
        // standard deviations; a lost bounce or a wrong roulette weight is off by percents.
        EXPECT_NEAR(mean / expected, 1.0, 2.5e-3) << "direct " << toString(direct);
    }
}

TEST(Energy, ClearGlassBallAroundTheLightLosesNothing) {
    // A point light at the centre of a clear glass ball: rays leave it radially, and what the
    // surface reflects crosses the centre and leaves on the other side, so T / (1 - R) = 1:
    // the floor sees exactly what it sees without the ball (photon mapping carries it all).
    // The camera is below the ball, so no eye ray passes through it.
    json base = json::parse(R"({
      "camera": {"eye": [0, 1.5, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 60, "width": 16, "height": 16},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}, "glass": {"type": "glass", "ior": 1.5}},
      "shapes": [{"type": "quad", "corner": [-10, 0, -10], "edge1": [0, 0, 20], "edge2": [20, 0, 0], "material": "floor"}],
      "lights": [{"type": "point", "position": [0, 2, 0], "intensity": [10, 10, 10]}],
      "render": {"photons": 4000000, "initial_radius": 0.2, "alpha": 0.8, "batch": 1000000, "max_depth": 32}
    })");
    json withBall = base;
    withBall["shapes"].push_back({{"type", "sphere"}, {"center", {0, 2, 0}}, {"radius", 0.3}, {"material", "glass"}});
    Scene open = parseScene(base.dump(), "open.json"), enclosed = parseScene(withBall.dump(), "ball.json");
    Image a = render(open, open.render), b = render(enclosed, enclosed.render);
    double sumA = 0, sumB = 0;
    for (size_t i = 0; i < a.rgb.size(); ++i) { sumA += a.rgb[i]; sumB += b.rgb[i]; }
    std::printf("with the ball / without: %.5f\n", sumB / sumA);
    // Measured 0.99801; bound 0.5 %. This cannot see a wrong Fresnel split (any split gives
    // T / (1 - R) = 1): tests/test_references.cpp checks Fresnel against closed forms.
    EXPECT_NEAR(sumB / sumA, 1.0, 0.005);
}

TEST(Geometry, EdgeCasesRenderFinite) {
    // Tangent and grazing rays, total internal reflection, nested and touching glass,
    // a light inside glass, a camera inside a glass sphere: finite, non-negative, lit.
    const char* scenes[] = {
        R"({"camera": {"eye": [0, 1, 6], "look_at": [0, 1, 0], "fov_y": 40, "width": 32, "height": 24},
            "materials": {"floor": {"type": "diffuse", "albedo": [0.8,0.8,0.8]}, "glass": {"type": "glass", "ior": 1.5},
                          "dense": {"type": "glass", "ior": 2.4}},
            "shapes": [{"type": "quad", "corner": [-8,0,-8], "edge1": [0,0,16], "edge2": [16,0,0], "material": "floor"},
                       {"type": "sphere", "center": [0,1,0], "radius": 1, "material": "glass"},
                       {"type": "sphere", "center": [0,1,0], "radius": 0.5, "material": "dense"},
                       {"type": "sphere", "center": [2,1,0], "radius": 1, "material": "glass"}],
            "lights": [{"type": "point", "position": [0,1,0], "intensity": [50,50,50]},
                       {"type": "sphere", "center": [3,5,2], "radius": 0.3, "power": [500,500,500]}]})",
        R"({"camera": {"eye": [0, 1, 0.2], "look_at": [0, 0, -3], "fov_y": 90, "width": 32, "height": 24},
            "materials": {"floor": {"type": "diffuse", "albedo": [0.8,0.8,0.8]}, "glass": {"type": "glass", "ior": 1.5},
                          "mirror": {"type": "mirror"}},
            "shapes": [{"type": "quad", "corner": [-8,0,-8], "edge1": [0,0,16], "edge2": [16,0,0], "material": "floor"},
                       {"type": "sphere", "center": [0,1,0], "radius": 1, "material": "glass"},
                       {"type": "quad", "corner": [-8,0,-3], "edge1": [16,0,0], "edge2": [0,4,0], "material": "mirror"}],
            "lights": [{"type": "point", "position": [0,3.5,0], "intensity": [50,50,50]}]})",
        // the light grazes the floor: every photon arrives at a grazing angle
        R"({"camera": {"eye": [0, 3, 3], "look_at": [0, 0, 0], "fov_y": 60, "width": 32, "height": 24},
            "materials": {"floor": {"type": "diffuse", "albedo": [0.8,0.8,0.8]}},
            "shapes": [{"type": "quad", "corner": [-8,0,-8], "edge1": [0,0,16], "edge2": [16,0,0], "material": "floor"}],
            "lights": [{"type": "point", "position": [-6,0.001,0], "intensity": [50,50,50]}]})"};
    for (const char* text : scenes) {
        Scene scene = parseScene(text, "edge.json");
        double sums[2] = {};
        for (DirectLight direct : {DirectLight::Photons, DirectLight::Rays}) {
            RenderSettings settings = scene.render;
            settings.photons = 300'000;
            settings.batch = 100'000;
            settings.initialRadius = 0.2;
            settings.direct = direct;
            Image image = render(scene, settings);
            expectFiniteNonNegative(image, text);
            double sum = 0;
            for (float v : image.rgb) sum += v;
            EXPECT_GT(sum, 0.0) << text;
            sums[int(direct == DirectLight::Rays)] = sum;
        }
        // Both ways of computing direct light see the same scene, so a black or doubled image in
        // either mode fails (measured 1.002 and 1.002; bound 2 %). Not under the grazing light,
        // whose irradiance changes by orders of magnitude within a photon radius (1.43).
        std::printf("image sum, direct rays / direct photons: %.3f\n", sums[1] / sums[0]);
        if (text != scenes[2]) {
            EXPECT_NEAR(sums[1] / sums[0], 1.0, 0.02) << text;
        }
    }
}

TEST(Geometry, NoSelfIntersectionAcneOnAFloor) {
    // Shadow rays leave the floor they start on: with direct light by rays the floor is exact,
    // so any pixel darker than the closed form by more than rounding is acne.
    json floor = json::parse(R"({
      "camera": {"eye": [0, 0.5, 6], "look_at": [0, 0, 0], "fov_y": 50, "width": 64, "height": 48},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
      "shapes": [{"type": "quad", "corner": [-1000, 0, -1000], "edge1": [0, 0, 2000], "edge2": [2000, 0, 0], "material": "floor"}],
      "lights": [{"type": "point", "position": [0, 2, 0], "intensity": [10, 10, 10]}],
      "render": {"photons": 1000, "direct": "rays"}
    })");
    Scene scene = parseScene(floor.dump(), "floor.json");
    Renderer renderer(scene, scene.render, context());
    renderer.begin();
    Image image = renderer.snapshot();
    int checked = 0;
    for (const HitPoint& h : renderer.hitPoints()) {
        double dx = h.position.x, dz = h.position.z, d2 = dx * dx + 4 + dz * dz;
        double expected = 0.5 / M_PI * 10 * (2 / std::sqrt(d2)) / d2;
        EXPECT_NEAR(image.rgb[size_t(h.pixel) * 3] / expected, 1.0, 1e-3) << "pixel " << h.pixel;
        ++checked;
    }
    EXPECT_GT(checked, 64 * 20);
}

namespace {

// With direct light by rays, a point light's share of each pixel is exact (no noise): the
// HitPoint's weight times I cos / d^2 where its shadow ray is free, traced here on the host
// with the same shared BVH code. Everything else (indirect light, sphere lights) only adds,
// so the image must hold at least that: a black, dimmed or wrongly weighted image fails.
// Returns the pixel channels the bound met (lit, above 1e-6).
int expectAtLeastThePointLightsLight(const Scene& scene, const Renderer& renderer, const Image& image, const std::string& what) {
    Bvh bvh = buildBvh(scene.primitives);
    std::vector<double> least(image.rgb.size(), 0.0);
    for (const HitPoint& h : renderer.hitPoints()) {
        float3 point = XYZ(h.position), normal = XYZ(h.normal);
        float3 origin = point + normal * h.position.w;
        for (const Light& light : scene.lights) {
            if (light.type != LIGHT_POINT) continue;
            float3 toLight = XYZ(light.position) - point;
            float distance2 = dot(toLight, toLight);
            float cosine = dot(toLight / std::sqrt(distance2), normal);
            if (cosine <= 0) continue;
            float3 shadowRay = XYZ(light.position) - origin;
            float shadowLength = length(shadowRay);
            int unused, instanceMet;
            if (traceRay(bvh.nodes.data(), bvh.primitives.data(), bvh.instances.data(), origin, shadowRay / shadowLength, 0.0f, shadowLength, 1, &unused, &instanceMet) != NO_HIT)
                continue;
            double irradiance[3] = {light.radiance.x * cosine / distance2, light.radiance.y * cosine / distance2,
                                    light.radiance.z * cosine / distance2};
            const float weight[3] = {h.weight.x, h.weight.y, h.weight.z};
            for (int c = 0; c < 3; ++c) least[size_t(h.pixel) * 3 + c] += weight[c] * irradiance[c];
        }
    }
    int met = 0;
    for (size_t i = 0; i < least.size(); ++i) {
        EXPECT_GE(image.rgb[i], least[i] * (1 - 1e-3)) << "pixel " << i / 3 << " channel " << i % 3 << ": " << what;
        if (image.rgb[i] < least[i] * (1 - 1e-3)) return met; // one report per scene is enough
        met += least[i] > 1e-6;
    }
    return met;
}

} // namespace

TEST(RandomScenes, NeverNanInfNegativeOrCrash) {
    std::mt19937 rng(2026);
    std::uniform_real_distribution<double> u(0, 1);
    auto vec = [&](double lo, double hi) { return json::array({lo + (hi - lo) * u(rng), lo + (hi - lo) * u(rng), lo + (hi - lo) * u(rng)}); };
    std::string meshPath = ::testing::TempDir() + "/random-mesh.obj";
    std::ofstream(meshPath) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    std::pair<double, std::string> slowest{0, ""};
    int litPixels = 0;
    const int count = std::getenv("PPMCL_RANDOM_SCENES") ? std::atoi(std::getenv("PPMCL_RANDOM_SCENES")) : 200;
    for (int n = 0; n < count; ++n) {
        json scene;
        scene["camera"] = {{"eye", vec(-4, 4)}, {"look_at", vec(-1, 1)}, {"fov_y", 20 + 100 * u(rng)}, {"width", 24}, {"height", 16}};
        scene["materials"] = {{"diffuse", {{"type", "diffuse"}, {"albedo", vec(0, 1)}}},
                              {"mirror", {{"type", "mirror"}, {"reflectance", vec(0, 1)}}},
                              {"glass", {{"type", "glass"}, {"ior", 1 + 2 * u(rng)}, {"tint", vec(0, 1)}}}};
        const char* materials[] = {"diffuse", "mirror", "glass"};
        // Every scene holds each shape kind and each material, so the values vary freely while
        // the kernels come in few variants (compiling one per scene would dominate CI time).
        json shapes = json::array();
        int shapeCount = 3 + int(u(rng) * 4);
        for (int s = 0; s < shapeCount; ++s) {
            const char* material = materials[s < 3 ? s : int(u(rng) * 3)];
            double kind = s < 3 ? 0.35 * s + 0.1 : u(rng);
            if (kind < 0.4)
                shapes.push_back({{"type", "sphere"}, {"center", vec(-2, 2)}, {"radius", 0.05 + 2 * u(rng)}, {"material", material}});
            else if (kind < 0.8)
                shapes.push_back({{"type", "quad"}, {"corner", vec(-3, 3)}, {"edge1", vec(-4, 4)}, {"edge2", vec(-4, 4)}, {"material", material}});
            else
                shapes.push_back({{"type", "mesh"}, {"file", meshPath}, {"scale", 0.1 + 3 * u(rng)}, {"translate", vec(-2, 2)}, {"material", material}});
        }
        scene["shapes"] = shapes;
        json lights = json::array();
        int lightCount = 1 + int(u(rng) * 2);
        for (int l = 0; l < lightCount; ++l) {
            if (l == 0) lights.push_back({{"type", "point"}, {"position", vec(-4, 4)}, {"intensity", vec(0, 100)}});
            else lights.push_back({{"type", "sphere"}, {"center", vec(-4, 4)}, {"radius", 0.01 + u(rng)}, {"power", vec(0, 1000)}});
        }
        scene["lights"] = lights;
        scene["render"] = {{"photons", 20000}, {"batch", 10000}, {"alpha", 0.05 + 0.9 * u(rng)},
                           {"initial_radius", std::pow(10.0, -3 + 3 * u(rng))}, {"max_depth", 3 + int(u(rng) * 12)},
                           {"update", u(rng) < 0.5 ? "photon" : "batch"}, {"counting", u(rng) < 0.5 ? "unit" : "alpha"},
                           {"direct", u(rng) < 0.5 ? "photons" : "rays"}, {"eye", u(rng) < 0.5 ? "fixed" : "stochastic"}};
        Scene parsed;
        try {
            parsed = parseScene(scene.dump(), "random.json");
        } catch (const SceneError&) {
            continue; // e.g. a degenerate random quad or an up vector along the view: refused, rightly
        }
        auto start = std::chrono::steady_clock::now();
        Renderer renderer(parsed, parsed.render, context());
        renderer.begin();
        while (!renderer.finished()) renderer.step(parsed.render.batch);
        Image image = renderer.snapshot();
        expectFiniteNonNegative(image, scene.dump());
        if (HasFatalFailure()) return;
        // The bound holds pixel by pixel for the fixed eye pass, whose HitPoints are the image's;
        // a stochastic pixel averages HitPoints of many passes (renderer.hitPoints() has the last).
        if (parsed.render.direct == DirectLight::Rays && parsed.render.eye == EyeMode::Fixed)
            litPixels += expectAtLeastThePointLightsLight(parsed, renderer, image, scene.dump());
        if (HasFatalFailure()) return;
        double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        slowest = std::max(slowest, std::make_pair(seconds, scene.dump()));
    }
    // Measured: 630 pixel channels over the first 40 scenes (PPMCL_RANDOM_SCENES=40).
    EXPECT_GT(litPixels, 500) << "the lower bound must meet lit pixels, or it checks nothing";
    std::printf("pixel channels under the point lights' bound: %d; slowest random scene: %.2f s: %s\n", litPixels,
                slowest.first, slowest.second.c_str());
}

// The materials, lights and camera of the stochastic eye pass at random values: rough
// conductors of every roughness (HitPoints at 0.2 and above, sampled through below), with and
// without a metal's Fresnel term, smooth and rough glass of every roughness, an
// emitting quad facing anywhere, every pixel filter, thin lenses focused anywhere, and both
// eye passes. Every scene holds all of them, so the kernels come in few variants.
TEST(RandomScenes, GlossyEmittersAndLensesNeverNanInfOrNegative) {
    std::mt19937 rng(1216);
    std::uniform_real_distribution<double> u(0, 1);
    auto vec = [&](double lo, double hi) { return json::array({lo + (hi - lo) * u(rng), lo + (hi - lo) * u(rng), lo + (hi - lo) * u(rng)}); };
    const char* filters[] = {"box", "tent", "gaussian"};
    const int count = std::getenv("PPMCL_RANDOM_SCENES") ? std::atoi(std::getenv("PPMCL_RANDOM_SCENES")) / 4 : 30;
    int rendered = 0;
    for (int n = 0; n < count; ++n) {
        json scene;
        scene["camera"] = {{"eye", vec(-4, 4)}, {"look_at", vec(-1, 1)}, {"fov_y", 20 + 100 * u(rng)}, {"width", 24}, {"height", 16},
                           {"filter", filters[n % 3]}, {"aperture_radius", u(rng) < 0.5 ? 0.0 : 0.3 * u(rng)},
                           {"focus_distance", 0.1 + 8 * u(rng)}};
        const char* metals[] = {"Au", "Ag", "Cu", "Al"};
        json rough = {{"type", "conductor"}, {"reflectance", vec(0, 1)}, {"roughness", u(rng)}};
        if (u(rng) < 0.5) rough["metal"] = metals[n % 4];
        scene["materials"] = {{"diffuse", {{"type", "diffuse"}, {"albedo", vec(0, 1)}}},
                              {"rough", rough},
                              {"glass", {{"type", "glass"}, {"ior", 1 + 2 * u(rng)}, {"tint", vec(0, 1)},
                                         {"roughness", u(rng) < 0.3 ? 0.0 : u(rng)}}}};
        json shapes = json::array();
        shapes.push_back({{"type", "quad"}, {"corner", {-5, -1, -5}}, {"edge1", {0, 0, 10}}, {"edge2", {10, 0, 0}}, {"material", "diffuse"}});
        shapes.push_back({{"type", "sphere"}, {"center", vec(-2, 2)}, {"radius", 0.05 + u(rng)}, {"material", "rough"}});
        shapes.push_back({{"type", "quad"}, {"corner", vec(-3, 3)}, {"edge1", vec(-2, 2)}, {"edge2", vec(-2, 2)}, {"material", "rough"}});
        shapes.push_back({{"type", "sphere"}, {"center", vec(-2, 2)}, {"radius", 0.05 + u(rng)}, {"material", "glass"}});
        shapes.push_back({{"type", "quad"}, {"corner", vec(-3, 3)}, {"edge1", vec(-2, 2)}, {"edge2", vec(-2, 2)}, {"emission", vec(0, 20)}});
        scene["shapes"] = shapes;
        if (u(rng) < 0.5) scene["lights"] = {{{"type", "point"}, {"position", vec(-4, 4)}, {"intensity", vec(0, 100)}}};
        scene["render"] = {{"photons", 20000}, {"batch", 2000}, {"max_depth", 3 + int(u(rng) * 8)},
                           {"direct", u(rng) < 0.5 ? "photons" : "rays"}, {"eye", u(rng) < 0.3 ? "fixed" : "stochastic"}};
        Scene parsed;
        try {
            parsed = parseScene(scene.dump(), "random-glossy.json");
        } catch (const SceneError&) {
            continue; // a degenerate random quad, or an up vector along the view: refused, rightly
        }
        Renderer renderer(parsed, parsed.render, context());
        renderer.begin();
        while (renderer.step(0) > 0) {
        }
        expectFiniteNonNegative(renderer.snapshot(), scene.dump());
        if (HasFatalFailure()) return;
        ++rendered;
    }
    std::printf("random glossy scenes rendered: %d of %d\n", rendered, count);
    EXPECT_GT(rendered, count / 2) << "most random scenes must load, or this tests little";
}
