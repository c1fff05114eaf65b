// OBJ meshes through tinyobjloader: triangulated, scaled, translated, flat-shaded.
#include <tiny_obj_loader.h>

#include <filesystem>

#include "scene/scene_loader.h"

namespace ppmcl {

void loadMesh(Scene& scene, const std::string& file, const std::string& meshField, int material,
              glm::vec3 scale, glm::vec3 translate) {
    auto fail = [&](const std::string& why) {
        throw SceneError(scene.path + ": " + meshField + ".file: " + file + ": " + why);
    };
    if (!std::filesystem::is_regular_file(file)) fail("no such file; expected an OBJ mesh");
    tinyobj::ObjReaderConfig config;
    config.triangulate = true;
    config.mtl_search_path = ""; // materials come from the scene file, not from .mtl files
    tinyobj::ObjReader reader;
    if (!reader.ParseFromFile(file, config)) fail("not a valid OBJ file: " + reader.Error());
    const auto& positions = reader.GetAttrib().vertices;
    size_t added = 0, degenerate = 0;
    for (const auto& shape : reader.GetShapes()) {
        const auto& indices = shape.mesh.indices;
        for (size_t f = 0; f + 2 < indices.size(); f += 3) {
            glm::vec3 v[3];
            for (int k = 0; k < 3; ++k) {
                int index = indices[f + k].vertex_index;
                // In size_t: 3 * index overflows int for indices past 715 million (found by the fuzzer).
                size_t first = 3 * size_t(index);
                if (index < 0 || first + 2 >= positions.size()) fail("a face refers to a missing vertex");
                v[k] = glm::vec3(positions[first], positions[first + 1], positions[first + 2]) * scale + translate;
                if (!std::isfinite(v[k].x) || !std::isfinite(v[k].y) || !std::isfinite(v[k].z))
                    fail("a vertex is not a finite number");
            }
            glm::vec3 e1 = v[1] - v[0], e2 = v[2] - v[0];
            // Zero-area triangles can never be hit and have no normal: leave them out.
            if (!(glm::length(glm::cross(e1, e2)) > 0)) { ++degenerate; continue; }
            Primitive p{};
            p.type = PRIMITIVE_TRIANGLE;
            p.material = material;
            p.a = float4{v[0].x, v[0].y, v[0].z, 0};
            p.edge1 = float4{e1.x, e1.y, e1.z, 0};
            p.edge2 = float4{e2.x, e2.y, e2.z, 0};
            scene.primitives.push_back(p);
            ++added;
        }
    }
    if (added == 0) fail(degenerate ? "every triangle is degenerate" : "no triangles; expected an OBJ mesh with faces");
}

} // namespace ppmcl
