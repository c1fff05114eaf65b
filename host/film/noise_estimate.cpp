#include "film/noise_estimate.h"

#include <algorithm>
#include <cmath>

namespace ppmcl {

void NoiseEstimate::add(const Image& image, uint64_t photons) {
    if (earlierPhotons_ == 0 || earlier_.rgb.size() != image.rgb.size()) {
        earlier_ = image;
        earlier_.layers.clear();
        earlierPhotons_ = photons;
        return;
    }
    double ratio = double(photons) / double(earlierPhotons_);
    if (ratio < 1.5) return;
    double sum = 0;
    for (size_t i = 0; i < image.rgb.size(); ++i) {
        double now = image.rgb[i], before = earlier_.rgb[i];
        sum += (now - before) * (now - before) / (now * now + 0.01);
    }
    estimate_ = sum / double(image.rgb.size()) / (ratio - 1);
    estimatedAt_ = photons;
    nextRatio_ = 2;
    if (ratio >= 2) {
        nextRatio_ = 1.5;
        earlier_ = image;
        earlier_.layers.clear();
        earlierPhotons_ = photons;
    }
}

std::optional<uint64_t> NoiseEstimate::photonsToReach(double threshold) const {
    if (!estimate_ || !(threshold > 0)) return std::nullopt;
    return uint64_t(std::ceil(double(estimatedAt_) * std::max(1.0, *estimate_ / threshold)));
}

} // namespace ppmcl
