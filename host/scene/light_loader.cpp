// Lights: point and spot lights (radiant intensity), sphere lights (total power), directional
// lights (irradiance) and a constant environment (radiance), after the emitting shapes have
// added theirs.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "scene/scene_fields.h"

namespace ppmcl::scene_file {
namespace {

// A distant light's power, E (directional) or L 4 pi (environment) times the disc pi R^2 over
// the scene's bounding sphere (finalizeScene sets it), must stay within float's safe range.
void requireDistantPower(const Field& field, glm::vec3 value, double perArea, const Scene& scene) {
    double radius = geometryBoundingSphere(scene.primitives).radius;
    double scale = perArea * M_PI * radius * radius;
    double largest = std::max({value.x, value.y, value.z});
    if (largest * scale > kMaxPower) {
        std::ostringstream why;
        why << "components of at most " << kMaxPower / scale << " for this scene (its power over the disc covering the scene, radius "
            << radius << ", must stay below " << kMaxPower << " W)";
        field.fail(why.str());
    }
}

// (angular_diameter above: degrees, in [0, 30]; the real sun's is about 0.53.)
const char* const kLightTypes = "\"point\", \"spot\", \"sphere\", \"directional\" or \"environment\"";

// A unit direction from "direction" (a vector) or "look_at" (a point other than `from`).
glm::vec3 aim(const Field& l, glm::vec3 from, bool allowLookAt) {
    if (l.has("direction") == (allowLookAt && l.has("look_at")))
        l.failMissing(allowLookAt ? "direction" : "direction", allowLookAt ? "3 numbers (or a \"look_at\" point, not both)" : "3 numbers");
    glm::dvec3 d = l.has("direction") ? glm::dvec3(l["direction"].vector()) : glm::dvec3(l["look_at"].point()) - glm::dvec3(from);
    if (!(glm::length(d) > 0)) (l.has("direction") ? l["direction"] : l["look_at"]).fail("a direction of non-zero length");
    return glm::vec3(glm::normalize(d));
}

// Mitsuba's spot: intensity on the axis, full within beam_width, falling linearly in the angle
// to 0 at cutoff_angle (degrees; defaults 20 and 3/4 of it, as Mitsuba's).
void parseSpot(const Field& l, Light& light) {
    l.requireObject({"type", "position", "direction", "look_at", "intensity", "cutoff_angle", "beam_width"});
    if (!l.has("position")) l.failMissing("position", "an array of 3 numbers");
    if (!l.has("intensity")) l.failMissing("intensity", "3 components >= 0 (W/sr on the axis)");
    glm::vec3 position = l["position"].point();
    glm::vec3 axis = aim(l, position, true);
    double cutoff = (l.has("cutoff_angle") ? l["cutoff_angle"].number(0, 180, true, true) : 20.0) * M_PI / 180;
    double beam = l.has("beam_width") ? l["beam_width"].number(0, cutoff * 180 / M_PI, false, false) * M_PI / 180 : 0.75 * cutoff;
    glm::vec3 intensity = l["intensity"].color(kMaxPower / (4 * M_PI));
    light.type = LIGHT_SPOT;
    light.position = toFloat4(position);
    light.edge1 = toFloat4(axis, float(std::cos(cutoff)));
    // 1 - cos as 2 sin^2(theta / 2): no cancellation for a narrow cone.
    double oneMinusCos = 2 * std::sin(cutoff / 2) * std::sin(cutoff / 2);
    light.edge2 = float4{float(cutoff), float(beam), float(oneMinusCos), 0};
    light.radiance = toFloat4(intensity);
    // P = 2 pi I (integral of the falloff times sin theta over [0, cutoff]): 1 - cos(beam) for
    // the full beam, plus the linear ramp's ((c - b) cos b + sin b - sin c) / (c - b).
    double width = cutoff - beam;
    double solid = 2 * std::sin(beam / 2) * std::sin(beam / 2) +
                   (width > 0 ? (width * std::cos(beam) + std::sin(beam) - std::sin(cutoff)) / width : 0);
    light.power = toFloat4(glm::vec3(glm::dvec3(intensity) * (2 * M_PI * solid)));
}

// Irradiance E on a plane facing the light, along "direction" (the way light travels). Its
// power, E pi R^2 over the disc that covers the scene, is set once the scene is known
// (finalizeScene); here it only needs to be non-zero where E is.
void parseDirectional(const Field& l, Light& light, const Scene& scene) {
    l.requireObject({"type", "direction", "irradiance", "angular_diameter"});
    if (!l.has("irradiance")) l.failMissing("irradiance", "3 components >= 0 (W/m^2)");
    glm::vec3 irradiance = l["irradiance"].color(kMaxPower);
    light.type = LIGHT_DIRECTIONAL;
    light.edge1 = toFloat4(aim(l, glm::vec3(0), false));
    light.radiance = toFloat4(irradiance);
    light.power = light.radiance;
    double discScale = 1;
    if (l.has("angular_diameter")) {
        // A sun of angular radius theta (shared/lights.h): in double, 1 - cos theta without cancellation.
        double theta = l["angular_diameter"].number(0, 30, false, false) * M_PI / 360;
        if (theta > 0) {
            double sinHalf = std::sin(theta / 2);
            discScale = 2 * std::tan(theta) + 1 / std::cos(theta);
            light.edge2 = float4{float(2 * sinHalf * sinHalf), float(discScale),
                                 float(1 / (M_PI * std::sin(theta) * std::sin(theta))), 0};
        }
    }
    requireDistantPower(l["irradiance"], irradiance, discScale * discScale, scene);
}

// Constant radiance L from every direction that leaves the scene (eye rays see it there). Its
// power, L pi 4 pi R^2 into the scene's bounding sphere, is set once the scene is known
// (finalizeScene); here it only needs to be non-zero where L is.
void parseEnvironment(const Field& l, Light& light, const Scene& scene) {
    l.requireObject({"type", "radiance"});
    if (!l.has("radiance")) l.failMissing("radiance", "3 components >= 0 (W/(m^2 sr))");
    for (const Light& other : scene.lights)
        if (other.type == LIGHT_ENVIRONMENT) l.fail("at most one environment light (this is the second)");
    light.type = LIGHT_ENVIRONMENT;
    glm::vec3 radiance = l["radiance"].color(kMaxPower);
    requireDistantPower(l["radiance"], radiance, 4 * M_PI, scene);
    light.radiance = toFloat4(radiance);
    light.power = light.radiance;
}

} // namespace

void parseLights(const Field& lights, Scene& scene) {
    if (!lights.value().is_array()) lights.fail("an array of lights");
    // Emitting shapes have added theirs already.
    double totalPower = 0;
    for (const Light& light : scene.lights) totalPower += light.power.x + light.power.y + light.power.z;
    if (lights.value().empty() && totalPower <= 0) lights.fail("a non-empty array of lights, or a shape with an \"emission\"");
    for (size_t i = 0; i < lights.value().size(); ++i) {
        Field l = lights.at(i);
        if (!l.value().is_object()) l.fail("an object");
        if (!l.has("type")) l.failMissing("type", kLightTypes);
        std::string type = l["type"].string();
        Light light{};
        if (type == "point") {
            l.requireObject({"type", "position", "intensity"});
            if (!l.has("position")) l.failMissing("position", "an array of 3 numbers");
            if (!l.has("intensity")) l.failMissing("intensity", "3 components >= 0 (W/sr)");
            glm::vec3 intensity = l["intensity"].color(kMaxPower / (4 * M_PI));
            light.type = LIGHT_POINT;
            light.position = toFloat4(l["position"].point());
            light.power = toFloat4(intensity * float(4 * M_PI));
            light.radiance = toFloat4(intensity);
        } else if (type == "spot") {
            parseSpot(l, light);
        } else if (type == "directional") {
            parseDirectional(l, light, scene);
        } else if (type == "environment") {
            parseEnvironment(l, light, scene);
        } else if (type == "sphere") {
            l.requireObject({"type", "center", "radius", "power"});
            if (!l.has("center")) l.failMissing("center", "an array of 3 numbers");
            if (!l.has("radius")) l.failMissing("radius", "a number > 0");
            if (!l.has("power")) l.failMissing("power", "3 components >= 0 (W)");
            glm::vec3 centre = l["center"].point();
            float radius = float(l["radius"].length(centre));
            glm::vec3 power = l["power"].color(kMaxPower);
            light.type = LIGHT_SPHERE;
            light.position = toFloat4(centre, radius);
            light.power = toFloat4(power);
            // A Lambertian emitter of area A and power P has radiance P / (pi A).
            glm::dvec3 radiance = glm::dvec3(power) / (M_PI * 4 * M_PI * double(radius) * radius);
            if (std::max({radiance.x, radiance.y, radiance.z}) > kMaxPower) {
                std::ostringstream why;
                why << "a larger radius: power / (4 pi^2 radius^2) = " << std::max({radiance.x, radiance.y, radiance.z})
                    << " W/(m^2 sr) is beyond float's range (or use a point light)";
                l["radius"].fail(why.str());
            }
            light.radiance = toFloat4(glm::vec3(radiance));
        } else {
            l["type"].fail(kLightTypes);
        }
        totalPower += light.power.x + light.power.y + light.power.z;
        scene.lights.push_back(light);
    }
    if (!(totalPower > 0)) lights.fail("at least one light (or emitting shape) with power > 0");
}

} // namespace ppmcl::scene_file
