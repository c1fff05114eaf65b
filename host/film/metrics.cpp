#include "film/metrics.h"

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "util/errors.h"

namespace ppmcl {

Image blockMeans(const Image& image, int b) {
    Image out(image.width / b, image.height / b);
    for (int y = 0; y < out.height * b; ++y)
        for (int x = 0; x < out.width * b; ++x)
            for (int c = 0; c < 3; ++c) out.pixel(x / b, y / b)[c] += image.pixel(x, y)[c] / float(b * b);
    return out;
}

float srgbToLinear(float encoded) {
    return encoded <= 0.04045f ? encoded / 12.92f : std::pow((encoded + 0.055f) / 1.055f, 2.4f);
}

Image readImageForComparison(const std::string& path) {
    Image image;
    try {
        image = readImage(path);
    } catch (const std::runtime_error& e) {
        throw UsageError(e.what());
    }
    auto input = OIIO::ImageInput::open(path);
    if (input && !input->spec().format.is_floating_point())
        for (float& v : image.rgb) v = srgbToLinear(v);
    for (size_t i = 0; i < image.rgb.size(); ++i)
        if (!std::isfinite(image.rgb[i])) {
            size_t pixel = i / 3;
            throw UsageError(path + ": pixel (" + std::to_string(pixel % image.width) + ", " +
                             std::to_string(pixel / image.width) + ") holds " + (std::isnan(image.rgb[i]) ? "NaN" : "infinity") +
                             "; expected finite values in every pixel");
        }
    return image;
}

ImageError compareImages(const Image& image, const Image& reference, Region r) {
    if (image.width != reference.width || image.height != reference.height)
        throw std::invalid_argument("the reference is " + std::to_string(reference.width) + "x" +
                                    std::to_string(reference.height) + " but the image is " +
                                    std::to_string(image.width) + "x" + std::to_string(image.height));
    if (r.x1 < 0) r = {0, 0, image.width - 1, image.height - 1};
    if (r.x0 < 0 || r.y0 < 0 || r.x1 >= image.width || r.y1 >= image.height || r.x0 > r.x1 || r.y0 > r.y1)
        throw std::invalid_argument("the region lies outside the image");
    double squared = 0, relative = 0;
    size_t n = 0;
    for (int y = r.y0; y <= r.y1; ++y)
        for (int x = r.x0; x <= r.x1; ++x)
            for (int c = 0; c < 3; ++c) {
                double a = image.pixel(x, y)[c], b = reference.pixel(x, y)[c];
                squared += (a - b) * (a - b);
                relative += (a - b) * (a - b) / (b * b + 0.01);
                ++n;
            }
    return {std::sqrt(squared / n), relative / n};
}

} // namespace ppmcl
