// PLY and glTF meshes through assimp (Debian's libassimp-dev). Only geometry is taken: the
// scene file gives materials, and a glTF's cameras and lights are not read.
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "scene/mesh_builder.h"

namespace ppmcl {
namespace {

using Fail = std::function<void(const std::string&)>;

std::string fileText(const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// assimp's ASCII PLY reader reserves and loops over the element counts its header gives,
// however short the file (1e9 vertices in 200 bytes: 12 GB, and no end). Each element needs at
// least its properties' bytes (binary; a list at least its count) or a digit and a separator per
// property (ASCII), so counts the rest of the file cannot hold are refused here first.
void checkPlyCounts(const std::string& file, const Fail& fail) {
    std::ifstream in(file, std::ios::binary);
    std::string line;
    bool ascii = false;
    struct Element {
        std::string name;
        double count = 0, bytes = 0;
    };
    std::vector<Element> elements;
    while (std::getline(in, line)) {
        std::istringstream words(line);
        std::string keyword, type;
        words >> keyword;
        if (keyword == "format") {
            words >> type;
            ascii = type == "ascii";
        } else if (keyword == "element") {
            Element element;
            if (!(words >> element.name >> element.count)) return; // assimp says what is wrong
            elements.push_back(element);
        } else if (keyword == "property" && !elements.empty() && words >> type) {
            if (type == "list") words >> type; // the count's type: a list holds at least its count
            int size = type.find("char") != std::string::npos || type.find("8") != std::string::npos ? 1
                       : type.find("short") != std::string::npos || type.find("16") != std::string::npos ? 2
                       : type == "double" || type.find("64") != std::string::npos ? 8 : 4;
            elements.back().bytes += ascii ? 2 : size;
        } else if (keyword == "end_header") {
            break;
        }
    }
    if (!in) return;
    double left = double(std::filesystem::file_size(file)) - double(in.tellg()), needed = ascii ? -1 : 0;
    for (const Element& element : elements) {
        needed += element.count * element.bytes;
        if (needed > left) {
            std::ostringstream why;
            why.precision(15);
            why << "element \"" << element.name << "\": " << element.count << " of them need at least " << needed
                << " bytes (with the elements before it), but the file has " << left << " after its header (a damaged or truncated file)";
            fail(why.str());
        }
    }
}

// assimp's glTF reader recurses into nested JSON values and down the node hierarchy: a file of
// 1e6 nested arrays, or a chain of 30 000 nodes, overflowed the stack; and a node that is the
// child of two nodes (glTF forbids it: the hierarchy is disjoint trees) is instantiated once
// per path, 2^40 times for 40 such levels. Real files nest a dozen levels; these are refused here.
constexpr int kMaxGltfNesting = 256, kMaxGltfNodeDepth = 1000;

void checkGltfStructure(const std::string& file, bool binary, const Fail& fail) {
    std::string text = fileText(file);
    if (binary) {
        // A header (magic, version, length), then the JSON chunk's length and type.
        uint32_t length = 0;
        if (text.size() < 20 || text.compare(16, 4, "JSON") != 0) return; // assimp says what is wrong
        std::memcpy(&length, text.data() + 12, 4);
        text = text.substr(20, length);
    }
    int depth = 0;
    bool inString = false;
    for (size_t i = 0; i < text.size(); ++i) {
        char c = text[i];
        if (inString) {
            if (c == '\\') ++i;
            else if (c == '"') inString = false;
        } else if (c == '"') {
            inString = true;
        } else if ((c == '[' || c == '{') && ++depth > kMaxGltfNesting) {
            fail("JSON nested deeper than " + std::to_string(kMaxGltfNesting) + " levels; expected a glTF file");
        } else if (c == ']' || c == '}') {
            --depth;
        }
    }
    nlohmann::json gltf = nlohmann::json::parse(text, nullptr, false);
    if (!gltf.is_object() || !gltf.contains("nodes") || !gltf["nodes"].is_array()) return;
    const nlohmann::json& nodes = gltf["nodes"];
    std::vector<long long> parent(nodes.size(), -1);
    for (size_t i = 0; i < nodes.size(); ++i) {
        if (!nodes[i].is_object() || !nodes[i].contains("children") || !nodes[i]["children"].is_array()) continue;
        for (const nlohmann::json& child : nodes[i]["children"]) {
            if (!child.is_number_unsigned() || child.get<size_t>() >= nodes.size()) continue; // assimp says what is wrong
            long long& its = parent[child.get<size_t>()];
            if (its >= 0)
                fail("node " + std::to_string(child.get<size_t>()) + " is a child of nodes " + std::to_string(its) + " and " +
                     std::to_string(i) + "; expected each node to have at most one parent (glTF's disjoint trees)");
            its = (long long)i;
        }
    }
    // Each node's depth, walking up to a node whose depth is known; a cycle (assimp names it)
    // ends the walk at the bound.
    std::vector<int> depths(nodes.size(), -1);
    for (size_t i = 0; i < nodes.size(); ++i) {
        std::vector<size_t> path;
        long long node = (long long)i;
        while (node >= 0 && depths[size_t(node)] < 0 && int(path.size()) <= kMaxGltfNodeDepth) {
            path.push_back(size_t(node));
            node = parent[size_t(node)];
        }
        int above = node >= 0 && depths[size_t(node)] >= 0 ? depths[size_t(node)] : 0;
        if (above + int(path.size()) > kMaxGltfNodeDepth)
            fail("nodes nested deeper than " + std::to_string(kMaxGltfNodeDepth) + " levels (or in a cycle); expected a glTF file");
        for (size_t k = path.size(); k-- > 0;) depths[path[k]] = ++above;
    }
}

} // namespace

void loadAssimpMesh(const std::string& file, MeshBuilder& builder, const Fail& fail) {
    std::string extension = std::filesystem::path(file).extension().string();
    for (char& c : extension) c = char(std::tolower((unsigned char)c));
    Fail unreadable = [&](const std::string& why) { fail("not a readable mesh: " + why); };
    if (extension == ".ply") checkPlyCounts(file, unreadable);
    else checkGltfStructure(file, extension == ".glb", unreadable);
    Assimp::Importer importer;
    // Nothing that would change the geometry is asked for (no generated normals, no welding):
    // a file without normals is flat-shaded, as an OBJ without "vn" is.
    importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
    const aiScene* scene = importer.ReadFile(file, aiProcess_Triangulate | aiProcess_PreTransformVertices |
                                                       aiProcess_SortByPType | aiProcess_ValidateDataStructure);
    if (scene == nullptr) fail(std::string("not a readable mesh: ") + importer.GetErrorString());
    for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
        const aiMesh* mesh = scene->mMeshes[m];
        if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
        for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
            const aiVector3D& v = mesh->mVertices[i];
            if (!(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z)))
                fail("vertex " + std::to_string(i) + " of mesh " + std::to_string(m) + ": expected finite coordinates");
        }
        for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
            const aiFace& face = mesh->mFaces[f];
            if (face.mNumIndices != 3) continue; // points and lines: nothing to hit
            glm::dvec3 positions[3], normals[3];
            glm::dvec2 uvs[3];
            const aiVector3D* texcoords = mesh->mTextureCoords[0];
            for (int k = 0; k < 3; ++k) {
                unsigned index = face.mIndices[k];
                if (index >= mesh->mNumVertices) fail("face " + std::to_string(f) + " refers to a missing vertex");
                const aiVector3D& v = mesh->mVertices[index];
                positions[k] = glm::dvec3(v.x, v.y, v.z);
                if (mesh->mNormals) normals[k] = glm::dvec3(mesh->mNormals[index].x, mesh->mNormals[index].y, mesh->mNormals[index].z);
                if (texcoords) uvs[k] = glm::dvec2(texcoords[index].x, texcoords[index].y);
            }
            builder.add(positions, mesh->mNormals ? normals : nullptr, texcoords ? uvs : nullptr);
        }
    }
}

} // namespace ppmcl
