// The image's error without a reference, for --halt-noise and the progress line.
//
// What it measures: how much the image changed since it had M of its N photons,
//     D = mean over pixels and channels of (I_N - I_M)^2 / (I_N^2 + 0.01),
// scaled by 1 / (N / M - 1). For an estimator that averages independent samples,
// I_N = (M I_M + (N - M) J) / N with J independent of I_M, so E[D] = var(I_N) (N / M - 1):
// the scaled D is the variance term of docs/benchmarks.md's relMSE, with I_N standing for the
// reference in the denominator. Progressive photon mapping is not such an average: its error
// persists from M to N (the radius' blur, the flux so far), so D sees only the part that moved.
// Measured on sphere and sphere-clear (docs/benchmarks.md, "Halting at a noise level"), the
// true relMSE is 3 to 6 times the estimate at a few million photons, where bias dominates,
// and near it or below past 16M; a Richardson reading of D with a fitted decay exponent swung
// by 30x between scenes and was dropped.
#pragma once
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "film/image.h"

namespace ppmcl {

class NoiseEstimate {
public:
    // The image after `photons` photons. The comparison image moves forward once N >= 2 M, so
    // N / M stays in [1.5, 2) whenever an estimate is made: far enough apart for D to be
    // mostly noise, near enough for M's bias to be close to N's.
    void add(const Image& image, uint64_t photons);
    // Whether an image at `photons` would be used: the first, then each at 1.5 and 2 times the
    // comparison image's photons (ratios far beyond compare against an image whose error is
    // no longer the same error).
    bool wants(uint64_t photons) const {
        return earlierPhotons_ == 0 || double(photons) >= (nextRatio_ * double(earlierPhotons_));
    }
    // The last estimate of the relMSE, and at how many photons it was made; nothing yet before
    // the image has 1.5 times the photons of the first one given.
    std::optional<double> relMse() const { return estimate_; }
    uint64_t estimatedAt() const { return estimatedAt_; }
    // Photons at which the estimate, falling as 1 / N, reaches `threshold`.
    std::optional<uint64_t> photonsToReach(double threshold) const;

private:
    Image earlier_;
    uint64_t earlierPhotons_ = 0;
    double nextRatio_ = 1.5;
    std::optional<double> estimate_;
    uint64_t estimatedAt_ = 0;
};

} // namespace ppmcl
