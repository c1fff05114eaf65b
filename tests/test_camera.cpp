// Pixel filters and the thin-lens camera (kernels/shared/camera.h) on the host, against
// analytic distributions and double-precision geometry.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

#include "host_reference.h"
#include "kernels/shared/camera.h"
#include "scene/scene.h"

using namespace ppmcl;
using namespace ppmcl::testing;

namespace {

const double kSigma = FILTER_GAUSSIAN_SIGMA, kGaussianRadius = FILTER_GAUSSIAN_RADIUS;
const double kErfOfRadius = std::erf(kGaussianRadius / (kSigma * std::sqrt(2.0)));

struct FilterCase {
    const char* name;
    int filter;
    double radius;
    std::function<double(double)> cdf;
    double variance;
};

// Variance of a normal truncated at +-a sigma: sigma^2 (1 - 2 a phi(a) / (2 Phi(a) - 1)).
double truncatedNormalVariance() {
    double a = kGaussianRadius / kSigma, phi = std::exp(-0.5 * a * a) / std::sqrt(2 * M_PI);
    return kSigma * kSigma * (1 - 2 * a * phi / kErfOfRadius);
}

std::vector<FilterCase> filterCases() {
    return {
        {"box", FILTER_BOX, 0.5, [](double x) { return std::clamp(x + 0.5, 0.0, 1.0); }, 1.0 / 12},
        {"tent", FILTER_TENT, 1.0,
         [](double x) {
             x = std::clamp(x, -1.0, 1.0);
             return x < 0 ? 0.5 * (1 + x) * (1 + x) : 1 - 0.5 * (1 - x) * (1 - x);
         },
         1.0 / 6},
        {"gaussian", FILTER_GAUSSIAN, kGaussianRadius,
         [](double x) {
             x = std::clamp(x, -kGaussianRadius, kGaussianRadius);
             return 0.5 * (1 + std::erf(x / (kSigma * std::sqrt(2.0))) / kErfOfRadius);
         },
         truncatedNormalVariance()},
    };
}

// erf^-1 in double: bisection on std::erf, exact to double's resolution of erf.
double referenceInverseErf(double y) {
    double lo = -6, hi = 6;
    for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) (std::erf(0.5 * (lo + hi)) < y ? lo : hi) = 0.5 * (lo + hi);
    return 0.5 * (lo + hi);
}

// The filter's exact inverse CDF in double, by bisection on its CDF.
double referenceOffset(const FilterCase& f, double u) {
    double lo = -f.radius, hi = f.radius;
    for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) (f.cdf(0.5 * (lo + hi)) < u ? lo : hi) = 0.5 * (lo + hi);
    return 0.5 * (lo + hi);
}

// Kolmogorov-Smirnov distance between the sample's empirical CDF and `cdf`.
double ksDistance(std::vector<double> sample, const std::function<double(double)>& cdf) {
    std::sort(sample.begin(), sample.end());
    double n = double(sample.size()), distance = 0;
    for (size_t i = 0; i < sample.size(); ++i) {
        double f = cdf(sample[i]);
        distance = std::max({distance, f - i / n, (i + 1) / n - f});
    }
    return distance;
}

// A critical value of the KS distance at significance 1e-3: sqrt(-ln(1e-3 / 2) / 2) / sqrt(n).
double ksCritical(size_t n) { return 1.9495 / std::sqrt(double(n)); }

Camera testCamera(float apertureRadius, float focusDistance) {
    CameraSpec spec;
    spec.eye = {1, 2, 3};
    spec.lookAt = {0, 0.5f, -1};
    spec.up = {0, 1, 0};
    spec.fovY = 40;
    spec.width = 64;
    spec.height = 48;
    spec.apertureRadius = apertureRadius;
    spec.focusDistance = focusDistance;
    return makeCamera(spec);
}

dvec d3(float3 v) { return {v.x, v.y, v.z}; }
using ppmcl::testing::d3;

} // namespace

TEST(Camera, InverseErfMatchesDouble) {
    double worst = 0, worstAt = 0;
    for (int i = -100000; i <= 100000; ++i) {
        float y = float(kErfOfRadius * i / 100000.0);
        double error = std::fabs(inverseErf(y) - referenceInverseErf(y));
        if (error > worst) worst = error, worstAt = y;
    }
    std::printf("inverseErf: largest error %.3g at y = %.6f\n", worst, worstAt);
    EXPECT_LT(worst, 1e-5);
}

// The sampled angles' sin and cos (optics.h), over every float step of a fine grid of turns
// in [-1, 1], the quarter turns included: within 2 float ulp of 1 of the double result, and
// sin^2 + cos^2 = 1 as closely, so sampled directions stay unit.
TEST(Camera, SinCosOfTurnsMatchesDouble) {
    const double pi = 3.14159265358979323846;
    double worst = 0, worstAt = 0, worstNorm = 0;
    for (int i = -400000; i <= 400000; ++i) {
        float turns = float(i / 400000.0);
        float sine, cosine;
        sinCosOfTurns(turns, &sine, &cosine);
        double error = std::max(std::fabs(sine - std::sin(2 * pi * double(turns))), std::fabs(cosine - std::cos(2 * pi * double(turns))));
        if (error > worst) worst = error, worstAt = turns;
        worstNorm = std::max(worstNorm, std::fabs(double(sine) * sine + double(cosine) * cosine - 1.0));
    }
    std::printf("sinCosOfTurns: largest error %.3g at %.7f turns, |sin^2 + cos^2 - 1| up to %.3g\n", worst, worstAt, worstNorm);
    EXPECT_LT(worst, 2 * 1.2e-7);
    EXPECT_LT(worstNorm, 4 * 1.2e-7);
    float sine, cosine;
    sinCosOfTurns(0.25f, &sine, &cosine);
    EXPECT_EQ(sine, 1.0f);
    EXPECT_EQ(cosine, 0.0f);
}

// Each filter's offsets, from 1e6 fixed-seed uniform u: the KS distance to the analytic CDF
// below its 1e-3 critical value, every offset within the radius, the variance within 1 %; and
// on a grid of u, the offset equal to the exact inverse CDF (in double) within 1e-5 pixels.
TEST(Camera, FilterOffsetsFollowTheFilter) {
    const size_t n = 1'000'000;
    for (const FilterCase& f : filterCases()) {
        std::mt19937_64 generator(12345);
        std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
        std::vector<double> offsets(n);
        double sum = 0, sumSquares = 0, extreme = 0;
        for (double& x : offsets) {
            x = filterOffset(f.filter, uniform(generator));
            sum += x;
            sumSquares += x * x;
            extreme = std::max(extreme, std::fabs(x));
        }
        double mean = sum / n, variance = sumSquares / n - mean * mean;
        double distance = ksDistance(offsets, f.cdf);
        std::printf("%s: KS %.3g (critical %.3g), variance %.6f (analytic %.6f), largest |offset| %.6f\n", f.name,
                    distance, ksCritical(n), variance, f.variance, extreme);
        EXPECT_LT(distance, ksCritical(n)) << f.name;
        EXPECT_LE(extreme, f.radius) << f.name;
        EXPECT_NEAR(variance / f.variance, 1.0, 0.01) << f.name;
        EXPECT_NEAR(mean, 0.0, 5 * std::sqrt(f.variance / n)) << f.name;

        double worst = 0;
        for (int i = 0; i < 20000; ++i) {
            float u = float(i / 20000.0);
            float x = filterOffset(f.filter, u);
            EXPECT_LE(std::fabs(x), f.radius) << f.name << " u " << u;
            worst = std::max(worst, std::fabs(x - referenceOffset(f, u)));
        }
        float lastU = std::nextafter(1.0f, 0.0f);
        EXPECT_LE(std::fabs(filterOffset(f.filter, lastU)), f.radius) << f.name;
        worst = std::max(worst, std::fabs(filterOffset(f.filter, lastU) - referenceOffset(f, lastU)));
        std::printf("%s: largest inverse-CDF error %.3g pixels\n", f.name, worst);
        EXPECT_LT(worst, 1e-5) << f.name;
    }
    // The box is the pixel: half-open, as the pixel's area is.
    EXPECT_EQ(filterOffset(FILTER_BOX, 0.0f), -0.5f);
    EXPECT_LT(filterOffset(FILTER_BOX, std::nextafter(1.0f, 0.0f)), 0.5f);
}

// With no aperture the ray is the pinhole ray eye.cl traced, bit for bit.
TEST(Camera, PinholeRayIsTheFormerFormula) {
    Camera camera = testCamera(0, 0);
    auto check = [&](float rasterX, float rasterY) {
        float ndcX = 2.0f * rasterX / camera.width - 1.0f;
        float ndcY = 1.0f - 2.0f * rasterY / camera.height;
        float3 expected = normalize(XYZ(camera.forward) + XYZ(camera.right) * ndcX + XYZ(camera.up) * ndcY);
        for (float lensU : {0.0f, 0.3f, 0.9f}) {
            float3 origin, direction;
            cameraRay(&camera, rasterX, rasterY, lensU, 0.7f, &origin, &direction);
            ASSERT_EQ(origin.x, camera.eye.x);
            ASSERT_EQ(origin.y, camera.eye.y);
            ASSERT_EQ(origin.z, camera.eye.z);
            ASSERT_EQ(direction.x, expected.x) << rasterX << ", " << rasterY;
            ASSERT_EQ(direction.y, expected.y) << rasterX << ", " << rasterY;
            ASSERT_EQ(direction.z, expected.z) << rasterX << ", " << rasterY;
        }
    };
    for (int y = 0; y < camera.height; ++y)
        for (int x = 0; x < camera.width; ++x) {
            check(x + 0.5f, y + 0.5f); // eye.cl's own expression: x + 0.5f
            check(x + 0.5f + filterOffset(FILTER_TENT, 0.37f), y + 0.5f + filterOffset(FILTER_GAUSSIAN, 0.81f));
        }
    // And the pixel centres are the ones the reference images' double rays go through.
    for (int y = 0; y < camera.height; y += 7)
        for (int x = 0; x < camera.width; x += 5) {
            float3 origin, direction;
            cameraRay(&camera, x + 0.5f, y + 0.5f, 0.5f, 0.5f, &origin, &direction);
            dvec reference = pixelDirection(camera, x, y);
            for (int c = 0; c < 3; ++c) EXPECT_NEAR(d3(direction)[c], reference[c], 1e-6);
        }
}

// A thin lens: every ray through one raster point meets the plane of focus at the pinhole
// ray's point there, and starts on the lens disc.
TEST(Camera, ThinLensRaysMeetAtThePlaneOfFocus) {
    const float radius = 0.1f, focus = 4.0f;
    Camera camera = testCamera(radius, focus);
    dvec eye = d3(camera.eye), forward = d3(camera.forward);
    std::mt19937_64 generator(7);
    std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
    double worstFocus = 0, worstDisc = 0;
    for (float rasterY : {0.0f, 11.3f, 24.0f, 47.99f})
        for (float rasterX : {0.0f, 5.5f, 32.0f, 50.25f, 63.99f}) {
            float3 origin, direction;
            cameraRay(&camera, rasterX, rasterY, 0.5f, 0.5f, &origin, &direction); // the lens centre
            dvec pinhole = d3(direction);
            dvec target = add(eye, scale(pinhole, focus / dotd(pinhole, forward)));
            double distance = std::sqrt(dotd(sub(target, eye), sub(target, eye)));
            for (int k = 0; k < 200; ++k) {
                cameraRay(&camera, rasterX, rasterY, uniform(generator), uniform(generator), &origin, &direction);
                dvec o = d3(origin), d = d3(direction), offset = sub(o, eye);
                double t = (focus - dotd(offset, forward)) / dotd(d, forward);
                dvec hit = add(o, scale(d, t)), miss = sub(hit, target);
                worstFocus = std::max(worstFocus, std::sqrt(dotd(miss, miss)) / distance);
                worstDisc = std::max({worstDisc, std::fabs(dotd(offset, forward)) / radius,
                                      std::sqrt(dotd(offset, offset)) / radius - 1});
            }
        }
    std::printf("thin lens: largest miss at the plane of focus %.3g of the distance; off the disc %.3g of r\n",
                worstFocus, worstDisc);
    EXPECT_LT(worstFocus, 1e-5);
    // The origin is eye + offset in float: off by up to an ulp of the eye's coordinates (3).
    EXPECT_LT(worstDisc, (1e-6 * radius + 2 * 3 * 0x1p-23) / radius);
}

// The lens points are uniform on the disc: mean at the eye, E|p - eye|^2 = r^2 / 2, and
// (|p - eye| / r)^2 and the polar angle uniform by the KS test.
TEST(Camera, ThinLensOriginsAreUniformOnTheDisc) {
    const float radius = 0.25f;
    Camera camera = testCamera(radius, 3.0f);
    dvec eye = d3(camera.eye), right = d3(camera.lensRight), up = d3(camera.lensUp);
    const int n = 200'000;
    std::mt19937_64 generator(99);
    std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
    dvec sum = {0, 0, 0};
    double sumSquares = 0;
    std::vector<double> radial(n), angular(n);
    for (int i = 0; i < n; ++i) {
        float3 origin, direction;
        cameraRay(&camera, 20.5f, 30.5f, uniform(generator), uniform(generator), &origin, &direction);
        dvec offset = sub(d3(origin), eye);
        sum = add(sum, offset);
        double r2 = dotd(offset, offset);
        sumSquares += r2;
        radial[i] = r2 / (radius * radius);
        angular[i] = std::atan2(dotd(offset, up), dotd(offset, right));
    }
    dvec mean = scale(sum, 1.0 / n);
    double secondMoment = sumSquares / n / (radius * radius);
    double radialKs = ksDistance(radial, [](double x) { return std::clamp(x, 0.0, 1.0); });
    double angularKs = ksDistance(angular, [](double a) { return (a + M_PI) / (2 * M_PI); });
    std::printf("lens: mean offset (%.2g, %.2g, %.2g) r, E|p-eye|^2 = %.5f r^2, KS radial %.3g angular %.3g (critical %.3g)\n",
                mean[0] / radius, mean[1] / radius, mean[2] / radius, secondMoment, radialKs, angularKs, ksCritical(n));
    // Each coordinate has standard deviation r / 2 on the disc.
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean[c], 0.0, 5 * 0.5 * radius / std::sqrt(double(n)));
    EXPECT_NEAR(secondMoment / 0.5, 1.0, 0.01);
    EXPECT_LT(radialKs, ksCritical(n));
    EXPECT_LT(angularKs, ksCritical(n));
}

// The image centre looks along forward, from the eye (pinhole, and the lens centre) or at the
// point focus_distance along forward (any lens point).
TEST(Camera, ImageCentreLooksAlongForward) {
    for (float radius : {0.0f, 0.2f}) {
        Camera camera = testCamera(radius, 5.0f);
        float3 origin, direction;
        cameraRay(&camera, camera.width / 2.0f, camera.height / 2.0f, 0.5f, 0.5f, &origin, &direction);
        for (int c = 0; c < 3; ++c) {
            EXPECT_EQ(d3(origin)[c], d3(camera.eye)[c]);
            EXPECT_NEAR(d3(direction)[c], d3(camera.forward)[c], 1e-7) << "aperture " << radius;
        }
        cameraRay(&camera, camera.width / 2.0f, camera.height / 2.0f, 0.9f, 0.15f, &origin, &direction);
        dvec o = d3(origin), d = d3(direction), forward = d3(camera.forward), eye = d3(camera.eye);
        double t = (5.0 - dotd(sub(o, eye), forward)) / dotd(d, forward);
        dvec miss = sub(add(o, scale(d, t)), add(eye, scale(forward, 5.0)));
        EXPECT_LT(std::sqrt(dotd(miss, miss)), 1e-5 * 5.0) << "aperture " << radius;
    }
}

// makeCamera: unit lens axes, the focus distance defaults to |look_at - eye|.
TEST(Camera, MakeCameraFillsTheLens) {
    Camera camera = testCamera(0.5f, 0);
    dvec right = d3(camera.lensRight), up = d3(camera.lensUp), forward = d3(camera.forward);
    EXPECT_NEAR(dotd(right, right), 1, 1e-6);
    EXPECT_NEAR(dotd(up, up), 1, 1e-6);
    EXPECT_NEAR(dotd(right, up), 0, 1e-6);
    EXPECT_NEAR(dotd(right, forward), 0, 1e-6);
    EXPECT_NEAR(dotd(up, forward), 0, 1e-6);
    EXPECT_NEAR(camera.focusDistance, std::sqrt(1.0 + 1.5 * 1.5 + 16.0), 1e-6);
    EXPECT_EQ(camera.apertureRadius, 0.5f);
    EXPECT_EQ(camera.filter, FILTER_BOX);
    EXPECT_EQ(testCamera(0.5f, 2.5f).focusDistance, 2.5f);
}
