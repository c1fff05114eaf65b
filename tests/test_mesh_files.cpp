// Mesh files other than OBJ, through assimp: the same tetrahedron as ASCII PLY, binary PLY and
// glTF loads into the same triangles (positions exact, normals where the file gives them), and
// bad files are refused naming the field and the file.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "scene/scene_loader.h"
#include "scratch_files.h"

using namespace ppmcl;
using namespace ppmcl::testing;
using nlohmann::json;

namespace {

const float kVertices[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
const int kFaces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};

std::filesystem::path directory() {
    static std::filesystem::path d = freshDirectory("mesh-files");
    return d;
}

std::string writeObj() {
    std::filesystem::path file = directory() / "tetrahedron.obj";
    std::ofstream out(file);
    for (const auto& v : kVertices) out << "v " << v[0] << " " << v[1] << " " << v[2] << "\n";
    for (const auto& f : kFaces) out << "f " << f[0] + 1 << " " << f[1] + 1 << " " << f[2] + 1 << "\n";
    return file.string();
}

std::string writeAsciiPly(bool withNormals) {
    std::filesystem::path file = directory() / (withNormals ? "normals.ply" : "ascii.ply");
    std::ofstream out(file);
    out << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n";
    if (withNormals) out << "property float nx\nproperty float ny\nproperty float nz\n";
    out << "element face 4\nproperty list uchar int vertex_indices\nend_header\n";
    for (const auto& v : kVertices) {
        out << v[0] << " " << v[1] << " " << v[2];
        // Normals pointing away from the tetrahedron's centre.
        if (withNormals) out << " " << v[0] - 0.25 << " " << v[1] - 0.25 << " " << v[2] - 0.25;
        out << "\n";
    }
    for (const auto& f : kFaces) out << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
    return file.string();
}

std::string writeBinaryPly() {
    std::filesystem::path file = directory() / "binary.ply";
    std::ofstream out(file, std::ios::binary);
    out << "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
           "element face 4\nproperty list uchar int vertex_indices\nend_header\n";
    for (const auto& v : kVertices) out.write(reinterpret_cast<const char*>(v), 12);
    for (const auto& f : kFaces) {
        uint8_t three = 3;
        out.write(reinterpret_cast<const char*>(&three), 1);
        out.write(reinterpret_cast<const char*>(f), 12);
    }
    return file.string();
}

std::string base64(const std::vector<uint8_t>& bytes) {
    const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string text;
    for (size_t i = 0; i < bytes.size(); i += 3) {
        uint32_t chunk = uint32_t(bytes[i]) << 16 | (i + 1 < bytes.size() ? uint32_t(bytes[i + 1]) << 8 : 0) |
                         (i + 2 < bytes.size() ? bytes[i + 2] : 0);
        for (int k = 0; k < 4; ++k) text += i * 8 + size_t(k) * 6 < bytes.size() * 8 ? table[(chunk >> (18 - 6 * k)) & 63] : '=';
    }
    return text;
}

// glTF 2.0 with its buffer inline: the positions, then 16-bit indices; a node moves it by +2 in x.
std::string writeGltf() {
    std::vector<uint8_t> bytes(48 + 24);
    std::memcpy(bytes.data(), kVertices, 48);
    for (int f = 0; f < 4; ++f)
        for (int k = 0; k < 3; ++k) {
            uint16_t index = uint16_t(kFaces[f][k]);
            std::memcpy(bytes.data() + 48 + 2 * (3 * f + k), &index, 2);
        }
    json gltf = {
        {"asset", {{"version", "2.0"}}},
        {"scene", 0},
        {"scenes", {{{"nodes", {0}}}}},
        {"nodes", {{{"mesh", 0}, {"translation", {2, 0, 0}}}}},
        {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}, {"mode", 4}}}}}}},
        {"buffers", {{{"byteLength", bytes.size()}, {"uri", "data:application/octet-stream;base64," + base64(bytes)}}}},
        {"bufferViews", {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 48}}, {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 24}}}},
        {"accessors",
         {{{"bufferView", 0}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}, {"min", {0, 0, 0}}, {"max", {1, 1, 1}}},
          {{"bufferView", 1}, {"componentType", 5123}, {"count", 12}, {"type", "SCALAR"}}}}};
    std::filesystem::path file = directory() / "tetrahedron.gltf";
    std::ofstream(file) << gltf.dump();
    return file.string();
}

Scene sceneWithMesh(const std::string& file) {
    json scene = {{"camera", {{"eye", {3, 2, 4}}, {"look_at", {0, 0, 0}}, {"fov_y", 40}}},
                  {"materials", {{"grey", {{"type", "diffuse"}, {"albedo", {0.5, 0.5, 0.5}}}}}},
                  {"shapes", {{{"type", "mesh"}, {"file", file}, {"material", "grey"}}}},
                  {"lights", {{{"type", "point"}, {"position", {2, 3, 2}}, {"intensity", {1, 1, 1}}}}}};
    return parseScene(scene.dump(), (directory() / "mesh.json").string());
}

std::string errorOf(const std::string& file) {
    try {
        sceneWithMesh(file);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

// The triangles as sets of vertices (a reader may start a face at another vertex).
std::vector<std::vector<float>> corners(const Scene& scene, float shiftX = 0) {
    std::vector<std::vector<float>> faces;
    for (const Primitive& p : scene.primitives) {
        float a[3] = {p.a.x - shiftX, p.a.y, p.a.z};
        std::vector<std::vector<float>> v = {{a[0], a[1], a[2]},
                                             {a[0] + p.edge1.x, a[1] + p.edge1.y, a[2] + p.edge1.z},
                                             {a[0] + p.edge2.x, a[1] + p.edge2.y, a[2] + p.edge2.z}};
        std::sort(v.begin(), v.end());
        std::vector<float> flat;
        for (const auto& c : v) flat.insert(flat.end(), c.begin(), c.end());
        faces.push_back(flat);
    }
    std::sort(faces.begin(), faces.end());
    return faces;
}

} // namespace

TEST(MeshFiles, PlyAndGltfGiveTheObjsTriangles) {
    Scene obj = sceneWithMesh(writeObj());
    ASSERT_EQ(obj.primitives.size(), 4u);
    for (const std::string& file : {writeAsciiPly(false), writeBinaryPly()}) {
        Scene ply = sceneWithMesh(file);
        EXPECT_EQ(corners(ply), corners(obj)) << file;
        for (const Primitive& p : ply.primitives) EXPECT_EQ(p.attributes & PRIMITIVE_SMOOTH, 0) << file << ": no normals, flat";
    }
    Scene gltf = sceneWithMesh(writeGltf());
    EXPECT_EQ(corners(gltf, 2), corners(obj)) << "the node's translation places the mesh";
    // The windings (the emitting side of a mesh light) are the file's.
    auto normalOf = [](const Primitive& p) {
        return glm::normalize(glm::cross(glm::vec3(p.edge1.x, p.edge1.y, p.edge1.z), glm::vec3(p.edge2.x, p.edge2.y, p.edge2.z)));
    };
    for (const Scene* scene : {&obj, &gltf})
        for (const Primitive& p : scene->primitives) {
            glm::vec3 centre = glm::vec3(p.a.x, p.a.y, p.a.z) + (glm::vec3(p.edge1.x, p.edge1.y, p.edge1.z) + glm::vec3(p.edge2.x, p.edge2.y, p.edge2.z)) / 3.0f;
            glm::vec3 inside = glm::vec3(scene == &gltf ? 2.25f : 0.25f, 0.25f, 0.25f);
            EXPECT_GT(glm::dot(normalOf(p), centre - inside), 0) << "faces wound to point outward";
        }
}

TEST(MeshFiles, PlyNormalsShadeSmooth) {
    Scene ply = sceneWithMesh(writeAsciiPly(true));
    ASSERT_EQ(ply.primitives.size(), 4u);
    for (const Primitive& p : ply.primitives) EXPECT_EQ(p.attributes & PRIMITIVE_SMOOTH, PRIMITIVE_SMOOTH);
}

TEST(MeshFiles, BadFilesAreRefusedNamingTheFile) {
    std::filesystem::path garbage = directory() / "garbage.ply";
    std::ofstream(garbage) << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1 2\n";
    std::string error = errorOf(garbage.string());
    EXPECT_NE(error.find("shapes[0].file: " + garbage.string() + ": not a readable mesh"), std::string::npos) << error;

    std::filesystem::path nan = directory() / "nan.ply";
    std::ofstream(nan) << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                          "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\nnan 1 0\n0 1 0\n3 0 1 2\n";
    error = errorOf(nan.string());
    EXPECT_NE(error.find("expected finite coordinates"), std::string::npos) << error;

    std::filesystem::path missing = directory() / "missing.ply";
    error = errorOf(missing.string());
    EXPECT_NE(error.find("no such file"), std::string::npos) << error;

    std::filesystem::path stl = directory() / "model.stl";
    std::ofstream(stl) << "solid x\nendsolid x\n";
    error = errorOf(stl.string());
    EXPECT_NE(error.find("expected a mesh file ending in .obj, .ply, .gltf or .glb"), std::string::npos) << error;
}
