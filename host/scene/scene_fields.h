// The scene loader's shared parts, internal to host/scene: Field, through which every error
// names the file and the field, and the bounds that shapes, lights and the camera are held to.
#pragma once
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "scene/scene_loader.h"
#include "scene/settings_table.h"

namespace ppmcl::scene_file {

using nlohmann::json;

// The range float rendering supports: squared distances of kMaxCoordinate stay finite, and a
// length must span 2^7 float steps of the coordinates where it sits.
constexpr double kMinLength = 1e-18, kMinRelativeLength = 0x1p-16;
// Powers, intensities and radiances stay below float's largest value with a margin (the
// renderer rescales them to the brightest light, so no photon sum comes near it).
constexpr double kMaxPower = 1e37;
// An environment's radiance (a texel times its scale), within float's safe range once summed
// over the sphere.
constexpr float kMaxRadiance = 1e30f;

float maxMagnitude(glm::vec3 v);
float4 toFloat4(glm::vec3 v, float w = 0);
glm::dvec3 unit(glm::vec3 v);
// sin of the angle between two non-zero vectors, in double from unit vectors, so that huge
// or tiny components neither overflow nor underflow the cross product.
double sineBetween(glm::vec3 a, glm::vec3 b);

// A JSON object together with where it sits, so every error can name file and field.
class Field {
public:
    Field(const json& value, std::string path, const std::string& file)
        : value_(value), path_(std::move(path)), file_(file) {}

    [[noreturn]] void fail(const std::string& expected) const;
    [[noreturn]] void failMissing(const char* key, const std::string& expected) const;

    const json& value() const { return value_; }
    const std::string& path() const { return path_; }
    bool has(const char* key) const { return value_.contains(key); }

    Field operator[](const char* key) const { return Field(value_.at(key), child(key), file_); }
    Field at(size_t index) const {
        return Field(value_.at(index), path_ + "[" + std::to_string(index) + "]", file_);
    }

    const Field& requireObject(const std::vector<const char*>& allowed) const;

    double number(double lo, double hi, bool openLo, bool openHi) const;
    double positive() const;
    uint64_t count(uint64_t lo, uint64_t hi) const;
    SettingValue setting(const Setting& s) const;
    glm::vec3 vec3() const;
    glm::dvec3 dvec3() const; // as vec3, in double
    // A position: beyond kMaxCoordinate, squared distances overflow float.
    glm::vec3 point() const { return requirePoint(vec3()); }
    // A direction or edge: non-zero, and short enough for its square to stay finite (an edge
    // may span the whole range, from -1e15 to 1e15).
    glm::vec3 vector() const { return requireVector(vec3()); }
    // A length at `anchor`: float can represent it there only if it spans many float steps
    // of the anchor's coordinates (a 1e-19 sphere at 1 m is a point, and its area underflows).
    double length(glm::vec3 anchor) const { return requireLength(positive(), anchor); }
    // The checks of point, vector and length on a value derived from this field (a shape's
    // corner after its transform), failing here.
    glm::vec3 requirePoint(glm::vec3 v) const;
    glm::vec3 requireVector(glm::vec3 v) const;
    double requireLength(double x, glm::vec3 anchor) const;
    void requireRepresentable(double x, glm::vec3 anchor) const;
    glm::vec3 color(double hi) const; // each component in [0, hi]
    std::string string() const;

private:
    template <class Vector> Vector numbers3() const;
    std::optional<uint64_t> wholeNumber() const;
    std::string child(const char* key) const { return path_.empty() ? key : path_ + "." + key; }
    const json& value_;
    std::string path_;
    const std::string& file_;
};

// shapes: spheres, quads (emitting ones add their light) and meshes (shape_loader.cpp).
void parseShapes(const Field& shapes, Scene& scene, const std::map<std::string, int>& materials);
// One copy of scene.instancedMeshes[mesh] placed by toWorld (instances.cpp); fails at
// `placement` if it leaves the coordinates' range.
void placeInstance(Scene& scene, int mesh, const glm::dmat4& toWorld, const Field& placement);
// lights: point and sphere lights, after the emitting shapes (light_loader.cpp).
void parseLights(const Field& lights, Scene& scene);

void parseMaterials(const Field& materials, Scene& scene, std::map<std::string, int>& index);

// The image a file field names (relative to the scene file), read into scene.texels (an
// albedo's once per file, its texels in [0, 1]); returns its index in scene.textureImages.
int loadTextureImage(Scene& scene, const Field& file, bool albedo = true);

} // namespace ppmcl::scene_file
