// Hostile input to the loaders added with plastic, mesh lights, PLY and glTF, image textures
// and environment images: each is refused with a message naming the file and what was wrong,
// promptly, not after minutes, gigabytes or a crash of the reader underneath.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <sys/resource.h>
#include <zlib.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "mitsuba_xml_helpers.h"
#include "scene/scene_loader.h"
#include "scratch_files.h"

using namespace ppmcl;
using namespace ppmcl::testing;
using nlohmann::json;

namespace {

std::filesystem::path directory() {
    static std::filesystem::path d = freshDirectory("robustness");
    return d;
}

std::string writeFile(const std::string& name, const std::string& content) {
    std::filesystem::path file = directory() / name;
    std::ofstream(file, std::ios::binary) << content;
    return file.string();
}

json meshScene(const std::string& file, const json& albedo = {0.5, 0.5, 0.5}) {
    return {{"camera", {{"eye", {3, 2, 4}}, {"look_at", {0, 0, 0}}, {"fov_y", 40}, {"width", 16}, {"height", 12}}},
            {"materials", {{"grey", {{"type", "diffuse"}, {"albedo", albedo}}}}},
            {"shapes", {{{"type", "mesh"}, {"file", file}, {"material", "grey"}}}},
            {"lights", {{{"type", "point"}, {"position", {2, 3, 2}}, {"intensity", {1, 1, 1}}}}}};
}

std::string errorOf(const json& scene) {
    try {
        parseScene(scene.dump(), (directory() / "scene.json").string());
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

std::string textureImage() {
    std::string path = (directory() / "grey.png").string();
    std::vector<unsigned char> pixels(4 * 4 * 3, 128);
    auto out = OIIO::ImageOutput::create(path);
    OIIO::ImageSpec spec(4, 4, 3, OIIO::TypeDesc::UINT8);
    EXPECT_TRUE(out->open(path, spec));
    EXPECT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
    out->close();
    return path;
}

// One triangle, inline, with a node hierarchy given by `nodes` (node 0 the scene's root).
std::string gltfWithNodes(const std::string& name, const json& nodes, const std::string& extras = "") {
    // Three float positions (0,0,0), (1,0,0), (0,1,0), base64.
    const std::string buffer = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA";
    json gltf = {{"asset", {{"version", "2.0"}}},
                 {"scene", 0},
                 {"scenes", {{{"nodes", {0}}}}},
                 {"nodes", nodes},
                 {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"mode", 4}}}}}}},
                 {"buffers", {{{"byteLength", 36}, {"uri", "data:application/octet-stream;base64," + buffer}}}},
                 {"bufferViews", {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}}}},
                 {"accessors", {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"},
                                 {"min", {0, 0, 0}}, {"max", {1, 1, 0}}}}}};
    std::string text = gltf.dump();
    if (!extras.empty()) text = text.substr(0, text.size() - 1) + ",\"extras\":" + extras + "}";
    return writeFile(name, text);
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

} // namespace

// tinyobjloader wrapped a texture coordinate index past 2^63 onto some texture coordinate, and
// one out of range was reported as "a face without texture coordinates", naming no line.
TEST(Robustness, ObjTextureAndNormalIndicesAreCheckedWithTheirLine) {
    json textured = {{"texture", textureImage()}};
    const std::string head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n";
    auto objError = [&](const std::string& faces) { return errorOf(meshScene(writeFile("mesh.obj", head + faces), textured)); };
    EXPECT_EQ(objError("f 1/1 2/2 3/3\n"), "");
    EXPECT_EQ(objError("f 1/-3/1 2/-2/-1 3/-1/1\n"), "");
    EXPECT_EQ(objError("f 1/1 2/2 3/3\nf 1//1 2//1 3//1\n").find("line"), std::string::npos) << "v//vn is no index error";
    std::string huge = objError("f 1/1 2/2 3/99999999999999999999\n");
    EXPECT_TRUE(contains(huge, "mesh.obj: line 8: face index \"99999999999999999999\" (in \"3/99999999999999999999\"): "
                               "expected a texture coordinate number in 1..3 (or -1..-3)")) << huge;
    EXPECT_TRUE(contains(objError("f 1/1 2/2 3/9\n"), "line 8: face index \"9\" (in \"3/9\"): expected a texture coordinate"));
    EXPECT_TRUE(contains(objError("f 1/1 2/2 3/-9\n"), "line 8: face index \"-9\""));
    EXPECT_TRUE(contains(objError("f 1/1/1 2/2/2 3/3/1\n"), "line 8: face index \"2\" (in \"2/2/2\"): expected a normal number in 1..1"));
    EXPECT_TRUE(contains(objError("f 1/1 2/2 3/x\n"), "line 8: face index \"x\""));
}

// assimp's PLY reader reserved and looped over the counts an ASCII header gives however short
// the file: 1e7 vertices in a 200-byte file took 38 s, 1e9 took 12 GB and did not end.
TEST(Robustness, PlyCountsTheFileCannotHoldAreRefusedAtOnce) {
    const std::string header = "element vertex 10000000\nproperty float x\nproperty float y\nproperty float z\n"
                               "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    std::string ascii = errorOf(meshScene(writeFile("short.ply", "ply\nformat ascii 1.0\n" + header + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")));
    EXPECT_TRUE(contains(ascii, "short.ply: not a readable mesh: element \"vertex\": 10000000 of them need at least")) << ascii;
    std::string binary = errorOf(meshScene(writeFile("short-binary.ply", "ply\nformat binary_little_endian 1.0\n" + header + std::string(40, '\0'))));
    EXPECT_TRUE(contains(binary, "short-binary.ply: not a readable mesh: element \"vertex\": 10000000 of them need at least 120000000 bytes")) << binary;
    // Exactly as many bytes as the counts need, the last number without a line end: loads.
    EXPECT_EQ(errorOf(meshScene(writeFile("tight.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                                       "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                                       "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2"))),
              "");
}

// assimp's glTF reader recursed into nested JSON and into the node hierarchy: 1e6 nested
// arrays, or a chain of 30 000 nodes, overflowed the stack (a crash), and a node that is the
// child of two nodes (which glTF forbids) was instantiated once per path: 40 such levels took
// 17 GB in 30 s.
TEST(Robustness, GltfThatWouldSinkAssimpIsRefused) {
    json one = {{{"mesh", 0}}};
    EXPECT_EQ(errorOf(meshScene(gltfWithNodes("one.gltf", one))), "");

    std::string nested = errorOf(meshScene(gltfWithNodes("nested.gltf", one, std::string(1000000, '[') + std::string(1000000, ']'))));
    EXPECT_TRUE(contains(nested, "nested.gltf: not a readable mesh: JSON nested deeper than")) << nested;

    json chain = json::array();
    for (int i = 0; i < 30000; ++i) chain.push_back({{"mesh", 0}, {"children", {i + 1}}});
    chain.push_back({{"mesh", 0}});
    std::string deep = errorOf(meshScene(gltfWithNodes("chain.gltf", chain)));
    EXPECT_TRUE(contains(deep, "chain.gltf: not a readable mesh: nodes nested deeper than")) << deep;

    json lattice = json::array();
    for (int level = 0; level < 40; ++level) {
        lattice.push_back({{"mesh", 0}, {"children", {2 * level + 2, 2 * level + 3}}});
        lattice.push_back({{"children", {2 * level + 2, 2 * level + 3}}});
    }
    lattice.push_back({{"mesh", 0}});
    lattice.push_back({{"mesh", 0}});
    std::string shared = errorOf(meshScene(gltfWithNodes("lattice.gltf", lattice)));
    EXPECT_TRUE(contains(shared, "lattice.gltf: not a readable mesh: node 2 is a child of nodes 0 and 1")) << shared;

    // The same JSON in a binary glTF's first chunk.
    std::string text = contents(gltfWithNodes("nested-for-glb.gltf", one, std::string(1000000, '[') + std::string(1000000, ']')));
    while (text.size() % 4) text += ' ';
    auto word = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
    std::string glb = "glTF" + word(2) + word(uint32_t(20 + text.size())) + word(uint32_t(text.size())) + "JSON" + text;
    std::string binary = errorOf(meshScene(writeFile("nested.glb", glb)));
    EXPECT_TRUE(contains(binary, "nested.glb: not a readable mesh: JSON nested deeper than")) << binary;
}

// Texels (each within 1e30) times the scale were not bounded: a 1e30 texel at the pole, whose
// share of the power is small, under a scale of 1e9 passed the power check, overflowed float
// in the kernels and came out as FLT_MAX pixels looking up at it.
TEST(Robustness, EnvironmentScaleTimesItsBrightestTexelStaysWithinFloat) {
    std::string path = (directory() / "pole.exr").string();
    std::vector<float> pixels(2000 * 3, 0.0f);
    pixels[0] = pixels[1] = pixels[2] = 1e30f;
    auto out = OIIO::ImageOutput::create(path);
    OIIO::ImageSpec spec(1, 2000, 3, OIIO::TypeDesc::FLOAT);
    ASSERT_TRUE(out->open(path, spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()));
    out->close();
    json scene = meshScene(gltfWithNodes("one-for-sky.gltf", {{{"mesh", 0}}}));
    scene["lights"] = {{{"type", "environment"}, {"file", path}, {"scale", 1e9}}};
    std::string error = errorOf(scene);
    EXPECT_TRUE(contains(error, "lights[0].scale: expected a scale of at most 1 for this image (its brightest texel, 1e+30, times it")) << error;
    scene["lights"][0]["scale"] = 1;
    EXPECT_EQ(errorOf(scene), "");
}

// <twosided> recursed into its nested BSDF with no bound: 200 000 of them nested (or one that
// refers to itself through <ref>) overflowed the stack.
TEST(Robustness, MitsubaTwosidedInsideTwosidedIsRefused) {
    std::string nested = "<bsdf type=\"twosided\" id=\"outer\">";
    for (int i = 0; i < 200000; ++i) nested += "<bsdf type=\"twosided\">";
    nested += "<bsdf type=\"diffuse\"/>";
    for (int i = 0; i < 200001; ++i) nested += "</bsdf>";
    std::string refused = refusal(nested + "<shape type=\"sphere\"><ref id=\"outer\"/></shape>");
    EXPECT_TRUE(contains(refused, "<bsdf type=\"twosided\">: a <twosided> inside a <twosided>; expected a one-sided BSDF")) << refused;
    std::string itself = refusal("<bsdf type=\"twosided\" id=\"loop\"><ref id=\"loop\"/></bsdf><shape type=\"sphere\"><ref id=\"loop\"/></shape>");
    EXPECT_TRUE(contains(itself, "a <twosided> inside a <twosided>")) << itself;
}

// `ppmcl convert` to XML wrote a plastic as a dielectric (glass of ior 1.5), dropped an image
// albedo (Mitsuba's default 0.5 instead) and a sun's angular diameter, without a word.
TEST(Robustness, ConvertToXmlKeepsPlasticImageAlbedosAndRefusesASunDisc) {
    json scene = meshScene(gltfWithNodes("one-for-convert.gltf", {{{"mesh", 0}}}));
    std::string image = textureImage();
    scene["materials"] = {{"coat", {{"type", "plastic"}, {"albedo", {0.1, 0.2, 0.3}}, {"ior", 1.7}}},
                          {"grey", {{"type", "diffuse"}, {"albedo", {{"texture", image}}}}}};
    scene["shapes"][0]["material"] = "coat";
    scene["shapes"].push_back({{"type", "sphere"}, {"center", {0, 1, 0}}, {"radius", 1}, {"material", "grey"}});
    std::string input = (directory() / "convert.json").string(), output = (directory() / "converted.xml").string();
    // Through text, as `ppmcl convert` reads it (numbers as the parser types them).
    std::ofstream(output) << mitsuba::writeMitsubaXml(json::parse(scene.dump()), input, output, {});
    json back = mitsuba::translateMitsubaXml(output, {});
    EXPECT_EQ(back["materials"]["coat"]["type"], "plastic") << back["materials"];
    EXPECT_EQ(back["materials"]["coat"]["albedo"], json({0.1, 0.2, 0.3})) << back["materials"];
    EXPECT_NEAR(back["materials"]["coat"]["ior"].get<double>(), 1.7, 1e-12) << back["materials"];
    ASSERT_TRUE(back["materials"]["grey"]["albedo"].is_object()) << back["materials"];
    EXPECT_EQ(back["materials"]["grey"]["albedo"]["texture"], image) << back["materials"];

    scene["lights"] = {{{"type", "directional"}, {"direction", {0, -1, 0}}, {"irradiance", {1, 1, 1}}, {"angular_diameter", 0.53}}};
    try {
        mitsuba::writeMitsubaXml(json::parse(scene.dump()), input, output, {});
        ADD_FAILURE() << "a sun disc written as parallel light";
    } catch (const SceneError& e) {
        EXPECT_TRUE(contains(e.what(), "convert.json: lights[0].angular_diameter: ")) << e.what();
    }
}

// A PNG whose header claims 30000 x 30000 texels but holds one row: read whole, the loader took
// 10 GB before finding the rest missing. Under a 3 GB address-space limit it must still refuse
// it as an unreadable image (read row by row, it needs a few rows' memory).
TEST(Robustness, TruncatedHugePngIsRefusedWithoutReadingItWhole) {
    auto chunk = [](const std::string& type, const std::string& data) {
        auto big = [](uint32_t v) { return std::string{char(v >> 24), char(v >> 16), char(v >> 8), char(v)}; };
        std::string typed = type + data;
        return big(uint32_t(data.size())) + typed + big(uint32_t(crc32(0, reinterpret_cast<const Bytef*>(typed.data()), uInt(typed.size()))));
    };
    std::string header = {0, 0, 0x75, 0x30, 0, 0, 0x75, 0x30, 8, 2, 0, 0, 0}; // 30000 x 30000, 8-bit RGB
    std::string row(1 + 3 * 30000, char(0x80));
    row[0] = 0;
    std::vector<Bytef> packed(compressBound(uLong(row.size())));
    uLongf packedSize = uLongf(packed.size());
    ASSERT_EQ(compress(packed.data(), &packedSize, reinterpret_cast<const Bytef*>(row.data()), uLong(row.size())), Z_OK);
    std::string png = std::string("\x89PNG\r\n\x1a\n", 8) + chunk("IHDR", header) +
                      chunk("IDAT", std::string(reinterpret_cast<const char*>(packed.data()), packedSize)) + chunk("IEND", "");
    json scene = meshScene(gltfWithNodes("one-for-bomb.gltf", {{{"mesh", 0}}}), {{"texture", writeFile("bomb.png", png)}});
    scene["shapes"][0] = {{"type", "sphere"}, {"center", {0, 0, 0}}, {"radius", 1}, {"material", "grey"}};
    rlimit before{};
    getrlimit(RLIMIT_AS, &before);
    rlimit limited = before;
    limited.rlim_cur = rlim_t(3) << 30;
    setrlimit(RLIMIT_AS, &limited);
    std::string error;
    try {
        error = errorOf(scene);
    } catch (const std::bad_alloc&) {
        error = "out of memory";
    }
    setrlimit(RLIMIT_AS, &before);
    EXPECT_TRUE(contains(error, "bomb.png: ")) << error;
    EXPECT_TRUE(contains(error, "materials.grey.albedo.texture: expected a readable image file")) << error;
}
