// Lights: point lights (radiant intensity) and sphere lights (total power), after the
// emitting shapes have added theirs.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "scene/scene_fields.h"

namespace ppmcl::scene_file {

void parseLights(const Field& lights, Scene& scene) {
    if (!lights.value().is_array()) lights.fail("an array of lights");
    // Emitting shapes have added theirs already.
    double totalPower = 0;
    for (const Light& light : scene.lights) totalPower += light.power.x + light.power.y + light.power.z;
    if (lights.value().empty() && totalPower <= 0) lights.fail("a non-empty array of lights, or a shape with an \"emission\"");
    for (size_t i = 0; i < lights.value().size(); ++i) {
        Field l = lights.at(i);
        if (!l.value().is_object()) l.fail("an object");
        if (!l.has("type")) l.failMissing("type", "\"point\" or \"sphere\"");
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
            l["type"].fail("\"point\" or \"sphere\"");
        }
        totalPower += light.power.x + light.power.y + light.power.z;
        scene.lights.push_back(light);
    }
    if (!(totalPower > 0)) lights.fail("at least one light (or emitting shape) with power > 0");
}

} // namespace ppmcl::scene_file
