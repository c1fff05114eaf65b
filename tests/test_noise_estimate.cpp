// The reference-free error estimate behind --halt-noise (film/noise_estimate.h): exact in
// expectation for an average of independent samples, and the CLI that halts on it.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cli_runner.h"
#include "film/noise_estimate.h"

namespace ppmcl {
namespace {

// Pixels whose every sample is value + Gaussian noise of sigma: the image after n samples is
// their mean, whose relMSE against the value is known in closed form.
TEST(NoiseEstimate, IsTheVarianceOfAnAverageOfIndependentSamples) {
    const int pixels = 4000;
    const double value = 0.5, sigma = 0.4;
    std::mt19937 random(5);
    std::normal_distribution<double> noise(0.0, sigma);
    std::vector<double> sums(size_t(pixels) * 3, 0.0);
    NoiseEstimate estimate;
    EXPECT_FALSE(estimate.relMse().has_value());
    uint64_t samples = 0;
    int estimates = 0;
    for (uint64_t target = 100; target <= 1600; target += 10) {
        for (; samples < target; ++samples)
            for (double& s : sums) s += value + noise(random);
        if (!estimate.wants(samples)) continue;
        Image image(pixels, 1);
        for (size_t i = 0; i < sums.size(); ++i) image.rgb[i] = float(sums[i] / double(samples));
        estimate.add(image, samples);
        if (!estimate.relMse() || estimate.estimatedAt() != samples) continue;
        ++estimates;
        // relMSE = mean (x - y)^2 / (y^2 + 0.01) with x - y of variance sigma^2 / n.
        double expected = sigma * sigma / double(samples) / (value * value + 0.01);
        EXPECT_NEAR(*estimate.relMse(), expected, 0.12 * expected) << "at " << samples << " samples";
    }
    // Images are taken at 1.5 and 2 times the comparison image's samples: 150, 200, 300, ...
    EXPECT_EQ(estimates, 8);
    // Falling as 1 / n, the estimate reaches a quarter of itself at 4 times the samples.
    EXPECT_EQ(*estimate.photonsToReach(*estimate.relMse() / 4), 4 * estimate.estimatedAt());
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
