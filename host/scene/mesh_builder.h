// Triangles of a mesh file into the scene, whichever reader parsed the file (OBJ by
// tinyobjloader, PLY and glTF by assimp): placed by one affine matrix (in double), vertex
// normals moved by its inverse transpose and kept where all three of a face's are usable,
// zero-area triangles left out.
#pragma once
#include <functional>
#include <glm/glm.hpp>
#include <string>

#include "scene/scene.h"

namespace ppmcl {

class MeshBuilder {
public:
    // fail throws the loader's SceneError naming the mesh field and file. Triangles go to
    // target (scene.primitives, or an instanced mesh's), texture coordinates to the scene's.
    MeshBuilder(Scene& scene, std::vector<Primitive>& target, int material, const glm::dmat4& toWorld, bool smoothShading,
                bool keepUvs, std::function<void(const std::string&)> fail);

    // One face in the file's coordinates; normals is null or 3 normals (any length; zero or
    // non-finite ones leave the face flat); uvs null or its vertices' texture coordinates,
    // kept where the builder was asked for them (a textured material).
    void add(const glm::dvec3 positions[3], const glm::dvec3* normals, const glm::dvec2* uvs);

    // v read downward (1 - v), for files whose v = 0 is an image's top row.
    void flipTextureV(bool flip) { flipV_ = flip; }

    // Whether the builder keeps texture coordinates, and whether every face had them.
    bool keepsUvs() const { return keepUvs_; }
    bool everyFaceHadUvs() const { return facesWithoutUvs_ == 0; }

    // Refuses a mesh that gave no triangle.
    void finish() const;

private:
    Scene& scene_;
    std::vector<Primitive>& target_;
    int material_;
    glm::dmat4 toWorld_;
    glm::dmat3 normalMatrix_;
    bool smoothShading_, keepUvs_, flipV_ = false;
    size_t facesWithoutUvs_ = 0;
    std::function<void(const std::string&)> fail_;
    size_t added_ = 0, degenerate_ = 0;
};

// PLY (ASCII or binary) and glTF (.gltf, .glb) through assimp: every mesh of the file, with
// its nodes' transforms, triangulated.
void loadAssimpMesh(const std::string& file, MeshBuilder& builder, const std::function<void(const std::string&)>& fail);

} // namespace ppmcl
