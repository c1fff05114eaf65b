// Error of an image against a reference, as the team quotes it (shared/refs/README.md).
#pragma once
#include <string>

#include "film/image.h"

namespace ppmcl {

struct Region {
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1; // inclusive pixel bounds; x1 < 0: the whole image
};

struct ImageError {
    double rmse = 0;
    double relMse = 0; // mean over pixels and channels of (x - y)^2 / (y^2 + 0.01)
};

// Means of b x b pixel blocks (the team compares 4x4 block means where per-pixel noise
// would dominate, shared/refs/README.md); a partial last row or column of blocks is dropped.
Image blockMeans(const Image& image, int b);

// An image file as compareImages wants it, in linear RGB: float files (EXR) as stored, integer
// files (PNG: 8-bit sRGB, as ppmcl writes them) decoded from sRGB, so a PNG is compared by the
// light it shows rather than by its encoded bytes. Throws UsageError naming the file if it
// cannot be read or holds a NaN or infinity, which would make every figure NaN.
Image readImageForComparison(const std::string& path);
float srgbToLinear(float encoded); // the inverse of linearToSrgb on [0, 1]

// Throws std::invalid_argument if the sizes differ or the region lies outside the image.
ImageError compareImages(const Image& image, const Image& reference, Region region = {});

} // namespace ppmcl
