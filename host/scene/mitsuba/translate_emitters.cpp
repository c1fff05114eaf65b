// Emitters: point, spot, directional, constant and envmap onto ppmcl's lights, and area (inside
// a shape) onto the shape's emission. Mitsuba's units are ppmcl's: intensity in W/sr, radiance
// in W/(m^2 sr), irradiance in W/m^2, so the values pass unchanged.
#include <cmath>

#include "scene/mitsuba/translation.h"
#include "scene/transform.h"

namespace ppmcl::mitsuba {
namespace {

using scene_file::transformPoint;
using scene_file::transformVector;

// A light's position: "position", or to_world's origin (not both).
glm::dvec3 position(Plugin& emitter, const std::optional<XmlTransform>& toWorld) {
    std::optional<glm::dvec3> given = emitter.point("position");
    if (given && toWorld) emitter.scene().fail(emitter.at("position"), "both position and to_world; expected one");
    return given ? *given : toWorld ? transformPoint(toWorld->matrix, glm::dvec3(0)) : glm::dvec3(0);
}

// Where a light points: "direction", or to_world's local +z (Mitsuba's convention for spot and
// directional emitters).
glm::dvec3 direction(Plugin& emitter, const std::optional<XmlTransform>& toWorld) {
    std::optional<glm::dvec3> given = emitter.point("direction");
    if (given && toWorld) emitter.scene().fail(emitter.at("direction"), "both direction and to_world; expected one");
    glm::dvec3 d = given ? *given : toWorld ? transformVector(toWorld->matrix, {0, 0, 1}) : glm::dvec3(0, 0, 1);
    if (!(glm::length(d) > 0)) emitter.scene().fail(emitter.at("direction"), "expected a non-zero direction");
    return glm::normalize(d);
}

} // namespace

glm::dvec3 areaRadiance(Translation& t, pugi::xml_node node) {
    Plugin emitter(t.xml, node);
    if (emitter.type() != "area") t.xml.fail(node, "emitter type " + emitter.type() + " inside a shape; expected area");
    if (emitter.namedObject("radiance")) t.xml.fail(emitter.at("radiance"), "a textured radiance; ppmcl's emission is one colour");
    std::optional<glm::dvec3> radiance = emitter.color("radiance");
    if (!radiance) t.xml.fail(node, "missing radiance");
    emitter.finish();
    return *radiance;
}

void translateEmitter(Translation& t, pugi::xml_node node) {
    Plugin emitter(t.xml, node);
    std::string type = emitter.type();
    json light;
    if (type == "point") {
        std::optional<XmlTransform> toWorld = emitter.transform("to_world");
        light = {{"type", "point"}, {"position", toJson(position(emitter, toWorld))},
                 {"intensity", toJson(emitter.color("intensity").value_or(glm::dvec3(1)))}};
    } else if (type == "spot") {
        std::optional<XmlTransform> toWorld = emitter.transform("to_world");
        if (emitter.namedObject("texture")) t.xml.fail(emitter.at("texture"), "a projected texture; ppmcl's spot has none");
        double cutoff = emitter.number("cutoff_angle", 20);
        light = {{"type", "spot"},
                 {"position", toJson(toWorld ? transformPoint(toWorld->matrix, glm::dvec3(0)) : glm::dvec3(0))},
                 {"direction", toJson(direction(emitter, toWorld))},
                 {"intensity", toJson(emitter.color("intensity").value_or(glm::dvec3(1)))},
                 {"cutoff_angle", cutoff},
                 {"beam_width", emitter.number("beam_width", cutoff * 3 / 4)}};
    } else if (type == "directional") {
        std::optional<XmlTransform> toWorld = emitter.transform("to_world");
        light = {{"type", "directional"}, {"direction", toJson(direction(emitter, toWorld))},
                 {"irradiance", toJson(emitter.color("irradiance").value_or(glm::dvec3(1)))}};
    } else if (type == "constant") {
        light = {{"type", "environment"}, {"radiance", toJson(emitter.color("radiance").value_or(glm::dvec3(1)))}};
    } else if (type == "envmap") {
        std::optional<std::string> file = emitter.string("filename");
        if (!file) t.xml.fail(node, "missing filename");
        light = {{"type", "environment"}, {"file", *file}, {"scale", emitter.number("scale", 1)}};
        if (std::optional<XmlTransform> toWorld = emitter.transform("to_world"))
            if (toWorld->matrix != glm::dmat4(1.0))
                t.xml.approximate(emitter.at("to_world"), "a rotated envmap: ppmcl maps its environment image unrotated", "unrotated");
        emitter.requireDefault("filter_type", std::string("bilinear"), "bilinear");
        emitter.requireDefault("mis_compensation", false, "no compensation");
    } else if (type == "area") {
        t.xml.fail(node, "an area emitter outside a shape; expected it inside the <shape> that emits");
    } else {
        t.xml.approximate(node, "emitter type " + type + ": ppmcl has point, spot, directional, constant, envmap and area",
                          "the emitter left out");
        return;
    }
    emitter.finish();
    t.scene["lights"].push_back(light);
}

} // namespace ppmcl::mitsuba
