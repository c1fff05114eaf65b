// Scene files (JSON, docs/scene-format.md): parsed and checked field by field before any work.
#pragma once
#include <nlohmann/json_fwd.hpp>
#include <ostream>
#include <string>

#include "scene/scene.h"

namespace ppmcl {

struct SceneLoadOptions {
    // Mitsuba XML: substitute the nearest thing ppmcl has for what it cannot render (else an error).
    bool approximate = false;
    std::ostream* notes = nullptr; // Mitsuba XML: notes and substitutions, one line each; none if null
};

// Throws SceneError "FILE: FIELD: expected ..., got ..." for anything malformed or unphysical.
// A path ending in .xml is a Mitsuba 3 scene (docs/mitsuba-xml.md), translated to the JSON
// scene first ("FILE:LINE: <element>: ..." for what cannot be translated).
Scene loadScene(const std::string& path, const SceneLoadOptions& options = {});
Scene parseScene(const std::string& text, const std::string& path);
// A parsed JSON scene; relative file names are relative to `path`'s directory.
Scene parseSceneDocument(const nlohmann::json& document, const std::string& path);

// The largest coordinate a scene may hold: squared distances of it stay finite in float.
constexpr double kMaxCoordinate = 1e15;

// Triangles of an OBJ mesh, each vertex mapped by toWorld (in double), appended to
// scene.primitives. Throws SceneError naming meshField and the mesh file.
// smoothShading: faces whose three vertices have normals ("vn") shade with them interpolated.
// flipTextureV: texture coordinates' v read as 1 - v (a file whose v = 0 is an image's top row).
// target: where the triangles go (scene.primitives, or an instanced mesh's own triangles).
void loadMesh(Scene& scene, std::vector<Primitive>& target, const std::string& file, const std::string& meshField,
              int material, const glm::dmat4& toWorld, bool smoothShading = true, bool flipTextureV = false);

} // namespace ppmcl
