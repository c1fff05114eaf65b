// Linear RGB images and their files: .exr as linear float, .png as 8-bit sRGB (clamped).
#pragma once
#include <map>
#include <string>
#include <vector>

namespace ppmcl {

// A named layer of an image (an AOV): its channels interleaved per pixel, in an EXR as
// NAME.CHANNEL beside R, G, B.
struct ImageLayer {
    std::string name;
    std::vector<std::string> channels;
    std::vector<float> values;
};

struct Image {
    int width = 0, height = 0;
    std::vector<float> rgb; // row 0 at the top
    std::vector<ImageLayer> layers; // written to EXR files only
    Image() = default;
    Image(int w, int h) : width(w), height(h), rgb(size_t(w) * h * 3, 0.0f) {}
    float* pixel(int x, int y) { return &rgb[(size_t(y) * width + x) * 3]; }
    const float* pixel(int x, int y) const { return &rgb[(size_t(y) * width + x) * 3]; }
};

// Replaces `path` whole or not at all (util/atomic_file.h); throws OutputError naming the file.
// An EXR gets the layers too; a PNG the colour only.
void writeImage(const Image& image, const std::string& path,
                const std::map<std::string, std::string>& metadata = {});
// `attributes`, if given, receives the file's string attributes named "ppmcl:..." (what
// writeImage's metadata put in an EXR).
Image readImage(const std::string& path, std::map<std::string, std::string>* attributes = nullptr);
// The format OpenImageIO reads `path` as, by its contents ("openexr", "png", ...); "" if none.
std::string imageFileFormat(const std::string& path);

// Whether `path` ends in .exr (any case): what writeImage writes as linear float.
bool isExrPath(const std::string& path);

// Throws if `path` does not end in .exr or .png or could not be written (checkOutputFile):
// checked before a render starts, not after.
void checkOutputPath(const std::string& path);

float linearToSrgb(float linear);

} // namespace ppmcl
