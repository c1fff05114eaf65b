// Shapes: spheres, quads and meshes (OBJ, PLY, glTF) (an emitting one adds its area light), each placed by
// an optional "transform".
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "scene/scene_fields.h"
#include "scene/transform.h"

namespace ppmcl::scene_file {
namespace {

// The material of shapes that only emit, added once.
int blackMaterial(Scene& scene) {
    const std::string name = "(emitter)"; // not a name a scene file can give: parentheses are not refused, but this one is ours
    for (size_t i = 0; i < scene.materialNames.size(); ++i)
        if (scene.materialNames[i] == name) return int(i);
    Material black{};
    black.type = MATERIAL_DIFFUSE;
    scene.materials.push_back(black);
    scene.materialNames.push_back(name);
    return int(scene.materials.size()) - 1;
}

// "emission": radiance in W/(m^2 sr) from the side the shape's normal faces (edge1 x edge2 for
// a quad, outward for a sphere), as Mitsuba's area emitter; a Lambertian emitter of area A
// sends P = pi L A. An emission of 0 adds no light. The light is the shape itself (isShape):
// it blocks what meets it, and eye rays see it through the BVH.
void addShapeLight(const Field& emission, Scene& scene, Primitive& shape) {
    double area;
    Light light{};
    light.position = shape.a;
    if (shape.type == PRIMITIVE_SPHERE) {
        light.type = LIGHT_SPHERE;
        area = 4 * M_PI * double(shape.a.w) * shape.a.w;
    } else {
        glm::dvec3 e1(shape.edge1.x, shape.edge1.y, shape.edge1.z), e2(shape.edge2.x, shape.edge2.y, shape.edge2.z);
        area = glm::length(glm::cross(e1, e2));
        light.type = LIGHT_QUAD;
        light.edge1 = shape.edge1;
        light.edge2 = shape.edge2;
    }
    // Radiance and power both within float's safe range, as for sphere lights.
    glm::vec3 radiance = emission.color(std::min(kMaxPower, kMaxPower / (M_PI * area)));
    if (radiance.x + radiance.y + radiance.z <= 0) return;
    light.isShape = 1;
    light.radiance = toFloat4(radiance);
    light.power = toFloat4(glm::vec3(glm::dvec3(radiance) * (M_PI * area)));
    scene.lights.push_back(light);
    shape.emitter = int(scene.lights.size()); // 1 + its index
}

// "emission" on a mesh: one Lambertian emitter of all its triangles [first, end) of
// scene.primitives, each emitting on its winding's side; photons and shadow rays draw its
// points uniformly by area through the cumulative areas (computed in double).
void addMeshLight(const Field& emission, Scene& scene, size_t first, size_t end) {
    auto vec = [](const float4& v) { return glm::dvec3(v.x, v.y, v.z); };
    std::vector<double> areas;
    double total = 0;
    for (size_t i = first; i < end; ++i) {
        total += glm::length(glm::cross(vec(scene.primitives[i].edge1), vec(scene.primitives[i].edge2))) * 0.5;
        areas.push_back(total);
    }
    glm::vec3 radiance = emission.color(std::min(kMaxPower, kMaxPower / (M_PI * total)));
    if (radiance.x + radiance.y + radiance.z <= 0 || total <= 0) return;
    Light light{};
    light.type = LIGHT_MESH;
    light.isShape = 1;
    light.position = scene.primitives[first].a;
    light.position.w = float(total);
    light.radiance = toFloat4(radiance);
    light.power = toFloat4(glm::vec3(glm::dvec3(radiance) * (M_PI * total)));
    light.firstTriangle = int(scene.emitterTriangles.size());
    light.triangleCount = int(end - first);
    for (size_t i = first; i < end; ++i) {
        const Primitive& p = scene.primitives[i];
        float share = i + 1 == end ? 1.0f : float(areas[i - first] / total);
        scene.emitterTriangles.push_back(
            {float4{p.a.x, p.a.y, p.a.z, share}, float4{p.edge1.x, p.edge1.y, p.edge1.z, 0}, float4{p.edge2.x, p.edge2.y, p.edge2.z, 0}});
    }
    scene.lights.push_back(light);
    for (size_t i = first; i < end; ++i) scene.primitives[i].emitter = int(scene.lights.size());
}

// Edges float can represent at the corner, and not parallel: checked on the file's values and
// again after the transform.
void requireQuadEdges(glm::vec3 corner, glm::vec3 e1, glm::vec3 e2, const Field& edge1, const Field& edge2) {
    edge1.requireRepresentable(glm::length(glm::dvec3(e1)), corner);
    edge2.requireRepresentable(glm::length(glm::dvec3(e2)), corner);
    if (sineBetween(e1, e2) < 1e-6) edge2.fail("an edge not parallel to edge1 (the quad is degenerate)");
}

void parseSphere(const Field& s, Scene& scene, Primitive& p) {
    s.requireObject({"type", "center", "radius", "material", "emission", "transform"});
    if (!s.has("center")) s.failMissing("center", "an array of 3 numbers");
    if (!s.has("radius")) s.failMissing("radius", "a number > 0");
    p.type = PRIMITIVE_SPHERE;
    glm::vec3 centre = s["center"].point();
    double radius = s["radius"].length(centre);
    if (s.has("transform")) {
        Field t = s["transform"];
        glm::dmat4 toWorld = parseTransform(t);
        double scale = uniformScale(toWorld, t);
        centre = t.requirePoint(roundToFloat(transformPoint(toWorld, centre)));
        radius = t.requireLength(radius * scale, centre);
    }
    p.a = toFloat4(centre, float(radius));
    if (s.has("emission")) addShapeLight(s["emission"], scene, p);
}

// edge1 and edge2 are vectors, so the emitting side edge1 x edge2 follows the transform (and
// flips under a mirroring one, whose determinant is negative).
void parseQuad(const Field& s, Scene& scene, Primitive& p) {
    s.requireObject({"type", "corner", "edge1", "edge2", "material", "emission", "transform"});
    for (const char* key : {"corner", "edge1", "edge2"})
        if (!s.has(key)) s.failMissing(key, "an array of 3 numbers");
    glm::vec3 corner = s["corner"].point();
    glm::vec3 e1 = s["edge1"].vector(), e2 = s["edge2"].vector();
    requireQuadEdges(corner, e1, e2, s["edge1"], s["edge2"]);
    if (s.has("transform")) {
        Field t = s["transform"];
        glm::dmat4 toWorld = parseTransform(t);
        corner = t.requirePoint(roundToFloat(transformPoint(toWorld, corner)));
        e1 = t.requireVector(roundToFloat(transformVector(toWorld, e1)));
        e2 = t.requireVector(roundToFloat(transformVector(toWorld, e2)));
        requireQuadEdges(corner, e1, e2, t, t);
    }
    p.type = PRIMITIVE_QUAD;
    p.a = toFloat4(corner);
    p.edge1 = toFloat4(e1);
    p.edge2 = toFloat4(e2);
    if (s.has("emission")) addShapeLight(s["emission"], scene, p);
}

// Mesh names: every named mesh's shape, and for those that instances place, their
// Scene::instancedMeshes index.
struct MeshNames {
    std::set<std::string> instanced; // names some "instance" refers to
    std::map<std::string, std::pair<std::string, int>> defined; // name -> (its shape's field, instanced mesh or -1)
};

// "scale" then "translate" (the fields meshes had before transforms), then "transform".
// A mesh with a "name" that instances refer to is kept once in its own coordinates and drawn
// as an instance too, placed by its own fields.
void parseMesh(const Field& s, Scene& scene, const Primitive& p, MeshNames& names) {
    s.requireObject({"type", "file", "material", "translate", "scale", "transform", "face_normals", "flip_tex_coords", "emission", "name"});
    std::string name;
    if (s.has("name")) {
        name = s["name"].string();
        if (name.empty()) s["name"].fail("a non-empty name, which instances give as their \"mesh\"");
        auto earlier = names.defined.find(name);
        if (earlier != names.defined.end()) s["name"].fail("a name no other mesh has (" + earlier->second.first + " is named \"" + name + "\" too)");
    }
    bool instanced = !name.empty() && names.instanced.count(name) > 0;
    if (instanced && s.has("emission"))
        s["emission"].fail("no emission on a mesh that instances place (each copy would be a light of its own); "
                           "give the copies as meshes of their own");
    if (!s.has("file")) s.failMissing("file", "the path of a mesh file (.obj, .ply, .gltf or .glb)");
    glm::vec3 translate = s.has("translate") ? s["translate"].point() : glm::vec3(0);
    glm::vec3 scale(1);
    if (s.has("scale")) {
        if (s["scale"].value().is_array()) {
            scale = s["scale"].vec3();
            if (!(scale.x > 0 && scale.y > 0 && scale.z > 0 && maxMagnitude(scale) <= kMaxCoordinate))
                s["scale"].fail("3 numbers in (0, 1e15]");
        } else {
            scale = glm::vec3(float(s["scale"].number(0, kMaxCoordinate, true, false)));
        }
    }
    glm::dmat4 placement(1.0);
    for (int k = 0; k < 3; ++k) placement[k][k] = scale[k];
    placement[3] = glm::dvec4(glm::dvec3(translate), 1);
    if (s.has("transform")) placement = parseTransform(s["transform"]) * placement;
    std::filesystem::path file = s["file"].string();
    if (file.empty()) s["file"].fail("the path of a mesh file (.obj, .ply, .gltf or .glb)");
    if (file.is_relative()) file = std::filesystem::path(scene.path).parent_path() / file;
    // Mitsuba's name: true shades every face flat, whatever normals the file gives.
    bool faceNormals = false;
    if (s.has("face_normals")) {
        if (!s["face_normals"].value().is_boolean()) s["face_normals"].fail("true or false");
        faceNormals = s["face_normals"].value().get<bool>();
    }
    size_t first = scene.primitives.size();
    // true: the file's v runs down its images (v = 0 at the top row), as Mitsuba reads PLY.
    bool flipTextureV = false;
    if (s.has("flip_tex_coords")) {
        if (!s["flip_tex_coords"].value().is_boolean()) s["flip_tex_coords"].fail("true or false");
        flipTextureV = s["flip_tex_coords"].value().get<bool>();
    }
    if (!name.empty()) names.defined[name] = {s.path(), instanced ? int(scene.instancedMeshes.size()) : -1};
    if (instanced) {
        InstancedMesh mesh;
        mesh.name = name;
        loadMesh(scene, mesh.triangles, file.string(), s.path(), p.material, glm::dmat4(1.0), !faceNormals, flipTextureV);
        for (const Primitive& triangle : mesh.triangles) mesh.bounds.grow(primitiveBounds(triangle));
        scene.instancedMeshes.push_back(std::move(mesh));
        placeInstance(scene, int(scene.instancedMeshes.size()) - 1, placement, s.has("transform") ? s["transform"] : s);
        return;
    }
    loadMesh(scene, scene.primitives, file.string(), s.path(), p.material, placement, !faceNormals, flipTextureV);
    if (s.has("emission")) addMeshLight(s["emission"], scene, first, scene.primitives.size());
}

// {"type": "instance", "mesh": name, "transform": ...}: another copy of a named mesh, placed
// by its transform from the mesh file's coordinates (the named shape's own placement does not
// carry over), with the mesh's material.
void parseInstance(const Field& s, Scene& scene, const MeshNames& names) {
    s.requireObject({"type", "mesh", "transform"});
    if (!s.has("mesh")) s.failMissing("mesh", "the \"name\" of a mesh shape");
    std::string name = s["mesh"].string();
    auto found = names.defined.find(name);
    if (found == names.defined.end()) {
        std::string known;
        for (const auto& [meshName, unused] : names.defined) known += (known.empty() ? "" : ", ") + ("\"" + meshName + "\"");
        s["mesh"].fail("the \"name\" of a mesh shape (" + (known.empty() ? std::string("no mesh has a name") : "named meshes: " + known) + ")");
    }
    glm::dmat4 toWorld = s.has("transform") ? parseTransform(s["transform"]) : glm::dmat4(1.0);
    placeInstance(scene, found->second.second, toWorld, s.has("transform") ? s["transform"] : s);
}

} // namespace

void parseShapes(const Field& shapes, Scene& scene, const std::map<std::string, int>& materials) {
    if (!shapes.value().is_array() || shapes.value().empty()) shapes.fail("a non-empty array of shapes");
    const char* types = "\"sphere\", \"quad\", \"mesh\" or \"instance\"";
    // Instances may come before the mesh they place: the names they use are gathered first,
    // and instances placed once every mesh is loaded.
    MeshNames names;
    std::vector<size_t> instances;
    for (const auto& shape : shapes.value())
        if (shape.is_object() && shape.value("type", json()) == "instance" && shape.contains("mesh") && shape["mesh"].is_string())
            names.instanced.insert(shape["mesh"].get<std::string>());
    for (size_t i = 0; i < shapes.value().size(); ++i) {
        Field s = shapes.at(i);
        if (!s.value().is_object()) s.fail("an object");
        if (!s.has("type")) s.failMissing("type", types);
        std::string type = s["type"].string();
        if (type == "instance") {
            instances.push_back(i);
            continue;
        }
        Primitive p{};
        // An emitting shape needs no material: a pure emitter reflects nothing.
        if (s.has("material") || !s.has("emission")) {
            if (!s.has("material")) s.failMissing("material", "the name of a material (or an \"emission\", for a pure emitter)");
            auto found = materials.find(s["material"].string());
            if (found == materials.end()) s["material"].fail("the name of a material defined in \"materials\"");
            p.material = found->second;
        } else {
            p.material = blackMaterial(scene);
        }
        if (type == "sphere") {
            parseSphere(s, scene, p);
            scene.primitives.push_back(p);
        } else if (type == "quad") {
            parseQuad(s, scene, p);
            scene.primitives.push_back(p);
        } else if (type == "mesh") {
            parseMesh(s, scene, p, names);
        } else {
            s["type"].fail(types);
        }
    }
    for (size_t i : instances) parseInstance(shapes.at(i), scene, names);
}

} // namespace ppmcl::scene_file
