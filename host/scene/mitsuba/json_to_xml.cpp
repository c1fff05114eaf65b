// ppmcl's JSON scene written as Mitsuba 3 XML (`ppmcl convert scene.json -o scene.xml`), where
// it maps: the inverse of the translation, so that Mitsuba can render a ppmcl scene as it is.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include <pugixml.hpp>

#include "scene/mitsuba/mitsuba_xml.h"
#include "scene/scene_fields.h"
#include "scene/transform.h"

namespace ppmcl::mitsuba {
namespace {

using nlohmann::json;

// The shortest decimal that reads back as x.
std::string number(double x) {
    for (int precision = 15;; ++precision) {
        std::ostringstream text;
        text.precision(precision);
        text << x;
        if (precision == 17 || std::strtod(text.str().c_str(), nullptr) == x) return text.str();
    }
}
std::string numbers(const json& v) { return number(v[0].get<double>()) + ", " + number(v[1].get<double>()) + ", " + number(v[2].get<double>()); }
glm::dvec3 vec(const json& v) { return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()}; }
json arr(glm::dvec3 v) { return json::array({v.x, v.y, v.z}); }

class Writer {
public:
    Writer(const json& scene, const std::string& path, const SceneLoadOptions& options)
        : scene_(scene), path_(path), options_(options) {}

    std::string write();

private:
    pugi::xml_node property(pugi::xml_node parent, const char* tag, const std::string& name, const std::string& value) {
        pugi::xml_node p = parent.append_child(tag);
        p.append_attribute("name") = name.c_str();
        p.append_attribute("value") = value.c_str();
        return p;
    }
    pugi::xml_node object(pugi::xml_node parent, const char* tag, const std::string& type) {
        pugi::xml_node o = parent.append_child(tag);
        o.append_attribute("type") = type.c_str();
        return o;
    }
    void matrix(pugi::xml_node transform, const glm::dmat4& m) {
        std::string text;
        for (int row = 0; row < 4; ++row)
            for (int column = 0; column < 4; ++column) text += (text.empty() ? "" : " ") + number(m[column][row]);
        transform.append_child("matrix").append_attribute("value") = text.c_str();
    }
    // What Mitsuba has no equivalent for: refused, or under --approximate left out and listed.
    void unmapped(const std::string& field, const std::string& what) {
        std::string message = path_ + ": " + field + ": " + what;
        if (!options_.approximate) throw SceneError(message + " (--approximate: left out of the XML)");
        if (options_.notes) *options_.notes << message << "; left out of the XML\n";
    }
    glm::dmat4 transformOf(const json& shape, const std::string& field) {
        if (!shape.contains("transform")) return glm::dmat4(1.0);
        return scene_file::parseTransform(scene_file::Field(shape["transform"], field + ".transform", path_));
    }

    void sensor(pugi::xml_node root);
    pugi::xml_node bsdf(pugi::xml_node parent, const json& material, const std::string& name);
    void albedo(pugi::xml_node bsdf, const json& albedo, const char* name);
    void shape(pugi::xml_node root, const json& s, const std::string& field);
    void light(pugi::xml_node root, const json& l, const std::string& field);

    const json& scene_;
    std::string path_;
    SceneLoadOptions options_;
};

void Writer::sensor(pugi::xml_node root) {
    const json& camera = scene_["camera"];
    const json render = scene_.value("render", json::object());
    if (render.contains("max_depth")) {
        pugi::xml_node integrator = object(root, "integrator", "path");
        // Mitsuba counts path segments, ppmcl surface vertices (docs/mitsuba-xml.md).
        property(integrator, "integer", "max_depth", std::to_string(render["max_depth"].get<uint64_t>() + 1));
    }
    for (auto it = render.begin(); it != render.end(); ++it)
        if (it.key() != "max_depth" && it.key() != "seed" && options_.notes)
            *options_.notes << path_ << ": render." << it.key() << ": note: a ppmcl setting Mitsuba has no field for, left out\n";
    double aperture = camera.value("aperture_radius", 0.0);
    pugi::xml_node sensor = object(root, "sensor", aperture > 0 ? "thinlens" : "perspective");
    property(sensor, "float", "fov", number(camera["fov_y"].get<double>()));
    property(sensor, "string", "fov_axis", "y");
    if (aperture > 0) {
        property(sensor, "float", "aperture_radius", number(aperture));
        double focus = camera.contains("focus_distance") ? camera["focus_distance"].get<double>()
                                                         : glm::length(vec(camera["look_at"]) - vec(camera["eye"]));
        property(sensor, "float", "focus_distance", number(focus));
    }
    pugi::xml_node transform = sensor.append_child("transform");
    transform.append_attribute("name") = "to_world";
    pugi::xml_node lookat = transform.append_child("lookat");
    lookat.append_attribute("origin") = numbers(camera["eye"]).c_str();
    lookat.append_attribute("target") = numbers(camera["look_at"]).c_str();
    lookat.append_attribute("up") = numbers(camera.value("up", json::array({0, 1, 0}))).c_str();
    pugi::xml_node sampler = object(sensor, "sampler", "independent");
    property(sampler, "integer", "sample_count", "$spp");
    if (render.contains("seed")) property(sampler, "integer", "seed", std::to_string(render["seed"].get<uint64_t>()));
    pugi::xml_node film = object(sensor, "film", "hdrfilm");
    property(film, "integer", "width", std::to_string(camera.value("width", 640)));
    property(film, "integer", "height", std::to_string(camera.value("height", 480)));
    object(film, "rfilter", camera.value("filter", std::string("box")));
}

// An albedo as the `name` parameter of a diffuse or plastic: rgb, checkerboard or bitmap.
void Writer::albedo(pugi::xml_node bsdf, const json& albedo, const char* name) {
    if (albedo.is_array()) {
        property(bsdf, "rgb", name, numbers(albedo));
    } else if (albedo.contains("checkerboard")) {
        const json& c = albedo["checkerboard"];
        pugi::xml_node texture = object(bsdf, "texture", "checkerboard");
        texture.append_attribute("name") = name;
        property(texture, "rgb", "color0", numbers(c.value("color0", json::array({0.4, 0.4, 0.4}))));
        property(texture, "rgb", "color1", numbers(c.value("color1", json::array({0.2, 0.2, 0.2}))));
        pugi::xml_node toUv = texture.append_child("transform");
        toUv.append_attribute("name") = "to_uv";
        std::string k = number(c.value("scale", 2.0) / 2);
        pugi::xml_node scale = toUv.append_child("scale");
        scale.append_attribute("x") = k.c_str();
        scale.append_attribute("y") = k.c_str();
    } else if (albedo.contains("texture")) {
        pugi::xml_node texture = object(bsdf, "texture", "bitmap");
        texture.append_attribute("name") = name;
        property(texture, "string", "filename", albedo["texture"].get<std::string>());
        // The reader's bitmapScale backwards: Mitsuba's v = 0 is the image's top row.
        glm::dvec2 scale(1);
        if (albedo.contains("scale"))
            scale = albedo["scale"].is_array() ? glm::dvec2(albedo["scale"][0].get<double>(), albedo["scale"][1].get<double>()) : glm::dvec2(albedo["scale"].get<double>());
        pugi::xml_node toUv = texture.append_child("transform");
        toUv.append_attribute("name") = "to_uv";
        pugi::xml_node scaleNode = toUv.append_child("scale");
        scaleNode.append_attribute("x") = number(scale.x).c_str();
        scaleNode.append_attribute("y") = number(-scale.y).c_str();
    }
}

// ppmcl's diffuse reflects on both sides: Mitsuba's needs twosided for that.
pugi::xml_node Writer::bsdf(pugi::xml_node parent, const json& m, const std::string& name) {
    std::string type = m["type"];
    pugi::xml_node out;
    if (type == "diffuse") {
        out = object(parent, "bsdf", "twosided");
        albedo(object(out, "bsdf", "diffuse"), m["albedo"], "reflectance");
    } else if (type == "plastic") {
        // ppmcl's ior is the coat's over the outside's, as int_ior over ext_ior.
        out = object(parent, "bsdf", "plastic");
        albedo(out, m["albedo"], "diffuse_reflectance");
        property(out, "float", "int_ior", number(m.value("ior", 1.49 / 1.000277)));
        property(out, "float", "ext_ior", "1");
        if (m.contains("specular_reflectance")) property(out, "rgb", "specular_reflectance", numbers(m["specular_reflectance"]));
    } else if (type == "mirror" || type == "conductor") {
        double roughness = m.value("roughness", 0.0);
        out = object(parent, "bsdf", roughness > 0 ? "roughconductor" : "conductor");
        if (roughness > 0) {
            property(out, "string", "distribution", "ggx");
            property(out, "float", "alpha", number(roughness));
        }
        if (m.contains("metal")) property(out, "string", "material", m["metal"].get<std::string>());
        else if (m.contains("eta")) property(out, "rgb", "eta", numbers(m["eta"])), property(out, "rgb", "k", numbers(m["k"]));
        else property(out, "string", "material", "none");
        if (m.contains("reflectance")) property(out, "rgb", "specular_reflectance", numbers(m["reflectance"]));
    } else { // dielectric, glass
        double roughness = m.value("roughness", 0.0);
        out = object(parent, "bsdf", roughness > 0 ? "roughdielectric" : "dielectric");
        property(out, "float", "int_ior", number(m.value("ior", 1.5)));
        property(out, "float", "ext_ior", "1");
        if (m.contains("tint")) property(out, "rgb", "specular_transmittance", numbers(m["tint"]));
        if (roughness > 0) {
            property(out, "string", "distribution", "ggx");
            property(out, "float", "alpha", number(roughness));
        }
    }
    if (!name.empty()) out.append_attribute("id") = name.c_str();
    return out;
}

void Writer::shape(pugi::xml_node root, const json& s, const std::string& field) {
    std::string type = s["type"];
    glm::dmat4 placement = transformOf(s, field);
    pugi::xml_node out;
    bool flip = false;
    if (type == "sphere") {
        out = object(root, "shape", "sphere");
        // The centre and radius after the transform, as ppmcl places them.
        double scale = scene_file::uniformScaleFactor(placement).value_or(1);
        glm::dvec3 centre = scene_file::transformPoint(placement, vec(s["center"]));
        pugi::xml_node c = out.append_child("point");
        c.append_attribute("name") = "center";
        c.append_attribute("value") = numbers(arr(centre)).c_str();
        property(out, "float", "radius", number(s["radius"].get<double>() * scale));
    } else if (type == "quad") {
        // Mitsuba's rectangle [-1, 1]^2 mapped onto corner + [0, 1] edge1 + [0, 1] edge2, its
        // normal edge1 x edge2; a mirroring transform flips Mitsuba's normal but not ppmcl's.
        glm::dvec3 corner = vec(s["corner"]), e1 = vec(s["edge1"]), e2 = vec(s["edge2"]);
        glm::dmat4 local(1.0);
        local[0] = glm::dvec4(e1 / 2.0, 0);
        local[1] = glm::dvec4(e2 / 2.0, 0);
        local[2] = glm::dvec4(glm::normalize(glm::cross(e1, e2)), 0);
        local[3] = glm::dvec4(corner + (e1 + e2) / 2.0, 1);
        out = object(root, "shape", "rectangle");
        pugi::xml_node transform = out.append_child("transform");
        transform.append_attribute("name") = "to_world";
        matrix(transform, placement * local);
        flip = glm::determinant(glm::dmat3(placement)) < 0;
    } else {
        out = object(root, "shape", "obj");
        property(out, "string", "filename", s["file"].get<std::string>());
        glm::dmat4 meshPlacement(1.0);
        glm::dvec3 scale(1);
        if (s.contains("scale")) scale = s["scale"].is_array() ? vec(s["scale"]) : glm::dvec3(s["scale"].get<double>());
        for (int k = 0; k < 3; ++k) meshPlacement[k][k] = scale[k];
        if (s.contains("translate")) meshPlacement[3] = glm::dvec4(vec(s["translate"]), 1);
        pugi::xml_node transform = out.append_child("transform");
        transform.append_attribute("name") = "to_world";
        matrix(transform, placement * meshPlacement);
        if (s.contains("face_normals")) property(out, "boolean", "face_normals", s["face_normals"].get<bool>() ? "true" : "false");
        // Mitsuba's texture coordinates are ppmcl's (the bitmap's to_uv mirrors v), so its OBJ
        // default flip applies only where ppmcl's mesh flips.
        property(out, "boolean", "flip_tex_coords", s.value("flip_tex_coords", false) ? "true" : "false");
    }
    if (flip) property(out, "boolean", "flip_normals", "true");
    if (s.contains("material")) {
        out.append_child("ref").append_attribute("id") = s["material"].get<std::string>().c_str();
    } else {
        pugi::xml_node black = object(out, "bsdf", "diffuse"); // Mitsuba's default BSDF would reflect
        property(black, "rgb", "reflectance", "0");
    }
    if (s.contains("emission")) property(object(out, "emitter", "area"), "rgb", "radiance", numbers(s["emission"]));
}

void Writer::light(pugi::xml_node root, const json& l, const std::string& field) {
    std::string type = l["type"];
    if (type == "point") {
        pugi::xml_node out = object(root, "emitter", "point");
        pugi::xml_node p = out.append_child("point");
        p.append_attribute("name") = "position";
        p.append_attribute("value") = numbers(l["position"]).c_str();
        property(out, "rgb", "intensity", numbers(l["intensity"]));
    } else if (type == "spot") {
        pugi::xml_node out = object(root, "emitter", "spot");
        glm::dvec3 position = vec(l["position"]);
        glm::dvec3 direction = l.contains("direction") ? vec(l["direction"]) : vec(l["look_at"]) - position;
        glm::dvec3 up = std::fabs(glm::normalize(direction).y) < 0.9 ? glm::dvec3(0, 1, 0) : glm::dvec3(1, 0, 0);
        pugi::xml_node transform = out.append_child("transform");
        transform.append_attribute("name") = "to_world";
        pugi::xml_node lookat = transform.append_child("lookat");
        lookat.append_attribute("origin") = numbers(arr(position)).c_str();
        lookat.append_attribute("target") = numbers(arr(position + direction)).c_str();
        lookat.append_attribute("up") = numbers(arr(up)).c_str();
        property(out, "rgb", "intensity", numbers(l["intensity"]));
        double cutoff = l.value("cutoff_angle", 20.0);
        property(out, "float", "cutoff_angle", number(cutoff));
        property(out, "float", "beam_width", number(l.value("beam_width", cutoff * 3 / 4)));
    } else if (type == "directional") {
        pugi::xml_node out = object(root, "emitter", "directional");
        pugi::xml_node d = out.append_child("vector");
        d.append_attribute("name") = "direction";
        d.append_attribute("value") = numbers(l["direction"]).c_str();
        property(out, "rgb", "irradiance", numbers(l["irradiance"]));
        if (l.value("angular_diameter", 0.0) > 0)
            unmapped(field + ".angular_diameter", "a sun's disc: Mitsuba's directional emitter is parallel light");
    } else if (type == "environment" && l.contains("file")) {
        pugi::xml_node out = object(root, "emitter", "envmap");
        property(out, "string", "filename", l["file"].get<std::string>());
        if (l.contains("scale")) property(out, "float", "scale", number(l["scale"].get<double>()));
    } else if (type == "environment") {
        property(object(root, "emitter", "constant"), "rgb", "radiance", numbers(l["radiance"]));
    } else {
        unmapped(field, "a sphere light, which blocks and reflects nothing: Mitsuba has no such emitter");
    }
}

std::string Writer::write() {
    pugi::xml_document document;
    document.append_child(pugi::node_comment).set_value((" " + path_ + " as Mitsuba 3 XML, written by ppmcl convert ").c_str());
    pugi::xml_node root = document.append_child("scene");
    root.append_attribute("version") = "3.0.0";
    pugi::xml_node spp = root.append_child("default");
    spp.append_attribute("name") = "spp";
    spp.append_attribute("value") = "256";
    sensor(root);
    for (auto it = scene_["materials"].begin(); it != scene_["materials"].end(); ++it) bsdf(root, it.value(), it.key());
    for (size_t i = 0; i < scene_["shapes"].size(); ++i) shape(root, scene_["shapes"][i], "shapes[" + std::to_string(i) + "]");
    const json lights = scene_.value("lights", json::array());
    for (size_t i = 0; i < lights.size(); ++i) light(root, lights[i], "lights[" + std::to_string(i) + "]");
    std::ostringstream out;
    document.save(out, "    ");
    return out.str();
}

} // namespace

std::string writeMitsubaXml(nlohmann::json scene, const std::string& path, const std::string& output,
                            const SceneLoadOptions& options) {
    parseSceneDocument(scene, path); // a valid scene only: every field below is then as the loader took it
    namespace fs = std::filesystem;
    rebaseFiles(scene, fs::path(path).parent_path().string(), fs::path(output).parent_path().string());
    return Writer(scene, path, options).write();
}

} // namespace ppmcl::mitsuba
