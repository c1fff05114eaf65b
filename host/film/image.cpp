#include "film/image.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "util/atomic_file.h"

namespace ppmcl {

namespace fs = std::filesystem;

float linearToSrgb(float v) {
    v = std::clamp(v, 0.0f, 1.0f);
    return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

static std::string extension(const std::string& path) {
    std::string e = fs::path(path).extension().string();
    std::transform(e.begin(), e.end(), e.begin(), ::tolower);
    return e;
}

bool isExrPath(const std::string& path) { return extension(path) == ".exr"; }

void checkOutputPath(const std::string& path) {
    std::string e = extension(path);
    if (e != ".exr" && e != ".png") throw std::runtime_error(path + ": expected an output file ending in .exr or .png");
    checkOutputFile(path);
}

void writeImage(const Image& image, const std::string& path, const std::map<std::string, std::string>& metadata) {
    bool exr = isExrPath(path);
    // Encoded in memory and written by writeFileAtomically, which checks every write: OIIO's
    // PNG writer does not report a full disk, and left a 0-byte file over the old image.
    std::vector<unsigned char> encoded;
    OIIO::Filesystem::IOVecOutput memory(encoded);
    auto output = OIIO::ImageOutput::create(exr ? "openexr" : "png");
    if (!output || !output->supports("ioproxy"))
        throw OutputError(path + ": this OpenImageIO cannot encode " + (exr ? "EXR" : "PNG") + " in memory");
    // The layers' channels follow R, G, B, interleaved per pixel as OIIO writes them.
    std::vector<std::string> channels = {"R", "G", "B"};
    if (exr)
        for (const ImageLayer& layer : image.layers)
            for (const std::string& c : layer.channels) channels.push_back(layer.name + "." + c);
    OIIO::ImageSpec spec(image.width, image.height, int(channels.size()), exr ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
    spec.channelnames = channels;
    for (const auto& [key, value] : metadata) spec.attribute(key, value);
    bool ok = output->set_ioproxy(&memory) && output->open(path, spec);
    if (ok) {
        if (exr) {
            size_t pixels = size_t(image.width) * image.height, stride = channels.size();
            std::vector<float> interleaved(pixels * stride);
            for (size_t i = 0; i < pixels; ++i) {
                size_t c = 0;
                for (int k = 0; k < 3; ++k) interleaved[i * stride + c++] = image.rgb[i * 3 + k];
                for (const ImageLayer& layer : image.layers)
                    for (size_t k = 0; k < layer.channels.size(); ++k)
                        interleaved[i * stride + c++] = layer.values[i * layer.channels.size() + k];
            }
            ok = output->write_image(OIIO::TypeDesc::FLOAT, interleaved.data());
        } else {
            std::vector<unsigned char> bytes(image.rgb.size());
            for (size_t i = 0; i < bytes.size(); ++i)
                bytes[i] = (unsigned char)std::lround(255.0f * linearToSrgb(image.rgb[i]));
            ok = output->write_image(OIIO::TypeDesc::UINT8, bytes.data());
        }
        ok = output->close() && ok;
    }
    if (!ok || encoded.empty()) throw OutputError(path + ": cannot encode the image: " + output->geterror());
    writeFileAtomically(path, std::string_view(reinterpret_cast<const char*>(encoded.data()), encoded.size()));
}

Image readImage(const std::string& path, std::map<std::string, std::string>* attributes) {
    // Colour as stored: OpenImageIO would otherwise multiply a PNG's colour by its alpha.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto input = OIIO::ImageInput::open(path, &config);
    if (!input) throw std::runtime_error(path + ": cannot read the image: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = input->spec();
    if (attributes) {
        attributes->clear();
        for (const OIIO::ParamValue& attribute : spec.extra_attribs)
            if (attribute.type() == OIIO::TypeDesc::STRING && attribute.name().string().rfind("ppmcl:", 0) == 0)
                (*attributes)[attribute.name().string()] = attribute.get_string();
    }
    Image image(spec.width, spec.height);
    std::vector<float> all(size_t(spec.width) * spec.height * spec.nchannels);
    if (!input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data()))
        throw std::runtime_error(path + ": cannot read the image: " + input->geterror());
    // Grey (with or without alpha) fills all three channels; an alpha channel is not colour.
    bool grey = spec.nchannels < 3;
    for (size_t i = 0; i < size_t(spec.width) * spec.height; ++i)
        for (int c = 0; c < 3; ++c) image.rgb[i * 3 + c] = all[i * spec.nchannels + (grey ? 0 : c)];
    return image;
}

std::string imageFileFormat(const std::string& path) {
    auto input = OIIO::ImageInput::open(path);
    return input ? input->format_name() : "";
}

} // namespace ppmcl
