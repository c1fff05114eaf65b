// The reference-free error estimate behind --halt-noise (film/noise_estimate.h): exact in
// expectation for an average of independent samples, and the CLI that halts on it.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cli_runner.h"
#include "film/noise_estimate.h"

namespace ppmcl {
namespace {

// An error that persists and falls as N^-a (the radius' blur, the flux so far), different
// in every pixel: the estimate is exact, whatever a, once it has measured a.
TEST(NoiseEstimate, MeasuresAPersistentErrorThatFallsAsAPowerOfThePhotons) {
    const int pixels = 3000;
    const double value = 0.5;
    std::mt19937 random(5);
    std::normal_distribution<double> spread(0.0, 1.0);
    std::vector<double> errors(size_t(pixels) * 3);
    for (double& e : errors) e = spread(random);
    for (double a : {0.2, 0.35, 0.6}) {
        NoiseEstimate estimate;
        EXPECT_FALSE(estimate.relMse().has_value());
        auto imageAt = [&](uint64_t n) {
            Image image(pixels, 1);
            for (size_t i = 0; i < errors.size(); ++i) image.rgb[i] = float(value + 0.05 * errors[i] * std::pow(double(n), -a));
            return image;
        };
        auto trueRelMse = [&](uint64_t n) {
            Image image = imageAt(n);
            double sum = 0;
            for (float x : image.rgb) sum += (x - value) * (x - value) / (value * value + 0.01);
            return sum / double(image.rgb.size());
        };
        for (uint64_t n : {1000u, 1600u, 2000u, 3000u, 4000u, 6500u, 8000u, 16000u, 24000u})
            estimate.add(imageAt(n), n);
        ASSERT_TRUE(estimate.relMse().has_value());
        EXPECT_EQ(estimate.estimatedAt(), 24000u);
        double truth = trueRelMse(24000);
        EXPECT_NEAR(*estimate.relMse(), truth, 0.03 * truth) << "a = " << a;
        // Falling as N^-2a, it reaches a quarter of itself at 4^(1/2a) times the photons.
        double expected = 24000 * std::pow(4.0, 0.5 / a);
        EXPECT_NEAR(double(*estimate.photonsToReach(*estimate.relMse() / 4)), expected, 0.03 * expected) << "a = " << a;
    }
}

// Independent noise averaged (no error persists): the model takes the shared part of I_M's
// error for all of it, so it over-estimates, by (N/M - 1) / ((N/M)^a - 1)^2 with a = 1/2:
// about 5.8 at a doubling. It errs on the side of rendering longer.
TEST(NoiseEstimate, OverEstimatesIndependentNoise) {
    const int pixels = 4000;
    const double value = 0.5, sigma = 0.4;
    std::mt19937 random(5);
    std::normal_distribution<double> noise(0.0, sigma);
    std::vector<double> sums(size_t(pixels) * 3, 0.0);
    NoiseEstimate estimate;
    uint64_t samples = 0;
    for (uint64_t target : {100u, 200u, 400u, 800u}) {
        for (; samples < target; ++samples)
            for (double& s : sums) s += value + noise(random);
        Image image(pixels, 1);
        for (size_t i = 0; i < sums.size(); ++i) image.rgb[i] = float(sums[i] / double(samples));
        estimate.add(image, samples);
    }
    double truth = sigma * sigma / 800.0 / (value * value + 0.01);
    ASSERT_TRUE(estimate.relMse().has_value());
    EXPECT_NEAR(*estimate.relMse() / truth, 1.0 / ((std::sqrt(2.0) - 1) * (std::sqrt(2.0) - 1)), 1.0);
}

TEST(NoiseEstimate, HaltNoiseStopsARenderAndBadValuesAreRefused) {
    std::string scene = testing::writeTestFile("halt-noise.json", testing::tinySceneText());
    std::string out = testing::writeTestFile("halt-noise.exr", "");
    // No photon count: the render runs until the estimate is below the threshold.
    auto halted = testing::runPpmcl("render " + scene + " --halt-noise 0.05 -o " + out);
    EXPECT_EQ(halted.exitCode, 0) << halted.output;
    EXPECT_NE(halted.output.find("noise estimate:      relMSE"), std::string::npos) << halted.output;
    for (const char* bad : {"0", "1.5", "-0.1", "low"}) {
        auto refused = testing::runPpmcl("render " + scene + " --halt-noise " + bad + " -o " + out);
        EXPECT_EQ(refused.exitCode, 2) << bad;
        EXPECT_NE(refused.output.find("--halt-noise"), std::string::npos) << refused.output;
    }
}

} // namespace
} // namespace ppmcl
