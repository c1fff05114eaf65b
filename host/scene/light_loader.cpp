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
// The sampling CDFs of an environment image (shared/environment.h): each texel's w is its
// row's cumulative luminance x sin theta, and `height` texels appended after the image hold the
// rows' marginal CDF. Returns the integral of the radiance over the sphere (per channel).
glm::dvec3 addEnvironmentDistribution(Scene& scene, int imageIndex) {
    const TextureImage image = scene.textureImages[size_t(imageIndex)];
    std::vector<double> rowTotals(size_t(image.height), 0);
    glm::dvec3 integral(0);
    for (int y = 0; y < image.height; ++y) {
        double theta0 = M_PI * y / image.height, theta1 = M_PI * (y + 1) / image.height;
        double texelSolidAngle = 2 * M_PI / image.width * (std::cos(theta0) - std::cos(theta1));
        double sine = std::sin(M_PI * (y + 0.5) / image.height), sum = 0;
        std::vector<double> cumulative(size_t(image.width));
        for (int x = 0; x < image.width; ++x) {
            float4& t = scene.texels[size_t(image.first + y * image.width + x)];
            integral += glm::dvec3(t.x, t.y, t.z) * texelSolidAngle;
            sum += (0.2126 * t.x + 0.7152 * t.y + 0.0722 * t.z) * sine;
            cumulative[size_t(x)] = sum;
        }
        for (int x = 0; x < image.width; ++x) {
            float4& t = scene.texels[size_t(image.first + y * image.width + x)];
            // A black row is never chosen; its CDF is kept uniform so it stays well-formed.
            t.w = sum > 0 ? float(cumulative[size_t(x)] / sum) : float(x + 1) / image.width;
            if (x == image.width - 1) t.w = 1;
        }
        rowTotals[size_t(y)] = sum;
    }
    double total = 0;
    for (double r : rowTotals) total += r;
    double running = 0;
    for (int y = 0; y < image.height; ++y) {
        running += rowTotals[size_t(y)];
        float w = y == image.height - 1 ? 1.0f : total > 0 ? float(running / total) : float(y + 1) / image.height;
        scene.texels.push_back(float4{0, 0, 0, w});
    }
    return integral;
}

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
void parseEnvironment(const Field& l, Light& light, Scene& scene) {
    l.requireObject({"type", "radiance", "file", "scale"});
    if (!l.has("radiance") && !l.has("file"))
        l.failMissing("radiance", "3 components >= 0 (W/(m^2 sr)), or a \"file\": a latitude-longitude image");
    if (l.has("radiance") && l.has("file")) l["file"].fail("either a constant radiance or an image file, not both");
    if (l.has("scale") && !l.has("file")) l["scale"].fail("a scale only with an image \"file\"");
    for (const Light& other : scene.lights)
        if (other.type == LIGHT_ENVIRONMENT) l.fail("at most one environment light (this is the second)");
    light.type = LIGHT_ENVIRONMENT;
    light.image = -1;
    if (!l.has("file")) {
        glm::vec3 radiance = l["radiance"].color(kMaxPower);
        requireDistantPower(l["radiance"], radiance, 4 * M_PI, scene);
        light.radiance = toFloat4(radiance);
        light.power = light.radiance;
        return;
    }
    double scale = l.has("scale") ? l["scale"].number(0, kMaxPower, false, false) : 1.0;
    light.image = loadTextureImage(scene, l["file"], false);
    // The kernels multiply texels by the scale in float: a bright texel of small solid angle
    // passes the power check below and could still overflow there.
    const TextureImage& image = scene.textureImages[size_t(light.image)];
    double brightest = 0;
    for (size_t t = size_t(image.first); t < size_t(image.first) + size_t(image.width) * size_t(image.height); ++t)
        brightest = std::max({brightest, double(scene.texels[t].x), double(scene.texels[t].y), double(scene.texels[t].z)});
    if (brightest * scale > kMaxRadiance) {
        std::ostringstream why;
        why << "a scale of at most " << kMaxRadiance / brightest << " for this image (its brightest texel, " << brightest
            << ", times it must stay within " << kMaxRadiance << ", float's safe range)";
        l["scale"].fail(why.str());
    }
    light.radiance = toFloat4(glm::vec3(float(scale)));
    glm::dvec3 integral = addEnvironmentDistribution(scene, light.image) * scale;
    // Its power over the disc is the radiance's integral over the sphere times pi R^2.
    requireDistantPower(l["file"], glm::vec3(integral), 1, scene);
    light.edge1 = toFloat4(glm::vec3(integral));
    light.power = light.edge1;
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
