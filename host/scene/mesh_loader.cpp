// Mesh files: OBJ through tinyobjloader (checked strictly first), PLY and glTF through assimp
// (assimp_mesh_loader.cpp), their faces into the scene through one MeshBuilder.
#include <tiny_obj_loader.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>

#include "scene/mesh_builder.h"
#include "scene/scene_loader.h"
#include "scene/transform.h"
#include "kernels/shared/geometry.h"

namespace ppmcl {
namespace {

// tinyobjloader reads "nan", "inf" and "0x10" as 0 and wraps a face index past 2^63 into the
// last vertex, without a word. So the lines it uses (v, vt and f) are checked here first, strictly:
// every vertex and texture coordinate a finite decimal number, every face index (vertex, and
// texture coordinate and normal where given: v/vt/vn) an integer naming one defined above it
// (negative: counted back from the last one). Returns the text tinyobjloader
// then parses: without a byte-order mark, comments or CR line ends, so that what this check
// read and what it reads are the same lines.
std::string checkObjNumbers(const std::string& file, const std::function<void(const std::string&)>& fail) {
    std::ifstream in(file, std::ios::binary);
    if (!in) fail("cannot open the file");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
    // CRLF and lone CR line ends as LF, so line numbers are those an editor shows.
    std::string lineFeeds;
    for (size_t i = 0; i < text.size(); ++i) {
        if (text[i] != '\r') lineFeeds += text[i];
        else if (i + 1 >= text.size() || text[i + 1] != '\n') lineFeeds += '\n';
    }
    text.swap(lineFeeds);
    std::istringstream lines(text);
    std::string cleaned, line, token;
    long long vertices = 0, texcoords = 0, normals = 0;
    for (long long number = 1; std::getline(lines, line); ++number) {
        line = line.substr(0, line.find('#'));
        cleaned += line + "\n";
        std::istringstream words(line);
        std::string keyword;
        words >> keyword;
        if (keyword == "vn") ++normals;
        if (keyword != "v" && keyword != "vt" && keyword != "f") continue;
        auto where = [&](const std::string& what) { fail("line " + std::to_string(number) + ": " + what); };
        int count = 0;
        while (words >> token) {
            ++count;
            if (keyword == "v" || keyword == "vt") {
                double x = 0;
                const char* begin = token.data() + (token[0] == '+' ? 1 : 0);
                auto [end, error] = std::from_chars(begin, token.data() + token.size(), x);
                if (error != std::errc() || end != token.data() + token.size() || !std::isfinite(x))
                    where((keyword == "v" ? "vertex coordinate \"" : "texture coordinate \"") + token +
                          "\": expected a finite decimal number");
                continue;
            }
            const char* const kinds[3] = {"vertex", "texture coordinate", "normal"};
            const long long defined[3] = {vertices, texcoords, normals};
            size_t start = 0;
            for (int part = 0; part < 3 && start <= token.size(); ++part) {
                size_t slash = std::min(token.find('/', start), token.size());
                std::string index = token.substr(start, slash - start);
                start = slash + 1;
                if (part > 0 && index.empty()) continue; // "1//3": no texture coordinate
                long long i = 0, available = defined[part];
                auto [end, error] = std::from_chars(index.data(), index.data() + index.size(), i);
                if (error != std::errc() || end != index.data() + index.size() || i == 0 || i > available || i < -available)
                    where("face index \"" + index + "\"" + (part > 0 ? " (in \"" + token + "\")" : "") + ": expected a " +
                          kinds[part] + " number in 1.." + std::to_string(available) + " (or -1..-" + std::to_string(available) + ")");
            }
        }
        if (keyword == "v") {
            if (count < 3) where("a vertex needs 3 coordinates");
            ++vertices;
        }
        if (keyword == "f" && count < 3) where("a face needs at least 3 vertices");
        if (keyword == "vt") {
            if (count < 2) where("a texture coordinate needs u and v");
            ++texcoords;
        }
    }
    return cleaned;
}

// OBJ through tinyobjloader, after checkObjNumbers.
void loadObjMesh(const std::string& file, MeshBuilder& builder, const std::function<void(const std::string&)>& fail) {
    std::string text = checkObjNumbers(file, fail);
    tinyobj::ObjReaderConfig config;
    config.triangulate = true;
    config.mtl_search_path = ""; // materials come from the scene file, not from .mtl files
    tinyobj::ObjReader reader;
    if (!reader.ParseFromString(text, "", config)) fail("not a valid OBJ file: " + reader.Error());
    const auto& positions = reader.GetAttrib().vertices;
    const auto& normals = reader.GetAttrib().normals;
    const auto& texcoords = reader.GetAttrib().texcoords;
    for (const auto& shape : reader.GetShapes()) {
        const auto& indices = shape.mesh.indices;
        for (size_t f = 0; f + 2 < indices.size(); f += 3) {
            glm::dvec3 v[3], n[3];
            glm::dvec2 uv[3];
            bool hasNormals = true, hasUvs = true;
            for (int k = 0; k < 3; ++k) {
                int index = indices[f + k].vertex_index;
                // In size_t: 3 * index overflows int for indices past 715 million (found by the fuzzer).
                size_t first = 3 * size_t(index);
                if (index < 0 || first + 2 >= positions.size()) fail("a face refers to a missing vertex");
                v[k] = glm::dvec3(positions[first], positions[first + 1], positions[first + 2]);
                int normalIndex = indices[f + k].normal_index;
                size_t firstNormal = 3 * size_t(normalIndex);
                if (normalIndex < 0 || firstNormal + 2 >= normals.size()) hasNormals = false;
                else n[k] = glm::dvec3(normals[firstNormal], normals[firstNormal + 1], normals[firstNormal + 2]);
                int uvIndex = indices[f + k].texcoord_index;
                size_t firstUv = 2 * size_t(uvIndex);
                if (uvIndex < 0 || firstUv + 1 >= texcoords.size()) hasUvs = false;
                else uv[k] = glm::dvec2(texcoords[firstUv], texcoords[firstUv + 1]);
            }
            builder.add(v, hasNormals ? n : nullptr, hasUvs ? uv : nullptr);
        }
    }
}

} // namespace

MeshBuilder::MeshBuilder(Scene& scene, std::vector<Primitive>& target, int material, const glm::dmat4& toWorld, bool smoothShading,
                         bool keepUvs, std::function<void(const std::string&)> fail)
    : scene_(scene), target_(target), material_(material), toWorld_(toWorld),
      // Normals are directions: they move by the inverse transpose of the placement.
      normalMatrix_(glm::transpose(glm::inverse(glm::dmat3(toWorld)))), smoothShading_(smoothShading), keepUvs_(keepUvs), fail_(std::move(fail)) {}

void MeshBuilder::add(const glm::dvec3 positions[3], const glm::dvec3* normals, const glm::dvec2* uvs) {
    glm::vec3 v[3];
    glm::dvec3 n[3];
    bool smooth = smoothShading_ && normals != nullptr;
    for (int k = 0; k < 3; ++k) {
        v[k] = scene_file::roundToFloat(scene_file::transformPoint(toWorld_, positions[k]));
        if (!(std::fmax(std::fabs(v[k].x), std::fmax(std::fabs(v[k].y), std::fabs(v[k].z))) <= kMaxCoordinate))
            fail_("a vertex lies beyond +-1e15 after scale, translate and transform (squared distances would overflow float)");
        // A vertex without a usable normal (zero, not finite) leaves its face flat.
        if (!smooth) continue;
        n[k] = normalMatrix_ * normals[k];
        double length = glm::length(n[k]);
        if (!(length > 0 && std::isfinite(length))) smooth = false;
        else n[k] /= length;
    }
    glm::vec3 e1 = v[1] - v[0], e2 = v[2] - v[0];
    // Zero-area triangles can never be hit and have no normal: leave them out.
    if (!(glm::length(glm::cross(e1, e2)) > 0)) {
        ++degenerate_;
        return;
    }
    Primitive p{};
    p.type = PRIMITIVE_TRIANGLE;
    p.material = material_;
    p.a = float4{v[0].x, v[0].y, v[0].z, 0};
    p.edge1 = float4{e1.x, e1.y, e1.z, 0};
    p.edge2 = float4{e2.x, e2.y, e2.z, 0};
    if (smooth) {
        p.attributes |= PRIMITIVE_SMOOTH;
        p.a.w = as_float(encodeOctahedral(MAKE_FLOAT3(n[0].x, n[0].y, n[0].z)));
        p.edge1.w = as_float(encodeOctahedral(MAKE_FLOAT3(n[1].x, n[1].y, n[1].z)));
        p.edge2.w = as_float(encodeOctahedral(MAKE_FLOAT3(n[2].x, n[2].y, n[2].z)));
    }
    if (keepUvs_ && uvs == nullptr) ++facesWithoutUvs_;
    if (keepUvs_ && uvs != nullptr) {
        for (int k = 0; k < 3; ++k)
            if (!(std::isfinite(uvs[k].x) && std::isfinite(uvs[k].y) && std::fabs(uvs[k].x) <= 1e6 && std::fabs(uvs[k].y) <= 1e6))
                fail_("a texture coordinate that is not a finite number within +-1e6");
        p.attributes |= int(scene_.triangleUvs.size() + 1) << PRIMITIVE_UV_SHIFT;
        double v[3];
        for (int k = 0; k < 3; ++k) v[k] = flipV_ ? 1 - uvs[k].y : uvs[k].y;
        scene_.triangleUvs.push_back({float4{float(uvs[0].x), float(v[0]), float(uvs[1].x), float(v[1])},
                                      float4{float(uvs[2].x), float(v[2]), 0, 0}});
    }
    target_.push_back(p);
    ++added_;
}

void MeshBuilder::finish() const {
    if (added_ == 0) fail_(degenerate_ ? "every triangle is degenerate" : "no triangles; expected a mesh with faces");
}

void loadMesh(Scene& scene, std::vector<Primitive>& target, const std::string& file, const std::string& meshField, int material,
              const glm::dmat4& toWorld, bool smoothShading, bool flipTextureV) {
    bool textured = scene.materials[size_t(material)].texture != TEXTURE_NONE;
    auto fail = [&](const std::string& why) {
        throw SceneError(scene.path + ": " + meshField + ".file: " + file + ": " + why);
    };
    std::string extension = std::filesystem::path(file).extension().string();
    for (char& c : extension) c = char(std::tolower((unsigned char)c));
    bool obj = extension == ".obj", assimp = extension == ".ply" || extension == ".gltf" || extension == ".glb";
    if (!obj && !assimp) fail("expected a mesh file ending in .obj, .ply, .gltf or .glb");
    if (!std::filesystem::is_regular_file(file)) fail("no such file; expected a mesh");
    MeshBuilder builder(scene, target, material, toWorld, smoothShading, textured, fail);
    builder.flipTextureV(flipTextureV);
    if (obj) loadObjMesh(file, builder, fail);
    else loadAssimpMesh(file, builder, fail);
    builder.finish();
    if (!builder.everyFaceHadUvs())
        fail("a face without texture coordinates, under a textured material (every face needs them: OBJ vt, PLY u v, "
             "glTF TEXCOORD_0)");
}

} // namespace ppmcl
