// Device functions under PoCL against host double-precision references.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <functional>
#include <random>

#include "accel/kdtree.h"
#include "host_reference.h"
#include "opencl_fixture.h"
#include "kernels/shared/camera.h"
#include "kernels/shared/estimator.h"
#include "kernels/shared/geometry.h"
#include "kernels/shared/microfacet.h"
#include "kernels/shared/pass_parameters.h"
#include "render/radius_schedule.h"
#include "scene/emission_guide.h"
#include "scene/scene_loader.h"

using namespace ppmcl;
using namespace ppmcl::testing;

namespace {

// Reference ray-primitive distance in double; `ambiguous` when the ray passes within a
// relative 1e-4 of an edge or grazes, where float and double may rightly disagree.
double referenceDistance(const Primitive& p, dvec o, dvec d, bool& ambiguous) {
    ambiguous = false;
    if (p.type == PRIMITIVE_SPHERE) {
        dvec oc = sub(o, d3(p.a));
        double r = p.a.w, b = dotd(oc, d), c = dotd(oc, oc) - r * r, disc = b * b - c;
        if (std::fabs(disc) < 1e-4 * r * r) ambiguous = true;
        if (disc < 0) return INFINITY;
        double t0 = -b - std::sqrt(disc), t1 = -b + std::sqrt(disc);
        if (t0 > 0) return t0;
        return t1 > 0 ? t1 : INFINITY;
    }
    dvec e1 = d3(p.edge1), e2 = d3(p.edge2), n = crossd(e1, e2);
    double denominator = dotd(n, d);
    if (std::fabs(denominator) < 1e-6 * std::sqrt(dotd(n, n))) { ambiguous = true; return INFINITY; }
    double t = dotd(n, sub(d3(p.a), o)) / denominator;
    dvec hit = sub({o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]}, d3(p.a));
    // Solve hit = u e1 + v e2 in the plane by Cramer's rule on the normal's projections.
    double nn = dotd(n, n);
    double u = dotd(crossd(hit, e2), n) / nn, v = dotd(crossd(e1, hit), n) / nn;
    double margin = 1e-4;
    bool inside = p.type == PRIMITIVE_TRIANGLE ? (u >= 0 && v >= 0 && u + v <= 1) : (u >= 0 && v >= 0 && u <= 1 && v <= 1);
    double edge = p.type == PRIMITIVE_TRIANGLE ? std::min({u, v, 1 - u - v}) : std::min({u, v, 1 - u, 1 - v});
    if (std::fabs(edge) < margin || std::fabs(t) < 1e-4) ambiguous = true;
    return inside && t > 0 ? t : INFINITY;
}

// Photon i's direction and flux from emitEach, for n photons of the guide's lights.
void emitPhotons(const EmissionGuide& guide, int n, std::vector<float4>& directions, std::vector<float4>& fluxes) {
    cl::Program program = buildUnitTestProgram("-D HAS_EMISSION_CONES");
    cl::Kernel kernel(program, "emitEach");
    cl::Buffer origins(context().context(), CL_MEM_WRITE_ONLY, n * sizeof(float4));
    cl::Buffer d(context().context(), CL_MEM_WRITE_ONLY, n * sizeof(float4));
    cl::Buffer f(context().context(), CL_MEM_WRITE_ONLY, n * sizeof(float4));
    run(kernel, n, buffer(guide.lights), cl_int(guide.lights.size()), buffer(guide.cones), origins, d, f, cl_ulong(7), cl_int(n));
    directions = read<float4>(d, n);
    fluxes = read<float4>(f, n);
}

// The mean flux per photon that lands in a region of directions, and its standard error.
std::pair<double, double> meanFluxIn(const std::vector<float4>& d, const std::vector<float4>& flux,
                                     const std::function<bool(dvec)>& contains) {
    double sum = 0, sum2 = 0;
    size_t n = d.size();
    for (size_t i = 0; i < n; ++i)
        if (contains(d3(d[i]))) { sum += flux[i].x; sum2 += double(flux[i].x) * flux[i].x; }
    double mean = sum / n;
    return {mean, std::sqrt((sum2 / n - mean * mean) / n)};
}

} // namespace

TEST(Kernels, RayPrimitiveIntersectionMatchesDouble) {
    cl::Program program = buildUnitTestProgram("-D HAS_SPHERES -D HAS_PARALLELOGRAMS");
    cl::Kernel kernel(program, "intersectEach");
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1, 1);
    const int n = 30000;
    std::vector<Primitive> primitives(n);
    std::vector<float4> origins(n), directions(n);
    for (int i = 0; i < n; ++i) {
        Primitive& p = primitives[i];
        p.type = i % 3;
        // Sizes and distances over six decades: errors must be relative, not absolute.
        double scale = std::pow(10.0, 3 * u(rng));
        p.a = f4(u(rng) * scale, u(rng) * scale, u(rng) * scale, (0.2 + std::fabs(u(rng))) * scale);
        p.edge1 = f4(u(rng) * scale, u(rng) * scale, u(rng) * scale);
        p.edge2 = f4(u(rng) * scale, u(rng) * scale, u(rng) * scale);
        dvec target = {p.a.x + 0.3 * scale * u(rng), p.a.y + 0.3 * scale * u(rng), p.a.z + 0.3 * scale * u(rng)};
        if (p.type != PRIMITIVE_SPHERE)
            target = {p.a.x + 0.5 * p.edge1.x + 0.4 * p.edge2.x * (1 + u(rng)), p.a.y + 0.5 * p.edge1.y + 0.4 * p.edge2.y * (1 + u(rng)),
                      p.a.z + 0.5 * p.edge1.z + 0.4 * p.edge2.z * (1 + u(rng))};
        dvec origin = {target[0] + 4 * scale * u(rng), target[1] + 4 * scale * u(rng), target[2] + 4 * scale * u(rng)};
        origins[i] = f4(origin[0], origin[1], origin[2]);
        dvec d = unit(sub(target, d3(origins[i])));
        directions[i] = f4(d[0], d[1], d[2]);
    }
    cl::Buffer distances(context().context(), CL_MEM_WRITE_ONLY, n * sizeof(float));
    run(kernel, n, buffer(primitives), buffer(origins), buffer(directions), distances, cl_int(n));
    std::vector<float> t = read<float>(distances, n);
    int compared = 0, hits[3] = {0, 0, 0};
    for (int i = 0; i < n; ++i) {
        bool ambiguous;
        // The reference takes the float inputs exactly as the device saw them.
        dvec d = d3(directions[i]);
        double expected = referenceDistance(primitives[i], d3(origins[i]), d, ambiguous);
        if (ambiguous) continue;
        ++compared;
        if (std::isinf(expected)) {
            EXPECT_EQ(t[i], NO_HIT) << "primitive " << i << " type " << primitives[i].type;
        } else {
            ++hits[primitives[i].type];
            EXPECT_NEAR(t[i], expected, 2e-5 * expected) << "primitive " << i << " type " << primitives[i].type;
        }
    }
    EXPECT_GT(compared, n * 9 / 10);
    for (int type = 0; type < 3; ++type) EXPECT_GT(hits[type], 1000) << "type " << type;
}

TEST(Kernels, FresnelConservesEnergyAndMatchesDouble) {
    cl::Program program = buildUnitTestProgram("");
    cl::Kernel kernel(program, "fresnelEach");
    std::vector<cl_float2> input;
    for (double eta : {1 / 1.5, 1.5, 1 / 2.4, 1.33, 1.0})
        for (int k = 0; k <= 1000; ++k) input.push_back({{float(k / 1000.0), float(eta)}});
    cl::Buffer output(context().context(), CL_MEM_WRITE_ONLY, input.size() * sizeof(cl_float2));
    run(kernel, input.size(), buffer(input), output, cl_int(input.size()));
    auto result = read<cl_float2>(output, input.size());
    for (size_t i = 0; i < input.size(); ++i) {
        double cosI = input[i].s[0], eta = input[i].s[1];
        double sin2T = eta * eta * (1 - cosI * cosI);
        float reflectance = result[i].s[0];
        if (sin2T >= 1) {
            EXPECT_EQ(reflectance, 1.0f) << "total internal reflection, cos " << cosI << " eta " << eta;
            continue;
        }
        double cosT = std::sqrt(1 - sin2T), n1 = 1, n2 = 1 / eta;
        double rs = (n1 * cosI - n2 * cosT) / (n1 * cosI + n2 * cosT), rp = (n2 * cosI - n1 * cosT) / (n2 * cosI + n1 * cosT);
        double ts = 2 * n1 * cosI / (n1 * cosI + n2 * cosT), tp = 2 * n1 * cosI / (n2 * cosI + n1 * cosT);
        double r = 0.5 * (rs * rs + rp * rp);
        // Transmittance from the transmission amplitudes: an independent route to T.
        double t = cosI > 0 ? n2 * cosT / (n1 * cosI) * 0.5 * (ts * ts + tp * tp) : 0;
        // Near the critical angle R depends on cos t ~ sqrt(cos i - cos critical): a rounding
        // of the float input moves R by about eps / cos t, which the tolerance allows.
        double tolerance = 2e-6 / std::max(cosT, 0.02);
        EXPECT_NEAR(reflectance, r, tolerance) << "cos " << cosI << " eta " << eta;
        if (cosI > 0) {
            EXPECT_NEAR(reflectance + t, 1.0, tolerance) << "cos " << cosI << " eta " << eta;
        }
        EXPECT_NEAR(result[i].s[1], cosT, tolerance);
    }
}

// The same header on both sides: the device's values of the rough conductor agree with the
// host's. Directions are kept 3 degrees off the horizon and alpha >= 0.05, where a float
// rounding moves the values by far less than the tolerance.
TEST(Kernels, ConductorMatchesTheHost) {
    cl::Program program = buildUnitTestProgram("");
    cl::Kernel kernel(program, "conductorEach");
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
    auto randomDirection = [&] {
        float cosTheta = 0.05f + 0.95f * uniform(rng), phi = 2 * float(M_PI) * uniform(rng);
        float sinTheta = std::sqrt(1 - cosTheta * cosTheta);
        return float4{sinTheta * std::cos(phi), sinTheta * std::sin(phi), cosTheta, 0};
    };
    const int n = 1000;
    std::vector<float4> wo(n), wi(n);
    std::vector<cl_float2> u(n);
    for (int i = 0; i < n; ++i) {
        wo[i] = randomDirection();
        wo[i].w = 0.05f + 0.95f * uniform(rng);
        wi[i] = randomDirection();
        u[i] = {{std::min(uniform(rng), 0.999999f), std::min(uniform(rng), 0.999999f)}};
    }
    cl::Buffer values(context().context(), CL_MEM_WRITE_ONLY, n * sizeof(float4));
    cl::Buffer sampled(context().context(), CL_MEM_WRITE_ONLY, n * sizeof(float4));
    run(kernel, n, buffer(wo), buffer(wi), buffer(u), values, sampled, cl_int(n));
    std::vector<float4> deviceValues = read<float4>(values, n), deviceSampled = read<float4>(sampled, n);
    auto close = [](float device, float host) { return std::fabs(device - host) <= 1e-4f * std::fabs(host) + 1e-30f; };
    int weighted = 0;
    for (int i = 0; i < n; ++i) {
        float3 o = XYZ(wo[i]), in = XYZ(wi[i]);
        float alpha = wo[i].w, weight;
        float3 direction = sampleConductor(o, alpha, u[i].s[0], u[i].s[1], &weight);
        EXPECT_PRED2(close, deviceValues[i].x, conductorBsdf(o, in, alpha)) << i;
        EXPECT_PRED2(close, deviceValues[i].y, conductorPdf(o, in, alpha)) << i;
        EXPECT_NEAR(deviceSampled[i].x, direction.x, 1e-4f) << i;
        EXPECT_NEAR(deviceSampled[i].y, direction.y, 1e-4f) << i;
        EXPECT_NEAR(deviceSampled[i].z, direction.z, 1e-4f) << i;
        // A direction within rounding of the horizon may be kept on one side and not the other.
        if (std::fabs(direction.z) > 1e-4f) {
            EXPECT_PRED2(close, deviceValues[i].z, weight) << i;
            weighted += weight > 0;
        }
    }
    EXPECT_GT(weighted, n / 2);
}

TEST(Kernels, RefractionFollowsSnellsLaw) {
    cl::Program program = buildUnitTestProgram("");
    cl::Kernel kernel(program, "refractEach");
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1, 1);
    const int n = 5000;
    std::vector<float4> directions(n), normals(n);
    std::vector<float> etas(n);
    for (int i = 0; i < n; ++i) {
        dvec normal = unit({u(rng), u(rng), u(rng)}), d = unit({u(rng), u(rng), u(rng)});
        if (dotd(d, normal) > 0) d = {-d[0], -d[1], -d[2]};
        normals[i] = f4(normal[0], normal[1], normal[2]);
        directions[i] = f4(d[0], d[1], d[2]);
        etas[i] = i % 2 ? 1 / 1.5f : 1.5f;
    }
    cl::Buffer output(context().context(), CL_MEM_WRITE_ONLY, n * sizeof(float4));
    run(kernel, n, buffer(directions), buffer(normals), buffer(etas), output, cl_int(n));
    auto result = read<float4>(output, n);
    int refracted = 0;
    for (int i = 0; i < n; ++i) {
        dvec d = d3(directions[i]), normal = d3(normals[i]), t = d3(result[i]);
        double sinI = std::sqrt(dotd(crossd(d, normal), crossd(d, normal)));
        if (etas[i] * sinI >= 1) { EXPECT_EQ(dotd(t, t), 0.0); continue; }
        ++refracted;
        double sinT = std::sqrt(dotd(crossd(t, normal), crossd(t, normal)));
        EXPECT_NEAR(dotd(t, t), 1.0, 1e-5);
        EXPECT_NEAR(sinT, etas[i] * sinI, 1e-5);
        EXPECT_LT(dotd(t, normal), 0.0);                           // it crosses the surface
        EXPECT_NEAR(dotd(t, unit(crossd(d, normal))), 0.0, 1e-5) << i; // in the plane of incidence
    }
    EXPECT_GT(refracted, n / 2);
}

TEST(Kernels, TreeQueryOnDeviceMatchesBruteForce) {
    cl::Program program = buildUnitTestProgram("-D UPDATE_BATCH");
    cl::Kernel refitLeaves(program, "refitLeaves"), refitLevel(program, "refitLevel"), query(program, "queryEach");
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u(0, 1);
    const int n = 20000, queries = 4000, maxMatches = 64;
    std::vector<HitPoint> points(n);
    for (int i = 0; i < n; ++i) points[i].position = f4(u(rng) * 4, u(rng) * 0.1, u(rng) * 4);
    HitPointTree tree = buildHitPointTree(points);
    std::vector<HitPointState> states(n);
    for (auto& s : states) s.radius2 = 0.01f * u(rng) * u(rng); // radii differ, as after shrinking
    std::vector<float> table(1, 1.0f);
    cl::Buffer kdNodes = buffer(tree.nodes), stateBuffer = buffer(states), tableBuffer = buffer(table);
    cl::Buffer maxRadius2(context().context(), CL_MEM_READ_WRITE, tree.nodes.size() * sizeof(float));
    for (int i = 0; i < n; ++i) points[i].state = i;
    cl::Buffer pointBuffer = buffer(points);
    run(refitLeaves, tree.leafCount(), kdNodes, maxRadius2, cl_int(tree.firstLeaf()), cl_int(tree.leafCount()), pointBuffer,
        stateBuffer, tableBuffer, ScheduleTail{1, 0.5f, 1.0f, 0});
    for (int level = tree.depth - 1; level >= 0; --level)
        run(refitLevel, size_t(1) << level, maxRadius2, cl_int((1 << level) - 1), cl_int(1 << level));
    std::vector<float4> queryPoints(queries);
    for (auto& q : queryPoints) q = f4(u(rng) * 4.4 - 0.2, u(rng) * 0.1, u(rng) * 4.4 - 0.2);
    cl::Buffer matches(context().context(), CL_MEM_WRITE_ONLY, queries * maxMatches * sizeof(int));
    cl::Buffer counts(context().context(), CL_MEM_WRITE_ONLY, queries * sizeof(int));
    run(query, queries, buffer(queryPoints), cl_int(queries), kdNodes, maxRadius2, cl_int(tree.firstLeaf()), pointBuffer,
        stateBuffer, matches, cl_int(maxMatches), counts);
    auto found = read<int>(matches, queries * maxMatches);
    auto foundCount = read<int>(counts, queries);
    size_t total = 0;
    for (int q = 0; q < queries; ++q) {
        std::vector<int> expected;
        for (int i = 0; i < n; ++i) {
            float dx = queryPoints[q].x - points[i].position.x, dy = queryPoints[q].y - points[i].position.y,
                  dz = queryPoints[q].z - points[i].position.z;
            if (dx * dx + dy * dy + dz * dz <= states[i].radius2) expected.push_back(i);
        }
        ASSERT_EQ(foundCount[q], int(expected.size())) << "query " << q;
        ASSERT_LE(foundCount[q], maxMatches);
        std::vector<int> got(found.begin() + q * maxMatches, found.begin() + q * maxMatches + foundCount[q]);
        std::sort(got.begin(), got.end());
        EXPECT_EQ(got, expected) << "query " << q;
        total += expected.size();
    }
    EXPECT_GT(total, size_t(queries)); // queries do find HitPoints
}

// Many work-items race for one HitPoint; the result must be the sequential rule's.
class PerPhotonUpdate : public ::testing::TestWithParam<std::tuple<CountingRule, UpdateForm>> {};

TEST_P(PerPhotonUpdate, ConcurrentUpdatesMatchSequentialReference) {
    auto [counting, form] = GetParam();
    if (!formRunsHere(form)) GTEST_SKIP() << "the renderer never runs this form on this device";
    cl::Program program = buildUnitTestProgram("-D UPDATE_PER_PHOTON" + updateFormOptions(form));
    cl::Kernel feed(program, "feedOneHitPoint");
    const double r0 = 0.5, alpha = 0.5;
    RadiusSchedule schedule = makeRadiusSchedule(r0, alpha, counting);
    cl::Buffer table = buffer(schedule.radius2);
    const float4 flux = f4(1.0, 2.0, 0.5);
    for (unsigned cutoff : {0u, 3000u, 20000u}) {
        const unsigned photons = 200000;
        // Photons at distance^2 between R^2(cutoff) and R^2(cutoff + 1): exactly cutoff + 1 of
        // them fit; cutoff 0 here means every photon lands on the HitPoint itself.
        double distance2 = cutoff == 0 ? 0.0
                                       : std::sqrt(double(referenceRadius2(r0, alpha, counting, cutoff)) *
                                                   double(referenceRadius2(r0, alpha, counting, cutoff + 1)));
        unsigned accepted = cutoff == 0 ? photons : cutoff + 1;
        cl::Buffer state = buffer(std::vector<HitPointState>{perPhotonState()});
        run(feed, photons, state, float(distance2), flux, table, schedule.tail(),
            cl_uint(photons));
        HitPointState result = read<HitPointState>(state, 1)[0];
        long double u = 0;
        for (unsigned k = 0; k < accepted; ++k) u += 1.0L / referenceRadius2(r0, alpha, counting, k);
        EXPECT_EQ(result.count, accepted) << "cutoff " << cutoff;
        EXPECT_NEAR(batchSum(result, 0) / double(u), 1.0, 1e-4) << "cutoff " << cutoff;
        EXPECT_NEAR(batchSum(result, 1) / double(2 * u), 1.0, 1e-4) << "cutoff " << cutoff;
        EXPECT_NEAR(batchSum(result, 2) / double(0.5 * u), 1.0, 1e-4) << "cutoff " << cutoff;
    }
}

std::string countingAndFormName(const ::testing::TestParamInfo<std::tuple<CountingRule, UpdateForm>>& info) {
    return std::string(std::get<0>(info.param) == CountingRule::Unit ? "Unit" : "Alpha") + updateFormName(std::get<1>(info.param));
}

INSTANTIATE_TEST_SUITE_P(Counting, PerPhotonUpdate,
                         ::testing::Combine(::testing::Values(CountingRule::Unit, CountingRule::Alpha),
                                            ::testing::Values(UpdateForm::Exchange, UpdateForm::Locked)),
                         countingAndFormName);

class BatchUpdate : public ::testing::TestWithParam<std::tuple<CountingRule, UpdateForm>> {};

TEST_P(BatchUpdate, ShrinkKernelMatchesSequentialReference) {
    auto [counting, form] = GetParam();
    if (!formRunsHere(form)) GTEST_SKIP() << "the renderer never runs this form on this device";
    cl::Program program = buildUnitTestProgram(std::string("-D UPDATE_BATCH") + (counting == CountingRule::Unit ? " -D COUNTING_UNIT" : "") +
                                               updateFormOptions(form));
    cl::Kernel feed(program, "feedOneHitPoint"), endBatch(program, "endBatch");
    const double r0 = 0.5, alpha = 0.7;
    std::vector<float> table(1, 1.0f);
    cl::Buffer tableBuffer = buffer(table);
    HitPointState initial{};
    initial.radius2 = float(r0 * r0);
    cl::Buffer state = buffer(std::vector<HitPointState>{initial});
    // Sequential batch rule in long double: ratio = (N + alpha M)/(N + M), tau scaled likewise.
    long double radius2 = r0 * r0, tau = 0, n = 0;
    unsigned long long count = 0;
    std::mt19937 rng(1);
    for (int batch = 0; batch < 60; ++batch) {
        unsigned m = 1 + rng() % 5000;
        run(feed, m, state, 0.0f, f4(0.25, 0.25, 0.25), tableBuffer, ScheduleTail{1, 0.0f, 0.0f, 0}, cl_uint(m));
        run(endBatch, 1, state, cl_uint(1), float(alpha), buffer(std::vector<cl_ulong>(4, 0)));
        long double ratio = (n + alpha * m) / (n + m);
        radius2 *= ratio;
        tau = (tau + 0.25L * m) * ratio;
        n += counting == CountingRule::Unit ? m : alpha * m;
        count += m;
    }
    HitPointState result = read<HitPointState>(state, 1)[0];
    EXPECT_EQ(result.count, count);
    EXPECT_EQ(result.batchCount, 0u);
    EXPECT_EQ(batchSum(result, 0), 0.0);
    EXPECT_NEAR(result.radius2 / double(radius2), 1.0, 1e-4);
    EXPECT_NEAR(result.flux.x / double(tau), 1.0, 1e-4);
    EXPECT_NEAR(result.flux.z / double(tau), 1.0, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Counting, BatchUpdate,
                         ::testing::Combine(::testing::Values(CountingRule::Unit, CountingRule::Alpha),
                                            ::testing::Values(UpdateForm::Exchange, UpdateForm::Locked)),
                         countingAndFormName);

TEST(RadiusSchedule, TableAndTailMatchTheClosedForm) {
    for (CountingRule counting : {CountingRule::Unit, CountingRule::Alpha})
        for (double alpha : {0.1, 0.5, 0.9}) {
            RadiusSchedule s = makeRadiusSchedule(1.0, alpha, counting);
            for (unsigned k : {0u, 1u, 10u, 4095u, 4096u, 10000u, 1000000u, 100000000u, 4000000000u}) {
                double expected = double(referenceRadius2(1.0, alpha, counting, k));
                double got = radius2AfterPhotons(k, s.radius2.data(), s.tail());
                if (expected < 1e-36) { // below float's normal range (alpha counting, alpha 0.1)
                    EXPECT_LT(got, 1e-35) << "k " << k << " alpha " << alpha;
                    continue;
                }
                EXPECT_NEAR(got / expected, 1.0, 2e-5) << "k " << k << " alpha " << alpha;
            }
        }
}

TEST(Kernels, ABuildFailureShowsTheBuildLog) {
    std::string broken = "__kernel void broken(__global float* x) { x[0] = undefinedName; }\n";
    try {
        context().buildProgram("broken.cl", "", {{"broken.cl", broken.c_str()}});
        FAIL() << "a broken kernel built";
    } catch (const OpenClError& e) {
        std::string message = e.what();
        EXPECT_NE(message.find("clBuildProgram"), std::string::npos) << message;
        EXPECT_NE(message.find("build log"), std::string::npos) << message;
        EXPECT_NE(message.find("undefinedName"), std::string::npos) << message; // the compiler's own words
    }
}

// The device's camera rays and filter offsets against the host's, from the same header: one
// function on both sides, so they agree to float rounding (PoCL's erf, sqrt and cos may differ
// from the host's by an ulp or two).
TEST(Kernels, CameraRaysMatchTheHost) {
    cl::Program program = buildUnitTestProgram("");
    cl::Kernel kernel(program, "cameraRayEach");
    std::mt19937 generator(3);
    std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
    CameraSpec spec;
    spec.eye = {1, 2, 3};
    spec.lookAt = {0, 0.5f, -1};
    spec.width = 64;
    spec.height = 48;
    for (int lens = 0; lens < 4; ++lens) {
        spec.filter = lens % 3; // FILTER_BOX, FILTER_TENT, FILTER_GAUSSIAN, FILTER_BOX
        spec.apertureRadius = lens == 0 ? 0.0f : 0.05f * lens;
        spec.focusDistance = lens == 0 ? 0.0f : 1.5f * lens;
        std::vector<Camera> camera = {makeCamera(spec)};
        const int n = 1000;
        std::vector<float4> samples(n);
        for (float4& s : samples)
            s = float4{uniform(generator) * spec.width, uniform(generator) * spec.height, uniform(generator), uniform(generator)};
        samples[0] = float4{0, 0, 0, 0};
        samples[1] = float4{32, 24, 0.5f, 0.5f};
        cl::Buffer origins(context().context(), CL_MEM_WRITE_ONLY, n * sizeof(float4));
        cl::Buffer directions(context().context(), CL_MEM_WRITE_ONLY, n * sizeof(float4));
        cl::Buffer offsets(context().context(), CL_MEM_WRITE_ONLY, n * sizeof(cl_float2));
        run(kernel, n, buffer(camera), buffer(samples), origins, directions, offsets, cl_int(n));
        auto deviceOrigins = read<float4>(origins, n), deviceDirections = read<float4>(directions, n);
        auto deviceOffsets = read<cl_float2>(offsets, n);
        double worst = 0;
        for (int i = 0; i < n; ++i) {
            float3 origin, direction;
            cameraRay(&camera[0], samples[i].x, samples[i].y, samples[i].z, samples[i].w, &origin, &direction);
            const float host[] = {origin.x, origin.y, origin.z, direction.x, direction.y, direction.z,
                                  filterOffset(spec.filter, samples[i].z), filterOffset(spec.filter, samples[i].w)};
            const float device[] = {deviceOrigins[i].x, deviceOrigins[i].y, deviceOrigins[i].z,
                                    deviceDirections[i].x, deviceDirections[i].y, deviceDirections[i].z,
                                    deviceOffsets[i].s[0], deviceOffsets[i].s[1]};
            for (int c = 0; c < 8; ++c) {
                // Origins relative to the eye's size (about 3.7), directions and offsets absolute.
                double error = std::fabs(double(host[c]) - device[c]) / (c < 3 ? 3.75 : 1.0);
                worst = std::max(worst, error);
                EXPECT_LT(error, 1e-5) << "camera " << lens << " sample " << i << " component " << c;
            }
        }
        std::printf("camera %d (filter %d, aperture %g): largest device-host difference %.3g\n", lens, spec.filter,
                    spec.apertureRadius, worst);
    }
}

TEST(Kernels, StructLayoutsAgreeWithTheHost) {
    cl::Program program = buildUnitTestProgram("");
    cl::Kernel kernel(program, "structSizes");
    cl::Buffer sizes(context().context(), CL_MEM_WRITE_ONLY, 15 * sizeof(cl_int));
    run(kernel, 1, sizes);
    std::vector<cl_int> device = read<cl_int>(sizes, 15);
    std::vector<size_t> host = {sizeof(Primitive), sizeof(Material), sizeof(Light), sizeof(EmissionCone), sizeof(BvhNode),
                                sizeof(KdNode), sizeof(HitPoint), sizeof(HitPointState), sizeof(Camera),
                                sizeof(ScheduleTail), sizeof(EyePassParameters), sizeof(PhotonPassParameters), sizeof(DirectLightParameters),
                                sizeof(Instance), sizeof(AuxiliaryParameters)};
    for (size_t i = 0; i < host.size(); ++i) EXPECT_EQ(size_t(device[i]), host[i]) << "struct " << i;

#define STRUCT_FIELD(type, field) {#type "::" #field, offsetof(type, field)},
    const std::vector<std::pair<const char*, size_t>> fields = {
#include "kernels/struct_fields.h"
    };
#undef STRUCT_FIELD
    cl::Kernel offsetsKernel(program, "structOffsets");
    cl::Buffer offsets(context().context(), CL_MEM_WRITE_ONLY, fields.size() * sizeof(cl_int));
    run(offsetsKernel, 1, offsets);
    std::vector<cl_int> deviceOffsets = read<cl_int>(offsets, fields.size());
    for (size_t i = 0; i < fields.size(); ++i) EXPECT_EQ(size_t(deviceOffsets[i]), fields[i].second) << fields[i].first;
}

// Guided emission from sphere's point light (half-space guiding and a caustic cone around the
// glass ball): the flux photons carry into any region of directions must be the light's power
// times the region's share of the sphere of directions, as for uniform emission; only the
// half-space that reaches no geometry is left empty (its flux would have reached nothing).
TEST(Kernels, GuidedEmissionCarriesTheUniformFluxIntoEveryRegion) {
    Scene scene = loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/sphere.json");
    EmissionGuide guide = guideEmission(scene, Skips{}, 100); // cones 100x as dense as elsewhere
    ASSERT_EQ(guide.causticLights, 1);
    ASSERT_EQ(guide.lights[0].coneCount, 1);
    ASSERT_EQ(guide.lights[0].emissionSigns.y, -1.0f);
    const int n = 4'000'000;
    std::vector<float4> d, flux;
    emitPhotons(guide, n, d, flux);

    // Regions: the cone toward the ball (in double, from the scene), four bands of equal solid
    // angle in the lower half (-y is toward the floor), and the upper half.
    dvec light = {4, 6, 3}, toBall = unit(sub({0, 1, 0}, light));
    double distance = std::sqrt(50.0), cosCone = std::sqrt(1 - 1 / (distance * distance));
    struct Region { const char* name; double solidAngle; std::function<bool(dvec)> contains; };
    std::vector<Region> regions = {
        {"cone toward the ball", 2 * M_PI * (1 - cosCone), [&](dvec v) { return dotd(v, toBall) >= cosCone; }},
        {"upper half", 0, [](dvec v) { return v[1] > 0; }},
    };
    for (int band = 0; band < 4; ++band)
        regions.push_back({"lower band", 2 * M_PI * 0.25, [band](dvec v) { return v[1] <= -0.25 * band && v[1] > -0.25 * (band + 1); }});
    double power = guide.lights[0].power.x;
    for (const Region& region : regions) {
        auto [mean, standardError] = meanFluxIn(d, flux, region.contains);
        double expected = power * region.solidAngle / (4 * M_PI);
        EXPECT_NEAR(mean, expected, 5 * standardError + 1e-9 * power) << region.name;
        if (expected > 0) {
            EXPECT_NEAR(mean / expected, 1.0, 0.01) << region.name;
        }
    }
    // Photons per steradian in the cone are 100 times those elsewhere: that is the point.
    int inCone = 0;
    for (int i = 0; i < n; ++i) inCone += regions[0].contains(d3(d[i]));
    double f = regions[0].solidAngle / (2 * M_PI), share = 99 * f / (1 + 99 * f);
    EXPECT_NEAR(inCone / double(n), share + (1 - share) * f, 0.005);
}

// A glass ball 2 mm across, 5 m from the light: its cone has 1 - cos = 8e-8, near float's step
// at 1 (6e-8), where 1 - sqrt(1 - sin^2) in float is off by up to 50 % and a cosine taken from
// a float cos theta has a handful of values. With K = 1e7 a third of the photons go into
// the cone; the flux in its inner and outer halves (equal solid angle, tested in double by
// sin theta = |d x axis|) must each be the light's power times their share of the sphere.
// Measured 1.0030 and 1.0013 (standard error 0.0023); bound 1.5 %. Sampled from a float cos
// theta, the cone has two angles (0 and about 0.87 of its half-angle) and both halves fail.
TEST(Kernels, GuidedEmissionIntoAConeNearFloatsStep) {
    Scene scene = parseScene(R"({
      "camera": {"eye": [0, 1, 8], "look_at": [0, 1, 0], "fov_y": 40, "width": 8, "height": 8},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}, "glass": {"type": "glass", "ior": 1.5}},
      "shapes": [{"type": "quad", "corner": [-8, 0, -8], "edge1": [0, 0, 16], "edge2": [16, 0, 0], "material": "floor"},
                 {"type": "sphere", "center": [3, 1, 0], "radius": 0.001, "material": "glass"}],
      "lights": [{"type": "point", "position": [0, 5, 0], "intensity": [10, 10, 10]}]})", "narrow-cone.json");
    EmissionGuide guide = guideEmission(scene, Skips{}, 1e7);
    ASSERT_EQ(guide.lights[0].coneCount, 1);
    const int n = 2'000'000;
    std::vector<float4> d, flux;
    emitPhotons(guide, n, d, flux);
    dvec toBall = sub({3, 1, 0}, {0, 5, 0});
    double distance = std::sqrt(dotd(toBall, toBall)), sin2Max = 1e-6 / (distance * distance);
    double oneMinusCosMax = sin2Max / (1 + std::sqrt(1 - sin2Max));
    toBall = unit(toBall);
    // 1 - cos theta from sin theta, which float directions give to ~1e-7 relative here.
    auto oneMinusCos = [&](dvec v) {
        dvec c = crossd(unit(v), toBall);
        double sin2 = dotd(c, c);
        return dotd(v, toBall) > 0 ? sin2 / (1 + std::sqrt(1 - sin2)) : 2.0;
    };
    double power = guide.lights[0].power.x;
    int inCone = 0;
    for (int i = 0; i < n; ++i) inCone += oneMinusCos(d3(d[i])) <= oneMinusCosMax;
    EXPECT_GT(inCone, n / 10) << "the cone gets its share of the photons (measured 1/6)";
    for (int half = 0; half < 2; ++half) {
        auto [mean, standardError] = meanFluxIn(d, flux, [&](dvec v) {
            double x = oneMinusCos(v) / oneMinusCosMax;
            return half == 0 ? x <= 0.5 : x > 0.5 && x <= 1;
        });
        double expected = power * 2 * M_PI * 0.5 * oneMinusCosMax / (4 * M_PI);
        std::printf("%s half of the cone: flux / expected %.4f (standard error %.4f)\n", half ? "outer" : "inner",
                    mean / expected, standardError / expected);
        EXPECT_NEAR(mean / expected, 1.0, 0.015) << (half ? "outer" : "inner") << " half";
    }
}

// A diffuse bounce from the floor under sphere's glass ball, guided toward it (K = 8): the
// weights that guided bounces carry into any region of directions must add up to the
// region's cosine-weighted measure, as plain cosine sampling gives, while the ball's cone
// gets more of the photons.
TEST(Kernels, GuidedBounceCarriesTheCosineWeightIntoEveryRegion) {
    cl::Program program = buildUnitTestProgram("");
    cl::Kernel kernel(program, "bounceEach");
    const int n = 4'000'000;
    dvec point = {0.8, 0, 0.3}, centre = {0, 1, 0}; // beside the ball's foot, the ball above
    double radius = 1;
    std::vector<float4> spheres = {f4(centre[0], centre[1], centre[2], radius), f4(5, 0.5, 5, 0.5)};
    cl::Buffer directions(context().context(), CL_MEM_WRITE_ONLY, n * sizeof(float4));
    run(kernel, n, f4(point[0], point[1], point[2]), f4(0, 1, 0), buffer(spheres), cl_int(spheres.size()), 8.0f,
        directions, cl_ulong(3), cl_int(n));
    std::vector<float4> d = read<float4>(directions, n);
    dvec toBall = sub(centre, point);
    double distance = std::sqrt(dotd(toBall, toBall)), cosCone = std::sqrt(1 - radius * radius / (distance * distance));
    toBall = unit(toBall);
    // The cosine-weighted measure (1/pi) integral of cos over a region, by quadrature on a fine
    // grid of the hemisphere, so that the cone's share is exact and not assumed.
    auto cosineMeasure = [](const std::function<bool(dvec)>& contains) {
        const int steps = 1500;
        double sum = 0;
        for (int i = 0; i < steps; ++i)
            for (int j = 0; j < 2 * steps; ++j) {
                double theta = (i + 0.5) * (M_PI / 2) / steps, phi = (j + 0.5) * M_PI / steps;
                dvec v = {std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi)};
                if (contains(v)) sum += std::cos(theta) * std::sin(theta) * (M_PI / 2 / steps) * (M_PI / steps);
            }
        return sum / M_PI;
    };
    struct Region { const char* name; std::function<bool(dvec)> contains; };
    std::vector<Region> regions = {{"cone toward the ball", [&](dvec v) { return dotd(v, toBall) >= cosCone; }}};
    for (int band = 0; band < 4; ++band)
        regions.push_back({"band of elevation", [band](dvec v) { return v[1] > 0.25 * band && v[1] <= 0.25 * (band + 1); }});
    int inCone = 0;
    for (const Region& region : regions) {
        double sum = 0, sum2 = 0;
        int hits = 0;
        for (int i = 0; i < n; ++i)
            if (region.contains(d3(d[i]))) { sum += d[i].w; sum2 += double(d[i].w) * d[i].w; ++hits; }
        if (&region == &regions[0]) inCone = hits;
        double mean = sum / n, standardError = std::sqrt((sum2 / n - mean * mean) / n);
        double expected = cosineMeasure(region.contains);
        EXPECT_NEAR(mean, expected, 5 * standardError + 1e-4) << region.name;
        EXPECT_NEAR(mean / expected, 1.0, 0.01) << region.name;
    }
    double coneMeasure = cosineMeasure(regions[0].contains);
    EXPECT_GT(inCone, 1.5 * coneMeasure * n) << "the ball's cone (" << coneMeasure << " of the cosine measure) gets more";
    for (int i = 0; i < n; ++i) ASSERT_GE(d[i].y * (d[i].w > 0), 0.0f) << "a live photon leaves above the floor";
}

// The per-photon rule under real contention. RACE_WINDOW_FOR_TESTS makes each work-item hold
// the count it read until another work-item takes it (or, under the lock, for the whole
// window), so the compare-exchange or the lock is lost and the retry path runs (without it
// PoCL loses about 5 exchanges in 4M); COUNT_LOST_EXCHANGES_FOR_TESTS counts the losses.
// Photons at a fixed distance d are accepted while d^2 <= R^2(k), so the sequential algorithm
// stops at exactly `stop` photons, whatever their order, with the sum of 1 / R^2(k) over
// k < stop. An update that accepts against a count it read before another work-item took it
// (a read, then atomic_inc; or plain writes without the lock) overshoots the count or sums
// stale radii.
class PerPhotonRace : public ::testing::TestWithParam<UpdateForm> {};

TEST_P(PerPhotonRace, LostRacesAreRetriedAndMatchTheSequentialRule) {
    if (!formRunsHere(GetParam())) GTEST_SKIP() << "the renderer never runs this form on this device";
    cl::Program program = buildUnitTestProgram("-D UPDATE_PER_PHOTON -D RACE_WINDOW_FOR_TESTS=20000 -D COUNT_LOST_EXCHANGES_FOR_TESTS" +
                                               updateFormOptions(GetParam()));
    cl::Kernel feed(program, "feedOneHitPoint");
    RadiusSchedule schedule = makeRadiusSchedule(1.0, 0.5, CountingRule::Unit);
    auto radius2 = [&](unsigned k) {
        return radius2AfterPhotons(k, schedule.radius2.data(), schedule.tail());
    };
    const unsigned stop = 3000, photons = 30000;
    ASSERT_GT(radius2(stop - 1), radius2(stop));
    float distance2 = 0.5f * (radius2(stop - 1) + radius2(stop));
    double sequential = 0;
    for (unsigned k = 0; k < stop; ++k) sequential += 1.0 / radius2(k);
    cl::Buffer table = buffer(schedule.radius2);
    unsigned lostInAll = 0;
    for (int repeat = 0; repeat < 3; ++repeat) {
        cl::Buffer state = buffer(std::vector<HitPointState>{perPhotonState()});
        run(feed, photons, state, distance2, float4{1, 1, 1, 0}, table, schedule.tail(), cl_uint(photons));
        HitPointState s = read<HitPointState>(state, 1)[0];
        lostInAll += s.batchCount;
        EXPECT_EQ(s.count, stop) << "repeat " << repeat << ", " << s.batchCount << " exchanges lost";
        // Float division on the device (2.5 ulp in OpenCL) against the host's; summation order.
        EXPECT_NEAR(batchSum(s, 0) / sequential, 1.0, 1e-6) << "repeat " << repeat;
    }
    // Two PoCL threads give about one lost exchange per accepted photon with the window.
    std::printf("lost exchanges in 3 runs of %u photons (%u accepted each): %u\n", photons, stop, lostInAll);
    EXPECT_GT(lostInAll, 0u) << "no race happened: the retry path was not tested";
}

INSTANTIATE_TEST_SUITE_P(Forms, PerPhotonRace, ::testing::Values(UpdateForm::Exchange, UpdateForm::Locked),
                         [](const ::testing::TestParamInfo<UpdateForm>& info) { return updateFormName(info.param); });

// The batch rule's sums under the same window: each work-item holds the batch count it read
// (under the lock, for the whole window), so an update that lets another in before it writes
// loses counts and sums. Every photon is within the radius: M and the sum are the photons'.
class BatchRace : public ::testing::TestWithParam<UpdateForm> {};

TEST_P(BatchRace, EveryPhotonIsCountedAndSummed) {
    if (!formRunsHere(GetParam())) GTEST_SKIP() << "the renderer never runs this form on this device";
    cl::Program program = buildUnitTestProgram("-D UPDATE_BATCH -D RACE_WINDOW_FOR_TESTS=2000" + updateFormOptions(GetParam()));
    cl::Kernel feed(program, "feedOneHitPoint");
    std::vector<float> unitTable(1, 1.0f);
    cl::Buffer table = buffer(unitTable);
    const unsigned photons = 30000;
    for (int repeat = 0; repeat < 3; ++repeat) {
        HitPointState initial{};
        initial.radius2 = 1.0f;
        cl::Buffer state = buffer(std::vector<HitPointState>{initial});
        run(feed, photons, state, 0.25f, float4{1, 2, 0.5f, 0}, table, ScheduleTail{1, 0.0f, 0.0f, 0}, cl_uint(photons));
        HitPointState s = read<HitPointState>(state, 1)[0];
        EXPECT_EQ(s.batchCount, photons) << "repeat " << repeat;
        EXPECT_EQ(batchSum(s, 0), double(photons)) << "repeat " << repeat;
        EXPECT_EQ(batchSum(s, 1), 2.0 * photons) << "repeat " << repeat;
        EXPECT_EQ(s.lock, 0u);
    }
}

INSTANTIATE_TEST_SUITE_P(Forms, BatchRace, ::testing::Values(UpdateForm::Exchange, UpdateForm::Locked),
                         [](const ::testing::TestParamInfo<UpdateForm>& info) { return updateFormName(info.param); });
