// Image textures and mesh texture coordinates: the loader (sRGB decoding, refusals), the
// bilinear repeating lookup against a double computation, and a textured floor rendered as a
// quad and as a two-triangle OBJ mesh with texture coordinates, against the closed form.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "kernels/shared/textures.h"
#include "opencl_fixture.h"
#include "render_to_end.h"
#include "render/renderer.h"
#include "scene/scene_loader.h"
#include "scratch_files.h"

using namespace ppmcl;
using namespace ppmcl::testing;
using nlohmann::json;

namespace {

const int kWidth = 4, kHeight = 2;
// 8-bit sRGB values, row 0 at the top.
const unsigned char kPixels[kHeight][kWidth][3] = {{{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {128, 128, 128}},
                                                   {{10, 20, 30}, {200, 100, 50}, {255, 255, 255}, {0, 0, 0}}};

std::filesystem::path directory() {
    static std::filesystem::path d = freshDirectory("image-textures");
    return d;
}

std::string writePng() {
    std::string path = (directory() / "albedo.png").string();
    auto out = OIIO::ImageOutput::create(path);
    OIIO::ImageSpec spec(kWidth, kHeight, 3, OIIO::TypeDesc::UINT8);
    EXPECT_TRUE(out->open(path, spec));
    EXPECT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, kPixels));
    out->close();
    return path;
}

double srgbToLinear(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }

double texel(int x, int y, int c) {
    x = ((x % kWidth) + kWidth) % kWidth;
    y = ((y % kHeight) + kHeight) % kHeight;
    return srgbToLinear(kPixels[y][x][c] / 255.0);
}

// Bilinear and repeating, in double: texel centres at ((x + 0.5) / w, 1 - (y + 0.5) / h).
double bilinear(double u, double v, int c) {
    u -= std::floor(u);
    v -= std::floor(v);
    double x = u * kWidth - 0.5, y = (1 - v) * kHeight - 0.5;
    int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    double tx = x - x0, ty = y - y0;
    return (texel(x0, y0, c) * (1 - tx) + texel(x0 + 1, y0, c) * tx) * (1 - ty) +
           (texel(x0, y0 + 1, c) * (1 - tx) + texel(x0 + 1, y0 + 1, c) * tx) * ty;
}

// A 2 m floor, (u, v) = ((x + 1) / 2, (z + 1) / 2) as a quad (edge1 along x, edge2 along z),
// seen straight down from 0.9 m (fov 60, 32 pixels) under a point light.
json floorScene(const json& floor) {
    json scene = json::parse(R"({
      "camera": {"eye": [0, 0.9, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 60, "width": 32, "height": 32},
      "lights": [{"type": "point", "position": [0.3, 2, -0.2], "intensity": [5, 5, 5]}],
      "render": {"photons": 100000, "eye": "fixed", "direct": "rays", "initial_radius": 0.02}})");
    scene["materials"] = {{"textured", {{"type", "diffuse"}, {"albedo", {{"texture", writePng()}}}}}};
    scene["shapes"] = {floor};
    return scene;
}

json quadFloor() {
    return {{"type", "quad"}, {"corner", {-1, 0, -1}}, {"edge1", {2, 0, 0}}, {"edge2", {0, 0, 2}}, {"material", "textured"}};
}

json meshFloor(bool withUvs) {
    std::filesystem::path file = directory() / (withUvs ? "floor.obj" : "floor-no-uvs.obj");
    std::ofstream out(file);
    out << "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\n";
    if (withUvs) out << "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 3/3 2/2\nf 1/1 4/4 3/3\n";
    else out << "f 1 3 2\nf 1 4 3\n";
    return {{"type", "mesh"}, {"file", file.string()}, {"material", "textured"}};
}

std::string errorOf(const json& scene) {
    try {
        parseScene(scene.dump(), (directory() / "textures.json").string());
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

} // namespace

TEST(ImageTextures, LoaderDecodesSrgbAndLooksUpBilinearly) {
    Scene scene = parseScene(floorScene(quadFloor()).dump(), (directory() / "textures.json").string());
    const Material& m = scene.materials[0];
    ASSERT_EQ(m.texture, TEXTURE_IMAGE);
    ASSERT_EQ(scene.textureImages.size(), 1u);
    EXPECT_EQ(scene.textureImages[0].width, kWidth);
    EXPECT_EQ(scene.textureImages[0].height, kHeight);
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x) {
            const float4& t = scene.texels[size_t(y * kWidth + x)];
            EXPECT_NEAR(t.x, texel(x, y, 0), 1e-6);
            EXPECT_NEAR(t.z, texel(x, y, 2), 1e-6);
        }
    int compared = 0;
    for (double u = -1.3; u < 2.4; u += 0.037)
        for (double v = -0.9; v < 2.1; v += 0.041) {
            float3 albedo = materialAlbedo(&m, float(u), float(v), scene.textureImages.data(), scene.texels.data());
            EXPECT_NEAR(albedo.x, bilinear(u, v, 0), 2e-5) << u << ", " << v;
            EXPECT_NEAR(albedo.y, bilinear(u, v, 1), 2e-5) << u << ", " << v;
            ++compared;
        }
    EXPECT_GT(compared, 5000);

    json twice = floorScene(quadFloor());
    twice["materials"]["again"] = twice["materials"]["textured"];
    EXPECT_EQ(parseScene(twice.dump(), (directory() / "textures.json").string()).textureImages.size(), 1u)
        << "a file two materials name is read once";
}

// "scale" multiplies (u, v) before the lookup: repeats, and a negative one mirrors.
TEST(ImageTextures, ScaleRepeatsAndMirrors) {
    for (const json& scale : {json(2.5), json({3.0, -1.5}), json({-0.5, 4.0})}) {
        json file = floorScene(quadFloor());
        file["materials"]["textured"]["albedo"]["scale"] = scale;
        Scene scene = parseScene(file.dump(), (directory() / "textures.json").string());
        double su = scale.is_array() ? scale[0].get<double>() : scale.get<double>();
        double sv = scale.is_array() ? scale[1].get<double>() : su;
        int compared = 0;
        for (double u = -0.7; u < 1.6; u += 0.043)
            for (double v = -0.6; v < 1.7; v += 0.047) {
                float3 albedo = materialAlbedo(&scene.materials[0], float(u), float(v), scene.textureImages.data(), scene.texels.data());
                EXPECT_NEAR(albedo.x, bilinear(u * su, v * sv, 0), 1e-4) << scale << " at " << u << ", " << v;
                EXPECT_NEAR(albedo.z, bilinear(u * su, v * sv, 2), 1e-4) << scale << " at " << u << ", " << v;
                ++compared;
            }
        EXPECT_GT(compared, 2000);
    }
    const std::string at = "materials.textured.albedo.scale";
    for (const auto& [value, expected] : std::vector<std::pair<json, std::string>>{
             {json(0.0), at + ": expected a non-zero number"},
             {json({1.0, 2.0, 3.0}), at + ": expected a number or an array of 2 numbers"},
             {json("big"), at + ": expected a number or an array of 2 numbers"},
             {json({1.0, 2e6}), at + "[1]: expected a number in [-1e+06, 1e+06]"}}) {
        json file = floorScene(quadFloor());
        file["materials"]["textured"]["albedo"]["scale"] = value;
        EXPECT_NE(errorOf(file).find(expected), std::string::npos) << errorOf(file);
    }
    json beside = json::parse(R"({"checkerboard": {}, "scale": 2})");
    json file = floorScene(quadFloor());
    file["materials"]["textured"]["albedo"] = beside;
    EXPECT_NE(errorOf(file).find("albedo.scale: expected a scale beside \"texture\""), std::string::npos) << errorOf(file);
}

TEST(ImageTextures, BadTexturesAreRefused) {
    json missing = floorScene(quadFloor());
    missing["materials"]["textured"]["albedo"]["texture"] = "nowhere.png";
    std::string error = errorOf(missing);
    EXPECT_NE(error.find("materials.textured.albedo.texture: expected a readable image file: "), std::string::npos) << error;
    EXPECT_NE(error.find("nowhere.png: no such file"), std::string::npos) << error;

    std::string bright = (directory() / "bright.exr").string();
    auto out = OIIO::ImageOutput::create(bright);
    OIIO::ImageSpec spec(1, 1, 3, OIIO::TypeDesc::FLOAT);
    const float value[3] = {0.5f, 1.5f, 0.5f};
    ASSERT_TRUE(out->open(bright, spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, value));
    out->close();
    json tooBright = floorScene(quadFloor());
    tooBright["materials"]["textured"]["albedo"]["texture"] = bright;
    error = errorOf(tooBright);
    EXPECT_NE(error.find("texel (0, 0) has 1.5"), std::string::npos) << error;

    json both = floorScene(quadFloor());
    both["materials"]["textured"]["albedo"]["checkerboard"] = json::object();
    EXPECT_NE(errorOf(both).find("either a texture or a checkerboard"), std::string::npos) << errorOf(both);

    error = errorOf(floorScene(meshFloor(false)));
    EXPECT_NE(error.find("a face without texture coordinates, under a textured material"), std::string::npos) << error;
}

// Shadow rays at each pixel centre's floor point: albedo(u, v) / pi I cos / d^2, the quad's
// (u, v) its own parameters and the mesh's interpolated from its vertices' vt.
TEST(ImageTextures, TexturedFloorMatchesTheClosedFormAsQuadAndAsMesh) {
    for (bool mesh : {false, true}) {
        Scene scene = parseScene(floorScene(mesh ? meshFloor(true) : quadFloor()).dump(), (directory() / "textures.json").string());
        EXPECT_EQ(scene.triangleUvs.size(), mesh ? 2u : 0u);
        Image image = renderToEnd(scene);
        double worst = 0;
        int compared = 0;
        double t = std::tan(M_PI / 6);
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 32; ++x) {
                double px = 0.9 * t * (2 * (x + 0.5) / 32 - 1), pz = -0.9 * t * (1 - 2 * (y + 0.5) / 32);
                double u = (px + 1) / 2, v = (pz + 1) / 2;
                double dx = 0.3 - px, dy = 2, dz = -0.2 - pz, d2 = dx * dx + dy * dy + dz * dz;
                for (int c = 0; c < 3; ++c) {
                    double expected = bilinear(u, v, c) / M_PI * 5 * (dy / std::sqrt(d2)) / d2;
                    worst = std::max(worst, std::fabs(image.pixel(x, y)[c] - expected) / (expected + 1e-3));
                    ++compared;
                }
            }
        std::printf("%s: worst pixel %.2e off the closed form over %d values\n", mesh ? "mesh" : "quad", worst, compared);
        EXPECT_LT(worst, 1e-3) << (mesh ? "mesh" : "quad");
    }
}

// Mitsuba 3.9.1 (scalar_rgb), rendering a quad whose vertices' v is 0 at its bottom under an
// image whose top row is red and bottom row blue, shows red at the quad's top from an OBJ and
// blue from a PLY (it flips an OBJ's v by default, not a PLY's); a rectangle (v = 0 at its
// bottom edge) shows blue at its top, and with a to_uv scale of v by 0.5 red all over (its
// lookup reaches only the image's top half: the scale applies before the image's v = 0 at
// the top, which no flip of the shape's v reproduces). The same XML files through ppmcl must
// show the same.
TEST(ImageTextures, MitsubaXmlMeshesReadTheirImagesAsMitsubaDoes) {
    std::filesystem::path d = freshDirectory("uv-orientation");
    // 8 rows, so that bilinear lookups near either edge stay within one colour.
    unsigned char rows[8][2][3] = {};
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 2; ++x) rows[y][x][y < 4 ? 0 : 2] = 255;
    auto out = OIIO::ImageOutput::create((d / "tex.png").string());
    ASSERT_TRUE(out->open((d / "tex.png").string(), OIIO::ImageSpec(2, 8, 3, OIIO::TypeDesc::UINT8)));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, rows));
    out->close();
    std::ofstream(d / "quad.obj") << "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
    std::ofstream(d / "quad.ply") << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                                     "property float u\nproperty float v\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
                                     "-1 -1 0 0 0\n1 -1 0 1 0\n1 1 0 1 1\n-1 1 0 0 1\n3 0 1 2\n3 0 2 3\n";
    struct Case {
        const char* name;
        std::string shape, toUv;
        bool topRed, bottomRed; // Mitsuba's
    };
    const std::string halfV = R"(<transform name="to_uv"><scale x="1" y="0.5"/></transform>)";
    const Case cases[] = {
        {"obj", R"(type="obj"><string name="filename" value="quad.obj"/><boolean name="face_normals" value="true"/>)", "", true, false},
        {"ply", R"(type="ply"><string name="filename" value="quad.ply"/><boolean name="face_normals" value="true"/>)", "", false, true},
        {"rectangle", R"(type="rectangle">)", "", false, true},
        {"rectangle, v scaled by 0.5", R"(type="rectangle">)", halfV, true, true},
        {"obj, v scaled by 0.5", R"(type="obj"><string name="filename" value="quad.obj"/><boolean name="face_normals" value="true"/>)", halfV,
         true, true},
    };
    int index = 0;
    for (const Case& c : cases) {
        std::string xml = R"(<scene version="3.0.0">
  <sensor type="perspective"><float name="fov" value="60"/><transform name="to_world"><lookat origin="0,0,3" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/><rfilter type="box"/></film></sensor>
  <shape )" + c.shape + R"(
    <bsdf type="twosided"><bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="tex.png"/>
    <string name="filter_type" value="nearest"/>)" + c.toUv + R"(</texture></bsdf></bsdf></shape>
  <emitter type="constant"><rgb name="radiance" value="1"/></emitter>
</scene>)";
        std::filesystem::path file = d / ("case" + std::to_string(index++) + ".xml");
        std::ofstream(file) << xml;
        Scene scene = loadScene(file.string(), SceneLoadOptions{true, nullptr});
        scene.render.photons = 20000;
        scene.render.eye = EyeMode::Fixed;
        Image image = renderToEnd(scene);
        for (bool top : {true, false}) {
            const float* pixel = image.pixel(8, top ? 4 : 11);
            bool red = top ? c.topRed : c.bottomRed;
            EXPECT_GT(pixel[red ? 0 : 2], 0.5f) << c.name << ": the quad's " << (top ? "top" : "bottom") << " shows " << (red ? "red" : "blue");
            EXPECT_LT(pixel[red ? 2 : 0], 0.05f) << c.name << (top ? ", top" : ", bottom");
        }
    }
}
