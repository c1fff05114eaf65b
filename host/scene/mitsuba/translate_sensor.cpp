// <sensor> perspective and thinlens with their <film> and <rfilter>, the <sampler>'s seed, and the
// <integrator>'s max_depth, onto ppmcl's camera and render settings.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "scene/mitsuba/translation.h"
#include "scene/scene_loader.h"

namespace ppmcl::mitsuba {
namespace {

constexpr double kDegrees = 180 / M_PI;

struct Film {
    long long width = 768, height = 576; // Mitsuba's defaults
    std::string filter = "gaussian";
};

// box and tent as ppmcl has them (tent of radius 1); gaussian of stddev 0.5 (ppmcl cuts it at
// 3 stddev, Mitsuba at 4: the tail beyond holds 0.3 % of its weight).
std::string translateFilter(Translation& t, pugi::xml_node node) {
    Plugin filter(t.xml, node);
    std::string type = filter.type();
    if (type == "box") {
    } else if (type == "tent") {
        filter.requireDefault("radius", 1.0, "ppmcl's tent of radius 1 pixel");
    } else if (type == "gaussian") {
        filter.requireDefault("stddev", 0.5, "ppmcl's gaussian of stddev 0.5 pixel");
    } else {
        t.xml.approximate(node, "pixel filter " + type + ": ppmcl has box, tent and gaussian", "gaussian (stddev 0.5 pixel)");
        type = "gaussian";
        filter.finish(); // its parameters go with it
        return type;
    }
    filter.finish();
    return type;
}

Film translateFilm(Translation& t, pugi::xml_node node) {
    Plugin film(t.xml, node);
    if (film.type() != "hdrfilm") t.xml.approximate(node, "film type " + film.type() + ": ppmcl has an RGB film (hdrfilm)", "hdrfilm");
    Film out;
    out.width = film.integer("width").value_or(out.width);
    out.height = film.integer("height").value_or(out.height);
    for (const char* name : {"pixel_format", "component_format", "file_format"})
        film.ignore(name, "ppmcl writes the formats its --output names");
    film.requireDefault("crop_offset_x", 0.0, "the whole image");
    film.requireDefault("crop_offset_y", 0.0, "the whole image");
    film.requireDefault("crop_width", double(out.width), "the whole image");
    film.requireDefault("crop_height", double(out.height), "the whole image");
    film.requireDefault("sample_border", false, "ppmcl samples within the image");
    std::vector<pugi::xml_node> filters = film.objects("rfilter");
    if (filters.size() > 1) t.xml.fail(filters[1], "a second <rfilter>; expected one");
    if (!filters.empty()) out.filter = translateFilter(t, filters[0]);
    film.finish();
    return out;
}

void translateSampler(Translation& t, pugi::xml_node node) {
    Plugin sampler(t.xml, node);
    sampler.ignore("sample_count", "ppmcl's --photons or --time decide how long it renders");
    if (std::optional<long long> seed = sampler.integer("seed")) {
        if (*seed < 0) t.xml.fail(sampler.at("seed"), "expected a seed >= 0");
        t.scene["render"]["seed"] = uint64_t(*seed);
    }
    for (const char* name : {"jitter", "strength", "scramble_seed", "dimension"})
        sampler.ignore(name, "ppmcl samples by its own random numbers");
    sampler.finish();
}

// tan of half the vertical field of view, from Mitsuba's fov along fov_axis (or focal_length,
// a 35 mm film's diagonal) and the film's aspect (width / height).
double tanHalfFovY(Plugin& sensor, double aspect) {
    XmlScene& xml = sensor.scene();
    if (sensor.has("fov") && sensor.has("focal_length"))
        xml.fail(sensor.at("focal_length"), "both fov and focal_length; expected one");
    double fov;
    std::string axis;
    if (sensor.has("fov")) {
        fov = *sensor.number("fov");
        axis = sensor.string("fov_axis").value_or("x");
        std::transform(axis.begin(), axis.end(), axis.begin(), [](unsigned char c) { return char(std::tolower(c)); });
        if (axis == "smaller") axis = aspect > 1 ? "y" : "x";
        else if (axis == "larger") axis = aspect > 1 ? "x" : "y";
    } else {
        std::string text = sensor.string("focal_length").value_or("50mm");
        std::string number = text.size() > 2 && text.substr(text.size() - 2) == "mm" ? text.substr(0, text.size() - 2) : text;
        std::vector<double> f = parseNumbers(xml, sensor.at("focal_length"), number);
        if (f.size() != 1 || !(f[0] > 0)) xml.fail(sensor.at("focal_length"), "expected a focal length such as \"50mm\"");
        fov = 2 * std::atan(std::sqrt(36.0 * 36 + 24 * 24) / (2 * f[0])) * kDegrees;
        axis = "diagonal";
    }
    if (!(fov > 0 && fov < 180)) xml.fail(sensor.at("fov"), "expected a field of view in (0, 180) degrees");
    double tanHalf = std::tan(fov / 2 / kDegrees);
    if (axis == "x") return tanHalf / aspect;
    if (axis == "y") return tanHalf;
    if (axis == "diagonal") return tanHalf / std::sqrt(1 + aspect * aspect);
    xml.fail(sensor.at("fov_axis"), "expected fov_axis x, y, diagonal, smaller or larger");
}

// Mitsuba's camera looks along its local +z with +y up and +x to the image's left: with
// to_world's columns (L, U, F), ppmcl's right (forward x up) is -L exactly when L = U x F, an
// unmirrored rotation. Scale is refused (as Mitsuba refuses it).
void placeCamera(Plugin& sensor, json& camera) {
    XmlScene& xml = sensor.scene();
    XmlTransform toWorld = sensor.transform("to_world").value_or(XmlTransform{});
    const glm::dmat4& m = toWorld.matrix;
    glm::dvec3 left(m[0]), up(m[1]), forward(m[2]), eye(m[3]);
    double tolerance = 1e-5;
    bool rigid = std::fabs(glm::dot(left, up)) < tolerance && std::fabs(glm::dot(up, forward)) < tolerance &&
                 std::fabs(glm::dot(forward, left)) < tolerance;
    for (glm::dvec3 column : {left, up, forward}) rigid &= std::fabs(glm::length(column) - 1) < tolerance;
    if (!rigid)
        xml.fail(sensor.at("to_world"), "a camera transform with scale or shear; expected a rotation and translation "
                                        "(Mitsuba refuses scale factors here too)");
    if (glm::determinant(glm::dmat3(m)) < 0)
        xml.approximate(sensor.at("to_world"), "a mirroring camera transform (its image is flipped left to right)",
                        "the unmirrored image");
    camera["eye"] = toJson(eye);
    glm::dvec3 target = toWorld.lookAtTarget ? *toWorld.lookAtTarget
                                             : eye + forward * std::max({1.0, std::fabs(eye.x), std::fabs(eye.y), std::fabs(eye.z)});
    camera["look_at"] = toJson(target);
    camera["up"] = toJson(up);
}

} // namespace

void translateSensor(Translation& t, pugi::xml_node node) {
    Plugin sensor(t.xml, node);
    std::string type = sensor.type();
    if (type != "perspective" && type != "thinlens")
        t.xml.fail(node, "sensor type " + type + ": expected perspective or thinlens (ppmcl's pinhole and thin-lens camera)");
    Film film;
    std::vector<pugi::xml_node> films = sensor.objects("film");
    if (films.size() > 1) t.xml.fail(films[1], "a second <film>; expected one");
    if (!films.empty()) film = translateFilm(t, films[0]);
    for (pugi::xml_node sampler : sensor.objects("sampler")) translateSampler(t, sampler);
    if (film.width < 1 || film.height < 1) t.xml.fail(films.empty() ? node : films[0], "expected width and height >= 1");
    json& camera = t.scene["camera"];
    placeCamera(sensor, camera);
    camera["fov_y"] = 2 * std::atan(tanHalfFovY(sensor, double(film.width) / double(film.height))) * kDegrees;
    camera["width"] = uint64_t(film.width);
    camera["height"] = uint64_t(film.height);
    camera["filter"] = film.filter;
    // No clipping in ppmcl: Mitsuba's defaults, 1 cm and 10 km, clip nothing a scene in metres holds.
    sensor.requireDefault("near_clip", 1e-2, "no clipping");
    double farClip = sensor.number("far_clip", 1e4);
    if (farClip != 1e4) sensor.scene().approximate(sensor.at("far_clip"), "far_clip other than 10000: ppmcl clips nothing", "no clipping");
    sensor.requireDefault("principal_point_offset_x", 0.0, "a centred image");
    sensor.requireDefault("principal_point_offset_y", 0.0, "a centred image");
    for (const char* name : {"shutter_open", "shutter_close"}) sensor.ignore(name, "ppmcl's scenes are static");
    if (type == "thinlens") {
        if (!sensor.has("aperture_radius")) t.xml.fail(node, "missing aperture_radius; a thinlens needs it (Mitsuba's too)");
        camera["aperture_radius"] = *sensor.number("aperture_radius");
        camera["focus_distance"] = sensor.number("focus_distance", farClip); // Mitsuba's default: far_clip
    }
    sensor.finish();
}

// ppmcl is the integrator. Mitsuba's max_depth counts path segments from the camera (1 sees
// emitters, 2 adds direct light); ppmcl's counts a light path's surface vertices, so it is
// Mitsuba's minus 1 (as tools/mitsuba-reference.py derives), within ppmcl's 1..32; -1 is unbounded.
void translateIntegrator(Translation& t, pugi::xml_node node) {
    Plugin integrator(t.xml, node);
    t.xml.noteOnce("integrator", node, "ppmcl renders by progressive photon mapping, not Mitsuba's " + integrator.type() +
                                           " integrator (its max_depth maps onto ppmcl's)");
    if (std::optional<long long> depth = integrator.integer("max_depth")) {
        long long d = *depth == -1 ? 33 : *depth;
        if (d < 1) t.xml.fail(integrator.at("max_depth"), "expected max_depth -1 (unbounded) or >= 1");
        if (d == 1)
            t.xml.approximate(integrator.at("max_depth"), "max_depth 1 (emitters seen directly, no light on surfaces): ppmcl lights every surface it sees",
                              "ppmcl's max_depth 1 (direct light)");
        if (d > 33) t.xml.note(integrator.at("max_depth"), "max_depth " + std::to_string(d) + " is beyond ppmcl's largest, 32 (Mitsuba's 33)");
        if (*depth == -1) t.xml.note(integrator.at("max_depth"), "max_depth -1 (unbounded) is ppmcl's largest, 32 (Mitsuba's 33)");
        t.scene["render"]["max_depth"] = uint64_t(std::clamp(d - 1, 1LL, 32LL));
    }
    integrator.requireDefault("hide_emitters", false, "emitters shown");
    for (const char* name : {"rr_depth", "samples_per_pass", "timeout"})
        integrator.ignore(name, "ppmcl's own settings decide");
    for (pugi::xml_node nested : integrator.objects("integrator"))
        t.xml.approximate(nested, "a nested integrator (AOVs, moments)", "ppmcl's one image");
    integrator.finish();
}

} // namespace ppmcl::mitsuba
