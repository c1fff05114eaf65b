#include "film/noise_estimate.h"

#include <algorithm>
#include <cmath>

namespace ppmcl {

namespace {

// mean over pixels and channels of (a - b)^2 / (a^2 + 0.01)
double relativeChange(const Image& now, const Image& before) {
    double sum = 0;
    for (size_t i = 0; i < now.rgb.size(); ++i) {
        double a = now.rgb[i], b = before.rgb[i];
        sum += (a - b) * (a - b) / (a * a + 0.01);
    }
    return sum / double(now.rgb.size());
}

} // namespace

void NoiseEstimate::add(const Image& image, uint64_t photons) {
    if (earlierPhotons_ == 0 || earlier_.rgb.size() != image.rgb.size()) {
        earlier_ = image;
        earlier_.layers.clear();
        earlierPhotons_ = photons;
        return;
    }
    double ratio = double(photons) / double(earlierPhotons_);
    if (ratio < 1.5) return;
    double change = relativeChange(image, earlier_);
    nextRatio_ = 2;
    if (ratio >= 2) {
        nextRatio_ = 1.5;
        // The change over a doubling, per doubling: how fast the error falls.
        changes_.push_back({photons, change / std::log2(ratio)});
        earlier_ = image;
        earlier_.layers.clear();
        earlierPhotons_ = photons;
    }
    // The error's decay exponent from how the changes per doubling fall, relMSE ~ N^-2a: a
    // least-squares line through log D against log N over every doubling so far (two
    // doublings' changes alone swing with their noise); until there are two, a = 1/2.
    double a = 0.5;
    if (changes_.size() >= 2) {
        double n = double(changes_.size()), sx = 0, sy = 0, sxx = 0, sxy = 0;
        for (const auto& [photonsThen, d] : changes_) {
            double x = std::log(double(photonsThen)), y = std::log(std::max(d, 1e-300));
            sx += x;
            sy += y;
            sxx += x * x;
            sxy += x * y;
        }
        double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
        if (std::isfinite(slope)) a = -0.5 * slope;
        a = std::clamp(a, kSlowestDecay, kFastestDecay);
    }
    decay_ = a;
    // The error e_N ~ N^-a shared by the image at M (e_M = (N / M)^a e_N): I_M - I_N =
    // ((N / M)^a - 1) e_N.
    double factor = std::pow(ratio, a) - 1;
    estimate_ = change / (factor * factor);
    estimatedAt_ = photons;
}

std::optional<uint64_t> NoiseEstimate::photonsToReach(double threshold) const {
    if (!estimate_ || !(threshold > 0)) return std::nullopt;
    return uint64_t(std::ceil(double(estimatedAt_) * std::pow(std::max(1.0, *estimate_ / threshold), 0.5 / decay_)));
}

} // namespace ppmcl
