// Scene files (JSON, docs/scene-format.md): parsed and checked field by field before any work.
#pragma once
#include <string>

#include "scene/scene.h"

namespace ppmcl {

// Throws SceneError "FILE: FIELD: expected ..., got ..." for anything malformed or unphysical.
Scene loadScene(const std::string& path);
Scene parseScene(const std::string& text, const std::string& path);

// The largest coordinate a scene may hold: squared distances of it stay finite in float.
constexpr double kMaxCoordinate = 1e15;

// Triangles of an OBJ mesh, each vertex mapped by toWorld (in double), appended to
// scene.primitives. Throws SceneError naming meshField and the mesh file.
// smoothShading: faces whose three vertices have normals ("vn") shade with them interpolated.
void loadMesh(Scene& scene, const std::string& file, const std::string& meshField,
              int material, const glm::dmat4& toWorld, bool smoothShading = true);

} // namespace ppmcl
