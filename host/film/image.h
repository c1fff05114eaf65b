// Linear RGB images and their files: .exr as linear float, .png as 8-bit sRGB (clamped).
#pragma once
#include <map>
#include <string>
#include <vector>

namespace ppmcl {

struct Image {
    int width = 0, height = 0;
    std::vector<float> rgb; // row 0 at the top
    Image() = default;
    Image(int w, int h) : width(w), height(h), rgb(size_t(w) * h * 3, 0.0f) {}
    float* pixel(int x, int y) { return &rgb[(size_t(y) * width + x) * 3]; }
    const float* pixel(int x, int y) const { return &rgb[(size_t(y) * width + x) * 3]; }
};

// Written to a temporary file beside `path` and renamed over it, so a failure never leaves a
// half-written file. Throws std::runtime_error naming the file.
void writeImage(const Image& image, const std::string& path,
                const std::map<std::string, std::string>& metadata = {});
Image readImage(const std::string& path);

// Throws std::runtime_error if the directory `path` would be written in is missing or not
// writable: checked before a render starts, not after. checkOutputPath also wants .exr/.png.
void checkOutputDirectory(const std::string& path);
void checkOutputPath(const std::string& path);

float linearToSrgb(float linear);

} // namespace ppmcl
