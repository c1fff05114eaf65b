// PLY and glTF meshes through assimp (Debian's libassimp-dev). Only geometry is taken: the
// scene file gives materials, and a glTF's cameras and lights are not read.
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cmath>

#include "scene/mesh_builder.h"

namespace ppmcl {

void loadAssimpMesh(const std::string& file, MeshBuilder& builder, const std::function<void(const std::string&)>& fail) {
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
