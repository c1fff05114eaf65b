// The image's error without a reference, for --halt-noise and the progress line.
//
// What it measures: how much the image changed since it had M of its N photons,
//     D = mean over pixels and channels of (I_N - I_M)^2 / (I_N^2 + 0.01),
// read as a Richardson extrapolation: if the image's error falls as e_N ~ N^-a and the
// image at M carries the same error grown by (N / M)^a (progressive photon mapping's errors
// persist: the radius' blur and the flux of the photons so far are shared by I_M and I_N), then
// I_M - I_N = ((N / M)^a - 1) e_N and relMSE(I_N) = D / ((N / M)^a - 1)^2. The exponent a is
// measured from how D itself falls over the doublings of the photons so far. It is an
// estimate of error that is still moving; error that no longer moves (a bias the radius has
// stopped shrinking) is not in it. How it predicts the true relMSE against ../shared/refs:
// docs/benchmarks.md, "Halting at a noise level".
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
    // Photons at which the estimate, falling as N^-2a, reaches `threshold`.
    std::optional<uint64_t> photonsToReach(double threshold) const;

private:
    Image earlier_;
    uint64_t earlierPhotons_ = 0;
    double nextRatio_ = 1.5;
    std::optional<double> estimate_;
    uint64_t estimatedAt_ = 0;
    std::vector<std::pair<uint64_t, double>> changes_; // (photons, D per doubling) at each doubling
    double decay_ = 0.5;                               // a
    // The measured exponent is held to these: relMSE falling between N^-0.4 and N^-1.6
    // (progressive photon mapping's falls between N^-alpha and N^-1 for its alpha; a fit
    // outside is noise).
    static constexpr double kSlowestDecay = 0.2, kFastestDecay = 0.8;
};

} // namespace ppmcl
