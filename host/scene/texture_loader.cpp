// Image textures through OpenImageIO: read once per file, as linear RGB. Integer images
// (PNG, JPEG, 8 or 16 bits) are sRGB-encoded and decoded here, as Mitsuba's bitmap does by
// default; float images (EXR, HDR) are taken as linear. An albedo must lie in [0, 1], an
// environment's radiance need only be finite and >= 0.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "scene/scene_fields.h"

namespace ppmcl::scene_file {
namespace {

float srgbToLinear(float v) { return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f); }

// Beyond 2^31 texels the kernels' int offsets would wrap.
constexpr size_t kMaxTexels = size_t(1) << 30;

} // namespace

int loadTextureImage(Scene& scene, const Field& field, bool albedo) {
    std::filesystem::path file = field.string();
    if (file.empty()) field.fail("the path of an image file");
    if (file.is_relative()) file = std::filesystem::path(scene.path).parent_path() / file;
    std::string path = file.lexically_normal().string();
    for (size_t i = 0; i < scene.textureFiles.size(); ++i)
        if (scene.textureFiles[i] == path && albedo) return int(i); // an environment's texels carry its CDFs: its own copy
    auto fail = [&](const std::string& why) { field.fail("a readable image file: " + path + ": " + why); };
    if (!std::filesystem::is_regular_file(file))
        fail(std::filesystem::exists(file) ? "not a regular file (a directory?)" : "no such file");
    auto input = OIIO::ImageInput::open(path);
    if (!input) fail(OIIO::geterror());
    const OIIO::ImageSpec& spec = input->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) fail("an image with no pixels");
    size_t texels = size_t(spec.width) * size_t(spec.height);
    if (texels > kMaxTexels - scene.texels.size()) fail("more texels than 2^30 in all");
    int channels = spec.nchannels;
    // Row by row where the file is in scanlines: a 167-byte PNG whose header claims 30000 x
    // 30000 took 10 GB read whole, before its second row was found missing.
    bool scanlines = spec.tile_width == 0;
    std::vector<float> pixels(size_t(scanlines ? spec.width : texels) * size_t(channels));
    if (!scanlines && !input->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, pixels.data())) fail(input->geterror());
    bool encoded = !spec.format.is_floating_point();
    TextureImage image{};
    image.first = int(scene.texels.size());
    image.width = spec.width;
    image.height = spec.height;
    for (size_t t = 0; t < texels; ++t) {
        size_t x = t % size_t(spec.width), y = t / size_t(spec.width), at = scanlines ? x : t;
        if (scanlines && x == 0 &&
            !input->read_scanlines(0, 0, spec.y + int(y), spec.y + int(y) + 1, 0, 0, channels, OIIO::TypeDesc::FLOAT, pixels.data()))
            fail(input->geterror());
        float rgb[3];
        for (int c = 0; c < 3; ++c) {
            // Grey images give all three channels; alpha and further channels are not read.
            float value = pixels[at * size_t(channels) + size_t(std::min(c, channels >= 3 ? 2 : 0))];
            if (!(value >= 0 && (value <= 1 || !albedo) && value <= kMaxRadiance))
                fail("texel (" + std::to_string(x) + ", " + std::to_string(y) +
                     ") has " + std::to_string(value) + (albedo ? ": an albedo must lie in [0, 1]" : ": expected a radiance >= 0 and finite"));
            rgb[c] = encoded ? srgbToLinear(value) : value;
        }
        scene.texels.push_back(float4{rgb[0], rgb[1], rgb[2], 0});
    }
    scene.textureImages.push_back(image);
    scene.textureFiles.push_back(albedo ? path : std::string());
    return int(scene.textureImages.size()) - 1;
}

} // namespace ppmcl::scene_file
