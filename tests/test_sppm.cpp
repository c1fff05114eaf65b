// The stochastic eye pass (SPPM): its estimator against a sequential double-precision replay,
// and renders against the fixed pass, analytic irradiance, pixel coverage and the thin lens.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>
#include <cstring>

#include "accel/kdtree.h"
#include "film/metrics.h"
#include "host_reference.h"
#include "opencl_fixture.h"
#include "render/radius_schedule.h"
#include "render/renderer.h"
#include "scene/scene_loader.h"

using namespace ppmcl;
using namespace ppmcl::testing;
using nlohmann::json;

namespace {

// ---- The estimator over SPPM iterations ---------------------------------------------------

struct EstimatorCase {
    UpdateRule update;
    CountingRule counting;
};

// What one pixel's photons of one iteration do: all at its HitPoint (accepted whatever the
// order), at one distance between R(k0 + cutoff) and R(k0 + cutoff + 1) (exactly cutoff + 1
// fit, whichever they are: they carry equal flux), or arriving from behind (none fit).
enum class Arrival { AtHitPoint, AtCutoff, FromBehind };

struct PixelReference {
    double initialRadius2 = 0;
    long double radius2 = 0, tau[3] = {0, 0, 0}; // batch rule
    long double u[3] = {0, 0, 0};     // per-photon rule: sum of phi / R^2(k)
    unsigned long long count = 0;
};

class SppmEstimator : public ::testing::TestWithParam<EstimatorCase> {};

// Four iterations, each with new HitPoints (new positions and weights, some pixels without
// one) for the same 48 pixels, through the photon pass's own deposit (tree walk, facing test,
// weight) and endBatch; the host replays them sequentially in long double.
TEST_P(SppmEstimator, IterationsMatchTheSequentialDoubleReplay) {
    const EstimatorCase c = GetParam();
    const bool perPhoton = c.update == UpdateRule::PerPhoton;
    std::string options = perPhoton ? "-D UPDATE_PER_PHOTON" : "-D UPDATE_BATCH";
    if (c.counting == CountingRule::Unit) options += " -D COUNTING_UNIT";
    cl::Program program = buildUnitTestProgram(options);
    cl::Kernel refitLeaves(program, "refitLeaves"), refitLevel(program, "refitLevel"), deposit(program, "depositEach"),
        endBatch(program, "endBatch");
    const double alpha = 0.7;
    const int pixels = 48, iterations = 4;
    RadiusSchedule schedule = makeRadiusSchedule(1.0, alpha, c.counting);
    cl::Buffer table = buffer(schedule.radius2);
    auto unitRadius2 = [&](unsigned long long k) { return referenceRadius2(1.0, alpha, c.counting, k); };

    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<PixelReference> reference(pixels);
    std::vector<HitPointState> states(pixels);
    Material diffuse{}; // every HitPoint's (material 0): its response is 1
    diffuse.type = MATERIAL_DIFFUSE;
    for (int p = 0; p < pixels; ++p) {
        double r0 = 0.05 + 0.05 * u(rng); // R0 differs per pixel, as auto R0 makes it
        states[p].radius2 = float(r0 * r0);
        reference[p].initialRadius2 = states[p].radius2;
        reference[p].radius2 = states[p].radius2;
    }
    cl::Buffer stateBuffer = buffer(states);
    cl::Buffer totals = buffer(std::vector<cl_ulong>(4 * pixels, 0));
    int accepted = 0, rejected = 0;
    for (int iteration = 0; iteration < iterations; ++iteration) {
        std::vector<HitPoint> hitPoints;
        std::vector<float4> points, facings, directions, fluxes;
        for (int p = 0; p < pixels; ++p) {
            PixelReference& ref = reference[p];
            if (u(rng) < 0.15) continue; // no HitPoint this iteration (the eye path left the scene)
            // Cells 1 apart, jittered by 0.2, radii <= 0.1: no photon reaches two pixels. y = 0
            // exactly, and photons are offset along y, so float distances are exact to 1e-7.
            HitPoint h{};
            h.position = f4(p % 8 + 0.2 * u(rng), 0, p / 8 + 0.2 * u(rng));
            h.normal = f4(0, 1, 0);
            h.weight = f4(0.1 + u(rng), 0.1 + u(rng), 0.1 + u(rng));
            h.pixel = h.state = p;
            hitPoints.push_back(h);
            Arrival arrival = Arrival(rng() % 3);
            unsigned photons = 1 + rng() % 300, fit = photons;
            float4 flux = f4(u(rng), u(rng), u(rng));
            double distance2 = 0;
            if (arrival == Arrival::FromBehind) {
                fit = 0;
            } else if (arrival == Arrival::AtCutoff && perPhoton) {
                unsigned cutoff = rng() % photons; // cutoff + 1 <= photons fit
                long double r2a = ref.initialRadius2 * unitRadius2(ref.count + cutoff),
                            r2b = ref.initialRadius2 * unitRadius2(ref.count + cutoff + 1);
                distance2 = double(std::sqrt(r2a * r2b));
                fit = cutoff + 1;
            } else if (arrival == Arrival::AtCutoff) {
                bool inside = rng() % 2;
                distance2 = double(ref.radius2) * (inside ? 0.5 : 1.5);
                fit = inside ? photons : 0;
            }
            accepted += fit;
            rejected += photons - fit;
            for (unsigned i = 0; i < photons; ++i) {
                points.push_back(f4(h.position.x, std::sqrt(distance2), h.position.z));
                facings.push_back(f4(0, arrival == Arrival::FromBehind ? -1 : 1, 0));
                directions.push_back(f4(0, -1, 0));
                fluxes.push_back(flux);
            }
            double weighted[3] = {double(h.weight.x * flux.x), double(h.weight.y * flux.y), double(h.weight.z * flux.z)};
            if (perPhoton) {
                for (unsigned k = 0; k < fit; ++k) {
                    long double r2 = ref.initialRadius2 * unitRadius2(ref.count + k);
                    for (int ch = 0; ch < 3; ++ch) ref.u[ch] += weighted[ch] / r2;
                }
                ref.count += fit;
            } else if (fit > 0) {
                // Hachisuka's shrink, with N = count (unit) or alpha count (alpha counting).
                long double n = c.counting == CountingRule::Unit ? ref.count : alpha * ref.count;
                long double ratio = (n + alpha * fit) / (n + fit);
                ref.radius2 *= ratio;
                for (int ch = 0; ch < 3; ++ch) ref.tau[ch] = (ref.tau[ch] + weighted[ch] * fit) * ratio;
                ref.count += fit;
            }
        }
        HitPointTree tree = buildHitPointTree(hitPoints);
        cl::Buffer nodes = buffer(tree.nodes), hitPointBuffer = buffer(hitPoints);
        cl::Buffer maxRadius2(context().context(), CL_MEM_READ_WRITE, tree.nodes.size() * sizeof(float));
        run(refitLeaves, tree.leafCount(), nodes, maxRadius2, cl_int(tree.firstLeaf()), cl_int(tree.leafCount()),
            hitPointBuffer, stateBuffer, table, schedule.tail());
        for (int level = tree.depth - 1; level >= 0; --level)
            run(refitLevel, size_t(1) << level, maxRadius2, cl_int((1 << level) - 1), cl_int(1 << level));
        run(deposit, points.size(), buffer(points), buffer(facings), buffer(directions), buffer(fluxes),
            cl_uint(points.size()), hitPointBuffer, stateBuffer, buffer(std::vector<Material>(1, diffuse)), nodes, maxRadius2, cl_int(tree.firstLeaf()), table,
            schedule.tail());
        run(endBatch, pixels, stateBuffer, cl_uint(pixels), float(alpha), totals);
    }
    EXPECT_GT(accepted, 5000);
    EXPECT_GT(rejected, 2000);
    states = read<HitPointState>(stateBuffer, pixels);
    std::vector<cl_ulong> sums = read<cl_ulong>(totals, 4 * pixels);
    for (int p = 0; p < pixels; ++p) {
        const PixelReference& ref = reference[p];
        EXPECT_EQ(states[p].count, ref.count) << "pixel " << p;
        if (perPhoton) {
            for (int ch = 0; ch < 3; ++ch) {
                double device;
                if (doubleSums()) {
                    std::memcpy(&device, &sums[4 * p + ch], sizeof device);
                } else {
                    float pairs[8];
                    std::memcpy(pairs, &sums[4 * p], sizeof pairs);
                    device = double(pairs[ch]) + pairs[3 + ch];
                }
                EXPECT_NEAR(device, double(ref.u[ch]), 1e-5 * double(ref.u[ch]) + 1e-30) << "pixel " << p << " channel " << ch;
            }
        } else {
            EXPECT_NEAR(states[p].radius2, double(ref.radius2), 1e-5 * double(ref.radius2)) << "pixel " << p;
            for (int ch = 0; ch < 3; ++ch)
                EXPECT_NEAR((&states[p].flux.x)[ch], double(ref.tau[ch]), 1e-5 * double(ref.tau[ch]) + 1e-30)
                    << "pixel " << p << " channel " << ch;
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Rules, SppmEstimator,
                         ::testing::Values(EstimatorCase{UpdateRule::PerPhoton, CountingRule::Alpha},
                                           EstimatorCase{UpdateRule::PerPhoton, CountingRule::Unit},
                                           EstimatorCase{UpdateRule::Batch, CountingRule::Alpha},
                                           EstimatorCase{UpdateRule::Batch, CountingRule::Unit}),
                         [](const ::testing::TestParamInfo<EstimatorCase>& info) {
                             return std::string(info.param.update == UpdateRule::PerPhoton ? "PerPhoton" : "Batch") +
                                    (info.param.counting == CountingRule::Unit ? "Unit" : "Alpha");
                         });

// Photons count at a HitPoint only from surfaces facing its way: at the edge where two walls
// meet, a photon on the other wall within the radius must not count, however slightly that wall
// tilts toward this one's side (the measured Cornell box's red wall: cos 0.0117 with the back
// wall and the floor, which a same-side test alone let through: +6 % along that edge against
// Mitsuba, -6.6 % with this test, as at the other edges; docs/benchmarks.md).
TEST(SppmDeposit, PhotonsOnAWallMeetingTheSurfaceDoNotCount) {
    cl::Program program = buildUnitTestProgram("-D UPDATE_PER_PHOTON");
    cl::Kernel refitLeaves(program, "refitLeaves"), refitLevel(program, "refitLevel"), deposit(program, "depositEach");
    RadiusSchedule schedule = makeRadiusSchedule(1.0, 0.7, CountingRule::Unit);
    cl::Buffer table = buffer(schedule.radius2);
    Material diffuse{};
    diffuse.type = MATERIAL_DIFFUSE;
    HitPoint h{};
    h.position = f4(0, 0, 0);
    h.normal = f4(0, 1, 0);
    h.weight = f4(1, 1, 1);
    std::vector<HitPoint> hitPoints = {h};
    // Photons 1 cm off, each arriving on a surface with its own facing normal.
    const std::vector<float4> facings = {f4(0, 1, 0), f4(0.3, 0.954, 0), f4(-0.99992, 0.0117, -0.0057), f4(0.70, 0.714, 0)};
    const std::vector<int> expectedCounts = {1, 1, 0, 1};
    for (size_t k = 0; k < facings.size(); ++k) {
        std::vector<HitPointState> states = {perPhotonState(0.01f)};
        cl::Buffer stateBuffer = buffer(states);
        HitPointTree tree = buildHitPointTree(hitPoints);
        cl::Buffer nodes = buffer(tree.nodes), hitPointBuffer = buffer(hitPoints);
        cl::Buffer maxRadius2(context().context(), CL_MEM_READ_WRITE, tree.nodes.size() * sizeof(float));
        run(refitLeaves, tree.leafCount(), nodes, maxRadius2, cl_int(tree.firstLeaf()), cl_int(tree.leafCount()), hitPointBuffer,
            stateBuffer, table, schedule.tail());
        for (int level = tree.depth - 1; level >= 0; --level)
            run(refitLevel, size_t(1) << level, maxRadius2, cl_int((1 << level) - 1), cl_int(1 << level));
        run(deposit, 1, buffer(std::vector<float4>{f4(0.01, 0, 0)}), buffer(std::vector<float4>{facings[k]}),
            buffer(std::vector<float4>{f4(0, -1, 0)}), buffer(std::vector<float4>{f4(1, 1, 1)}), cl_uint(1), hitPointBuffer,
            stateBuffer, buffer(std::vector<Material>(1, diffuse)), nodes, maxRadius2, cl_int(tree.firstLeaf()), table, schedule.tail());
        states = read<HitPointState>(stateBuffer, 1);
        EXPECT_EQ(int(states[0].count), expectedCounts[k]) << "facing " << facings[k].x << " " << facings[k].y << " " << facings[k].z;
    }
}

// ---- Renders ------------------------------------------------------------------------------

Scene sceneFrom(const std::string& text) { return parseScene(text, "sppm.json"); }

// `iterations` SPPM iterations (or batches, fixed): begin() and `iterations` steps.
Image renderIterations(Renderer& renderer, int iterations, uint64_t photonsPerStep) {
    renderer.begin();
    for (int i = 1; i < iterations; ++i) renderer.step(photonsPerStep);
    renderer.step(photonsPerStep); // the last iteration's photons (none where no photon pass is needed)
    return renderer.snapshot();
}

// Camera straight down from height 4 onto the floor y = 0 (32x24, fov 40): the floor point
// seen at raster (X, Y), and the floor's radiance there, albedo / pi I cos / d^2.
struct TopView {
    double halfWidth = 4 * std::tan(20 * M_PI / 180) * 32 / 24, halfHeight = 4 * std::tan(20 * M_PI / 180);
    dvec floorPoint(double rasterX, double rasterY) const {
        // up = (0, 0, -1): raster y grows toward +z; right = forward x up = +x.
        return {(2 * rasterX / 32 - 1) * halfWidth, 0, (2 * rasterY / 24 - 1) * halfHeight};
    }
};

double floorRadiance(dvec point, dvec light, double intensity, double albedo) {
    dvec toLight = sub(light, point);
    double d2 = dotd(toLight, toLight);
    return albedo / M_PI * intensity * (toLight[1] / std::sqrt(d2)) / d2;
}

// The box filter's pixel average of f over the floor, by n x n midpoints.
template <typename F>
double pixelAverage(const TopView& view, int x, int y, int n, F f) {
    double sum = 0;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) sum += f(view.floorPoint(x + (i + 0.5) / n, y + (j + 0.5) / n));
    return sum / (n * n);
}

const char* litFloor = R"({
  "camera": {"eye": [0, 4, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 40, "width": 32, "height": 24},
  "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
  "shapes": [{"type": "quad", "corner": [-10, 0, -10], "edge1": [0, 0, 20], "edge2": [20, 0, 0], "material": "floor"}],
  "lights": [{"type": "point", "position": [0, 2, 0], "intensity": [10, 10, 10]}],
  "render": {"photons": 1000000000, "alpha": 0.7, "initial_radius": 0.2, "batch": 400000, "direct": "photons"}
})";

// The floor ends at the slanted line x = 0.3 + 0.2 z, crossing the view top to bottom, with
// nothing beyond it (black); the light is far above, so the floor's radiance is uniform to
// 3e-4 over the view and a pixel's value is its covered fraction times it.
json edgeScene() {
    return json::parse(R"({
      "camera": {"eye": [0, 4, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 40, "width": 32, "height": 24},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}},
      "shapes": [{"type": "quad", "corner": [-10, 0, -10], "edge1": [4, 0, 20], "edge2": [8.3, 0, 0], "material": "floor"}],
      "lights": [{"type": "point", "position": [0, 100, 0], "intensity": [10000, 10000, 10000]}],
      "render": {"photons": 1000000000, "batch": 1000, "direct": "rays"}
    })");
}

bool onEdgeFloor(dvec p) { return p[0] < 0.3 + 0.2 * p[2]; }

double edgeFloorRadiance(dvec p) { return onEdgeFloor(p) ? floorRadiance(p, {0, 100, 0}, 10000, 0.5) : 0.0; }

Image renderEdge(const json& scene, EyeMode eye, int iterations) {
    Scene parsed = sceneFrom(scene.dump());
    RenderSettings settings = parsed.render;
    settings.eye = eye;
    Renderer renderer(parsed, settings, context());
    return renderIterations(renderer, iterations, settings.batch);
}

// Per row, the pixels strictly between dark and lit (10 % and 90 % of the floor's radiance):
// the edge's width in pixels, averaged over the rows.
double meanEdgeWidth(const Image& image) {
    const double lit = floorRadiance({0, 0, 0}, {0, 100, 0}, 10000, 0.5);
    int between = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
            double v = image.pixel(x, y)[0] / lit;
            between += v > 0.1 && v < 0.9;
        }
    return double(between) / image.height;
}

} // namespace

// Photons only (direct too), R0 0.2 in both modes: the stochastic pass must agree with the
// fixed one and with the closed form, and count one eye pass per iteration.
TEST(SppmRender, StochasticAgreesWithFixedAndTheClosedForm) {
    Scene scene = sceneFrom(litFloor);
    TopView view;
    auto radiance = [](dvec p) { return floorRadiance(p, {0, 2, 0}, 10, 0.5); };
    const int steps = 10; // each one SPPM iteration: the first's eye pass is begin()'s
    Image images[2];
    for (EyeMode eye : {EyeMode::Fixed, EyeMode::Stochastic}) {
        RenderSettings settings = scene.render;
        settings.eye = eye;
        Renderer renderer(scene, settings, context());
        renderer.begin();
        uint64_t accepted = renderer.stats().photonsAccepted;
        EXPECT_EQ(renderer.stats().eyePasses, 1u);
        for (int i = 1; i <= steps; ++i) {
            renderer.step(settings.batch);
            RenderStats stats = renderer.stats();
            EXPECT_EQ(stats.eyePasses, eye == EyeMode::Stochastic ? uint64_t(i) : 1u) << "after step " << i;
            EXPECT_GT(stats.photonsAccepted, accepted) << "after step " << i;
            accepted = stats.photonsAccepted;
        }
        images[eye == EyeMode::Stochastic] = renderer.snapshot();
    }
    Image expected(32, 24);
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 32; ++x) expected.pixel(x, y)[0] = float(pixelAverage(view, x, y, 8, radiance));
    Image fixedBlocks = blockMeans(images[0], 4), stochasticBlocks = blockMeans(images[1], 4), expectedBlocks = blockMeans(expected, 4);
    double worstModes = 0, worstFixed = 0, worstStochastic = 0, meanModes = 0, meanFixed = 0, meanStochastic = 0;
    for (int y = 0; y < 6; ++y)
        for (int x = 0; x < 8; ++x) {
            double f = fixedBlocks.pixel(x, y)[0], s = stochasticBlocks.pixel(x, y)[0], e = expectedBlocks.pixel(x, y)[0];
            worstModes = std::max(worstModes, std::fabs(s / f - 1));
            worstFixed = std::max(worstFixed, std::fabs(f / e - 1));
            worstStochastic = std::max(worstStochastic, std::fabs(s / e - 1));
            meanModes += (s / f - 1) / 48;
            meanFixed += (f / e - 1) / 48;
            meanStochastic += (s / e - 1) / 48;
        }
    std::printf("blocks: stochastic/fixed worst %.4f mean %.4f; fixed/closed form worst %.4f mean %.4f; "
                "stochastic/closed form worst %.4f mean %.4f\n",
                worstModes, meanModes, worstFixed, meanFixed, worstStochastic, meanStochastic);
    // Over seeds 1-8 (PoCL): stochastic/fixed worst block <= 0.021, |mean| <= 0.0019; either
    // against the closed form worst <= 0.035, |mean| <= 0.0030 (per-block photon noise).
    EXPECT_LT(worstModes, 0.05);
    EXPECT_LT(std::fabs(meanModes), 0.01);
    EXPECT_LT(worstFixed, 0.07);
    EXPECT_LT(worstStochastic, 0.07);
    EXPECT_LT(std::fabs(meanFixed), 0.012);
    EXPECT_LT(std::fabs(meanStochastic), 0.012);
}

// Direct light by shadow rays alone (a lone floor: no photon pass): exact at each HitPoint,
// so the fixed pass gives the pixel centre's radiance and the stochastic one the pixel's mean.
TEST(SppmRender, DirectByRaysMatchesTheClosedFormInBothModes) {
    Scene scene = sceneFrom(litFloor);
    TopView view;
    auto radiance = [](dvec p) { return floorRadiance(p, {0, 2, 0}, 10, 0.5); };
    for (EyeMode eye : {EyeMode::Fixed, EyeMode::Stochastic}) {
        RenderSettings settings = scene.render;
        settings.eye = eye;
        settings.direct = DirectLight::Rays;
        Renderer renderer(scene, settings, context());
        ASSERT_FALSE(renderer.photonPassNeeded());
        Image image = renderIterations(renderer, 16, settings.batch);
        double worst = 0;
        for (int y = 0; y < 24; ++y)
            for (int x = 0; x < 32; ++x) {
                double expected = eye == EyeMode::Fixed ? radiance(view.floorPoint(x + 0.5, y + 0.5))
                                                        : pixelAverage(view, x, y, 16, radiance);
                worst = std::max(worst, std::fabs(image.pixel(x, y)[1] / expected - 1));
            }
        std::printf("direct by rays, %s: worst pixel %.2e\n", eye == EyeMode::Fixed ? "fixed" : "stochastic", worst);
        // Measured: fixed 3.2e-7 (float), stochastic 6.1e-3 (16 Halton points per pixel).
        EXPECT_LT(worst, eye == EyeMode::Fixed ? 1e-5 : 0.02);
    }
}

// Anti-aliasing: along the floor's edge the fixed pass sees each pixel's centre only (0 or
// lit); the stochastic pass averages its box, so an edge pixel tends to its covered fraction.
TEST(SppmRender, EdgePixelsTendToTheirCoveredFraction) {
    TopView view;
    Image fixed = renderEdge(edgeScene(), EyeMode::Fixed, 1), stochastic = renderEdge(edgeScene(), EyeMode::Stochastic, 64);
    int edgePixels = 0, fixedBetween = 0;
    double coverageSum = 0, valueSum = 0, worst = 0;
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 32; ++x) {
            double centre = edgeFloorRadiance(view.floorPoint(x + 0.5, y + 0.5));
            EXPECT_NEAR(fixed.pixel(x, y)[0], centre, 1e-5 * centre) << x << ", " << y;
            double lit = floorRadiance(view.floorPoint(x + 0.5, y + 0.5), {0, 100, 0}, 10000, 0.5);
            double coverage = pixelAverage(view, x, y, 64, [](dvec p) { return onEdgeFloor(p) ? 1.0 : 0.0; });
            double value = stochastic.pixel(x, y)[0] / lit;
            worst = std::max(worst, std::fabs(value - coverage));
            if (coverage <= 0.02 || coverage >= 0.98) continue;
            ++edgePixels;
            double fixedValue = fixed.pixel(x, y)[0] / lit;
            fixedBetween += fixedValue > 1e-4 && fixedValue < 1 - 1e-4;
            coverageSum += coverage;
            valueSum += value;
        }
    std::printf("edge pixels %d: mean covered fraction %.4f, stochastic %.4f; worst pixel |value - coverage| %.4f\n",
                edgePixels, coverageSum / edgePixels, valueSum / edgePixels, worst);
    ASSERT_GE(edgePixels, 24); // the edge crosses every row
    EXPECT_EQ(fixedBetween, 0);
    // Measured over seeds 1-7 (64 iterations): mean 0.5501-0.5592 against 0.5545 covered
    // (|difference| <= 0.0047), worst pixel off by 0.023-0.036.
    EXPECT_NEAR(valueSum / edgePixels, coverageSum / edgePixels, 0.02);
    EXPECT_LT(worst, 0.08);
}

// The thin lens: aperture 0 is the pinhole whatever the focus distance (to the bit); with an
// aperture, the floor at the focus distance (4) stays sharp and one 4x the focus distance away blurs
// by its circle of confusion, 2 A (4 - 1) / 1 = 0.6 m across on the floor, 5 pixel widths.
TEST(SppmRender, ThinLensKeepsTheFocusPlaneSharpAndBlursTheRest) {
    json pinhole = edgeScene(), focused = edgeScene(), lensPinhole = edgeScene(), defocused = edgeScene();
    lensPinhole["camera"]["focus_distance"] = 2.5;
    focused["camera"]["aperture_radius"] = 0.1;
    focused["camera"]["focus_distance"] = 4;
    defocused["camera"]["aperture_radius"] = 0.1;
    defocused["camera"]["focus_distance"] = 1;
    Image a = renderEdge(pinhole, EyeMode::Stochastic, 8), b = renderEdge(lensPinhole, EyeMode::Stochastic, 8);
    EXPECT_EQ(a.rgb, b.rgb);
    double pinholeWidth = meanEdgeWidth(renderEdge(pinhole, EyeMode::Stochastic, 64));
    double focusedWidth = meanEdgeWidth(renderEdge(focused, EyeMode::Stochastic, 64));
    double defocusedWidth = meanEdgeWidth(renderEdge(defocused, EyeMode::Stochastic, 64));
    std::printf("edge width in pixels: pinhole %.3f, in focus %.3f, out of focus %.3f\n", pinholeWidth, focusedWidth,
                defocusedWidth);
    // Measured over seeds 1-7: pinhole and in focus 0.833 each time, out of focus 3.25-3.58;
    // the 10-90 % width of a disc-blurred edge is below the disc's 4.9 pixels.
    EXPECT_LT(pinholeWidth, 1.25);
    EXPECT_LT(focusedWidth, 1.25);
    EXPECT_GT(defocusedWidth, 2.5);
    EXPECT_LT(defocusedWidth, 4.9);
}

namespace {

// The textbook GGX reflection lobe in double: D G2 / (4 cos_o cos_i), the height-correlated
// Smith G2 = 1 / (1 + Lambda(wo) + Lambda(wi)), tan-form D (Walter et al. 2007, Heitz 2014).
double referenceGgx(dvec n, dvec wo, dvec wi, double alpha) {
    double cosO = dotd(n, wo), cosI = dotd(n, wi);
    if (cosO <= 0 || cosI <= 0) return 0;
    dvec h = unit(add(wo, wi));
    double cosH = dotd(n, h), tan2H = (1 - cosH * cosH) / (cosH * cosH), a2 = alpha * alpha;
    double d = 1 / (M_PI * a2 * std::pow(cosH, 4) * std::pow(1 + tan2H / a2, 2));
    auto lambda = [&](double c) { return (-1 + std::sqrt(1 + a2 * (1 - c * c) / (c * c))) / 2; };
    return d / (1 + lambda(cosO) + lambda(cosI)) / (4 * cosO * cosI);
}

} // namespace

// A rough conductor (alpha 0.4) reflecting a point light: every pixel's direct light by rays is
// its HitPoint's weight x f(wo, wi) cos I / d^2, which the host evaluates in double from the
// HitPoint's own fields.
TEST(SppmRender, GlossyHitPointsDirectLightMatchesTheGgxLobe) {
    Scene scene = sceneFrom(R"({
      "camera": {"eye": [0, 2, 3], "look_at": [0, 0, 0], "fov_y": 50, "width": 32, "height": 24},
      "materials": {"metal": {"type": "conductor", "reflectance": [0.9, 0.7, 0.5], "roughness": 0.4}},
      "shapes": [{"type": "quad", "corner": [-2, 0, -2], "edge1": [0, 0, 4], "edge2": [4, 0, 0], "material": "metal"}],
      "lights": [{"type": "point", "position": [0.5, 2, -3], "intensity": [10, 10, 10]}],
      "render": {"photons": 1000000, "direct": "rays"}
    })");
    Renderer renderer(scene, scene.render, context());
    renderer.begin();
    Image image = renderer.snapshot();
    const dvec light = {0.5, 2, -3};
    int glossy = 0;
    double worst = 0, brightest = 0;
    for (const HitPoint& h : renderer.hitPoints()) {
        if (h.outgoing.w <= 0) continue;
        ++glossy;
        EXPECT_FLOAT_EQ(scene.materials[h.material].roughness, 0.4f);
        EXPECT_FLOAT_EQ(h.weight.y, 0.7f); // the camera's throughput (1) x reflectance
        dvec p = d3(h.position), n = d3(h.normal), toLight = sub(light, p);
        double d2 = dotd(toLight, toLight);
        dvec wi = scale(toLight, 1 / std::sqrt(d2));
        double f = referenceGgx(n, unit(d3(h.outgoing)), wi, 0.4);
        const float* pixel = image.pixel(h.pixel % 32, h.pixel / 32);
        for (int c = 0; c < 3; ++c) {
            double expected = (&h.weight.x)[c] * f * dotd(n, wi) * 10 / d2;
            worst = std::max(worst, std::fabs(pixel[c] / expected - 1));
            brightest = std::max(brightest, expected);
        }
    }
    std::printf("%d glossy HitPoints, worst relative error %.2e, brightest %.4f\n", glossy, worst, brightest);
    EXPECT_GT(glossy, 300);
    EXPECT_LT(worst, 2e-5); // measured 7.3e-7: float against double
}

// A sphere light seen only in a clear glass ball (reflected off its front, refracted through
// it): no diffuse surface, so the image is the emission eye paths see. The stochastic pass
// chooses one branch at each glass vertex but counts both branches' first segments with their
// Fresnel weights (kernels/eye.cl, EyeRay.emissionScale); its image must sum to the fixed
// pass's, which splits at every vertex. Measured: stochastic / fixed 0.99x over the image.
// Counting the chosen branch's light at full weight instead makes the highlight about twice
// as bright.
TEST(SppmRender, LightSeenThroughGlassMatchesTheSplittingPass) {
    auto render = [](const char* eye) {
        json scene = json::parse(R"({
          "camera": {"eye": [0, 0, 4], "look_at": [0, 0, 0], "fov_y": 36, "width": 128, "height": 128},
          "materials": {"glass": {"type": "glass", "ior": 1.5}},
          "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "glass"}],
          "lights": [{"type": "sphere", "center": [0, 3, 6], "radius": 1.5, "power": [1000, 1000, 1000]}]})");
        scene["render"] = {{"photons", 1000000}, {"eye", eye}, {"initial_radius", 0.1}};
        Scene parsed = parseScene(scene.dump(), "light-in-glass.json");
        Renderer renderer(parsed, parsed.render, context());
        renderer.begin();
        while (renderer.step(0) > 0) {
        }
        Image image = renderer.snapshot();
        double sum = 0;
        for (float v : image.rgb) sum += v;
        return std::make_pair(sum, renderer.stats().eyePasses);
    };
    auto [fixedSum, fixedPasses] = render("fixed");
    auto [stochasticSum, passes] = render("stochastic");
    std::printf("light seen through glass: stochastic / fixed %.4f (%llu eye passes)\n", stochasticSum / fixedSum,
                (unsigned long long)passes);
    ASSERT_GT(fixedSum, 0.0) << "the light must be seen in the ball";
    EXPECT_GT(passes, 20u);
    EXPECT_NEAR(stochasticSum / fixedSum, 1.0, 0.05);
}
