// Error of an image against a reference, as the team quotes it (shared/refs/README.md).
#pragma once
#include "film/image.h"

namespace ppmcl {

struct Region {
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1; // inclusive pixel bounds; x1 < 0: the whole image
};

struct ImageError {
    double rmse = 0;
    double relMse = 0; // mean over pixels and channels of (x - y)^2 / (y^2 + 0.01)
};

// Throws std::invalid_argument if the sizes differ or the region lies outside the image.
ImageError compareImages(const Image& image, const Image& reference, Region region = {});

} // namespace ppmcl
