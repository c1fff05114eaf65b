#include "scene/scene_loader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "scene/mitsuba/mitsuba_xml.h"
#include "scene/scene_fields.h"
#include "scene/settings_table.h"

namespace ppmcl::scene_file {
namespace {

constexpr double kMinPixelAngle = 0x1p-20, kMaxLightDistanceOverSize = 1e12;
constexpr double kMaxApertureOverFocus = 1e15;

std::string beyondRange(const char* what) {
    std::ostringstream text;
    text << what << " within +-" << kMaxCoordinate << " (beyond it, squared distances overflow float)";
    return text.str();
}

// Scene files nest a few levels (shapes[0].center[1]); deeper is no scene. The bound keeps
// the parser's and the messages' work small however a file nests.
constexpr int kMaxNesting = 64;
constexpr size_t kQuoteLength = 60;

// Appends `value` as JSON until `out` holds more than kQuoteLength characters: a message
// quotes the start of a value, never all of a large or deep one.
void quote(const json& value, std::string& out, int depth) {
    if (out.size() > kQuoteLength) return;
    if (depth > 8 && (value.is_array() || value.is_object())) {
        out += "...";
        return;
    }
    if (value.is_array()) {
        out += '[';
        for (size_t i = 0; i < value.size() && out.size() <= kQuoteLength; ++i) {
            if (i) out += ',';
            quote(value[i], out, depth + 1);
        }
        out += ']';
    } else if (value.is_object()) {
        out += '{';
        for (auto it = value.begin(); it != value.end() && out.size() <= kQuoteLength; ++it) {
            if (it != value.begin()) out += ',';
            out += json(it.key()).dump() + ':';
            quote(it.value(), out, depth + 1);
        }
        out += '}';
    } else {
        out += value.is_string() ? json(value.get_ref<const std::string&>().substr(0, kQuoteLength + 1)).dump() : value.dump();
    }
}

std::string describe(const json& value) {
    std::string text;
    quote(value, text, 0);
    return text.size() > kQuoteLength ? text.substr(0, kQuoteLength - 3) + "..." : text;
}

// Where the parser is, as Field names places ("shapes[2].center"), for the errors it finds
// before any Field exists: nesting too deep, a field given twice.
class ParsePosition {
public:
    explicit ParsePosition(const std::string& file) : file_(file) {}

    bool operator()(int depth, json::parse_event_t event, json& parsed) {
        switch (event) {
        case json::parse_event_t::object_start:
        case json::parse_event_t::array_start:
            if (depth >= kMaxNesting)
                throw SceneError(file_ + ": " + path() + ": nested deeper than " + std::to_string(kMaxNesting) +
                                 " levels; expected a scene as in docs/scene-format.md");
            frames_.push_back({event == json::parse_event_t::object_start, "", 0, {}});
            break;
        case json::parse_event_t::key: {
            Frame& top = frames_.back();
            top.key = parsed.get<std::string>();
            if (!top.keys.insert(top.key).second)
                throw SceneError(file_ + ": " + path() + ": given twice; expected each field once");
            break;
        }
        case json::parse_event_t::object_end:
        case json::parse_event_t::array_end:
            frames_.pop_back();
            elementDone();
            break;
        case json::parse_event_t::value: elementDone(); break;
        }
        return true;
    }

private:
    struct Frame {
        bool object;
        std::string key;   // object: the current field
        size_t index;      // array: the current element
        std::set<std::string> keys;
    };

    void elementDone() {
        if (!frames_.empty() && !frames_.back().object) ++frames_.back().index;
    }
    std::string path() const {
        std::string text;
        for (size_t i = 0; i < frames_.size(); ++i) {
            if (i == 8) return text + "...";
            const Frame& f = frames_[i];
            if (f.object) text += (text.empty() ? "" : ".") + f.key;
            else text += "[" + std::to_string(f.index) + "]";
        }
        return text.empty() ? "(top level)" : text;
    }

    const std::string& file_;
    std::vector<Frame> frames_;
};

} // namespace

// Field's checks (scene_fields.h), on which the shape and light loaders build too.
float maxMagnitude(glm::vec3 v) { return std::max({std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)}); }

void Field::fail(const std::string& expected) const {
    throw SceneError(file_ + ": " + (path_.empty() ? "(top level)" : path_) + ": expected " + expected + ", got " +
                     describe(value_));
}
void Field::failMissing(const char* key, const std::string& expected) const {
    throw SceneError(file_ + ": " + child(key) + ": missing; expected " + expected);
}

const Field& Field::requireObject(const std::vector<const char*>& allowed) const {
    if (!value_.is_object()) fail("an object");
    for (auto it = value_.begin(); it != value_.end(); ++it) {
        bool known = false;
        for (const char* key : allowed) known |= it.key() == key;
        if (!known) {
            std::string list;
            for (const char* key : allowed) list += std::string(list.empty() ? "" : ", ") + key;
            // A key is quoted as a value is (escaped, cut short) when it is long or holds control characters.
            const std::string& key = it.key();
            bool plain = key.size() <= kQuoteLength &&
                         std::all_of(key.begin(), key.end(), [](char c) { return (unsigned char)c >= 0x20 && c != 0x7f; });
            throw SceneError(file_ + ": " + child(plain ? key.c_str() : describe(json(key)).c_str()) +
                             ": unknown field; expected one of " + list);
        }
    }
    return *this;
}

double Field::number(double lo, double hi, bool openLo, bool openHi) const {
    if (!value_.is_number()) fail("a number");
    double x = value_.get<double>();
    if (!std::isfinite(x)) fail("a finite number");
    bool below = openLo ? x <= lo : x < lo;
    bool above = openHi ? x >= hi : x > hi;
    if (below || above) {
        std::ostringstream range;
        range << "a number in " << (openLo ? "(" : "[") << lo << ", " << hi << (openHi ? ")" : "]");
        fail(range.str());
    }
    return x;
}
double Field::positive() const {
    if (!value_.is_number()) fail("a number > 0");
    double x = value_.get<double>();
    if (!std::isfinite(x) || x <= 0) fail("a finite number > 0");
    return x;
}
uint64_t Field::count(uint64_t lo, uint64_t hi) const {
    auto n = wholeNumber();
    if (!n || *n < lo || *n > hi) fail("an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return *n;
}
SettingValue Field::setting(const Setting& s) const {
    std::optional<SettingValue> v;
    if (value_.is_string()) {
        v = checkWord(s, value_.get<std::string>());
    } else if (s.type == SettingType::Count) {
        if (auto n = wholeNumber()) v = checkCount(s, *n);
    } else if (value_.is_number() && s.type != SettingType::Choice) {
        v = checkNumber(s, value_.get<double>());
    }
    if (!v) fail(expectedValue(s, true));
    return *v;
}
// Each component converted from what the parser stored, straight to the vector's precision.
template <class Vector> Vector Field::numbers3() const {
    if (!value_.is_array() || value_.size() != 3) fail("an array of 3 numbers");
    Vector v;
    for (int i = 0; i < 3; ++i) {
        if (!value_[i].is_number() || !std::isfinite(value_[i].get<double>()))
            fail("an array of 3 finite numbers");
        v[i] = value_[i].get<typename Vector::value_type>();
    }
    return v;
}
glm::vec3 Field::vec3() const { return numbers3<glm::vec3>(); }
glm::dvec3 Field::dvec3() const { return numbers3<glm::dvec3>(); }
glm::vec3 Field::requirePoint(glm::vec3 v) const {
    if (maxMagnitude(v) > kMaxCoordinate) fail(beyondRange("coordinates"));
    return v;
}
glm::vec3 Field::requireVector(glm::vec3 v) const {
    if (v == glm::vec3(0)) fail("a non-zero vector");
    if (maxMagnitude(v) > 2 * kMaxCoordinate) fail("components within +-2e15 (beyond it, squared lengths overflow float)");
    return v;
}
double Field::requireLength(double x, glm::vec3 anchor) const {
    if (x > kMaxCoordinate) fail(beyondRange("a length"));
    requireRepresentable(x, anchor);
    return x;
}
void Field::requireRepresentable(double x, glm::vec3 anchor) const {
    double least = std::max(kMinLength, kMinRelativeLength * maxMagnitude(anchor));
    if (x < least) {
        std::ostringstream why;
        why << "a length of at least " << least << " here (float positions near " << maxMagnitude(anchor)
            << " are " << maxMagnitude(anchor) * 0x1p-23 << " apart; use a point light for a tiny emitter)";
        fail(why.str());
    }
}
glm::vec3 Field::color(double hi) const {
    glm::vec3 c = vec3();
    for (int i = 0; i < 3; ++i)
        // In double, as given: a bound of 1e37 / (4 pi) must admit the value that gives 1e37.
        if (value_[i].get<double>() < 0 || value_[i].get<double>() > hi * (1 + 1e-15)) {
            std::ostringstream range;
            range << "3 components in [0, " << hi << "]";
            fail(range.str());
        }
    return c;
}
std::string Field::string() const {
    if (!value_.is_string()) fail("a string");
    return value_.get<std::string>();
}
// Exact for every integer the parser stored as one; a float only if whole and below 2^64,
// so 18446744073709551616 is refused rather than wrapped to 0.
std::optional<uint64_t> Field::wholeNumber() const {
    if (value_.is_number_unsigned()) return value_.get<uint64_t>();
    if (value_.is_number_integer()) return std::nullopt; // negative: nlohmann stores the others unsigned
    if (!value_.is_number_float()) return std::nullopt;
    double x = value_.get<double>();
    if (!(x >= 0 && x < 18446744073709551616.0) || std::floor(x) != x) return std::nullopt;
    return uint64_t(x);
}

float4 toFloat4(glm::vec3 v, float w) { return float4{v.x, v.y, v.z, w}; }

glm::dvec3 unit(glm::vec3 v) { return glm::normalize(glm::dvec3(v) / double(maxMagnitude(v))); }

double sineBetween(glm::vec3 a, glm::vec3 b) { return glm::length(glm::cross(unit(a), unit(b))); }

namespace {

// The pixel filter and the thin lens. Lengths stay within kMaxCoordinate like every other, and
// the ray toward the plane of focus (cameraRay) adds lens offset / focus distance to a
// direction whose components are at most about 1e11: the ratio's bound keeps its square finite.
void parseLens(const Field& camera, CameraSpec& spec) {
    if (camera.has("filter")) {
        std::string filter = camera["filter"].string();
        if (filter == "box") spec.filter = FILTER_BOX;
        else if (filter == "tent") spec.filter = FILTER_TENT;
        else if (filter == "gaussian") spec.filter = FILTER_GAUSSIAN;
        else camera["filter"].fail("\"box\", \"tent\" or \"gaussian\"");
    }
    if (camera.has("aperture_radius")) spec.apertureRadius = float(camera["aperture_radius"].number(0, kMaxCoordinate, false, false));
    // In double: eye and look_at may be 2e15 apart in each coordinate.
    double focusDistance = glm::length(glm::dvec3(spec.lookAt) - glm::dvec3(spec.eye));
    if (camera.has("focus_distance")) focusDistance = camera["focus_distance"].number(kMinLength, kMaxCoordinate, false, false);
    if (spec.apertureRadius > kMaxApertureOverFocus * focusDistance) {
        std::ostringstream why;
        why << "an aperture_radius at most " << kMaxApertureOverFocus
            << " times focus_distance (beyond it, the direction toward the plane of focus overflows float when squared)";
        camera["aperture_radius"].fail(why.str());
    }
    spec.focusDistance = float(focusDistance);
}

void parseCamera(const Field& camera, CameraSpec& spec) {
    camera.requireObject({"eye", "look_at", "up", "fov_y", "width", "height", "filter", "aperture_radius", "focus_distance"});
    for (const char* key : {"eye", "look_at", "fov_y"})
        if (!camera.has(key)) camera.failMissing(key, key == std::string("fov_y") ? "a number in (0, 180)" : "an array of 3 numbers");
    spec.eye = camera["eye"].point();
    spec.lookAt = camera["look_at"].point();
    if (camera.has("up")) spec.up = camera["up"].vector();
    spec.fovY = float(camera["fov_y"].number(0, 180, true, true));
    if (camera.has("width")) spec.width = int(camera["width"].count(1, 16384));
    if (camera.has("height")) spec.height = int(camera["height"].count(1, 16384));
    if (uint64_t(spec.width) * uint64_t(spec.height) > 64ull << 20)
        camera["width"].fail("width * height at most 67108864 pixels");
    // Relative to the points' own size, so a scene in micrometres has a camera too.
    glm::vec3 forward = spec.lookAt - spec.eye;
    if (!(maxMagnitude(forward) > kMinRelativeLength * std::max(maxMagnitude(spec.eye), maxMagnitude(spec.lookAt))))
        camera["look_at"].fail("a point different from camera.eye (farther from it than 2^-16 of their coordinates)");
    if (sineBetween(forward, spec.up) < 1e-4) camera["up"].fail("a vector not parallel to the view direction");
    // Camera directions are unit vectors: float puts them about 6e-8 rad apart, so a pixel
    // must span many of those steps or the image breaks into stripes (a telephoto view from far away).
    double pixelAngle = spec.fovY * M_PI / 180 / spec.height;
    if (pixelAngle < kMinPixelAngle) {
        std::ostringstream why;
        why << "a field of view of at least " << kMinPixelAngle * spec.height * 180 / M_PI << " degrees at height "
            << spec.height << " (float directions are 6e-8 rad apart: a pixel must span 2^-20 rad)";
        camera["fov_y"].fail(why.str());
    }
    parseLens(camera, spec);
}

void parseRender(const Field& r, RenderSettings& s) {
    std::vector<const char*> keys;
    for (const Setting& setting : renderSettingsTable())
        if (setting.key) keys.push_back(setting.key);
    r.requireObject(keys);
    for (const char* key : keys) {
        const Setting& setting = *findSettingByKey(key);
        if (r.has(key)) setting.apply(s, r[key].setting(setting));
    }
}

} // namespace
} // namespace ppmcl::scene_file

namespace ppmcl {

using namespace scene_file;

Scene parseScene(const std::string& text, const std::string& path) {
    json document;
    try {
        document = json::parse(text, ParsePosition(path));
    } catch (const json::exception& e) { // parse errors, and numbers beyond double range
        throw SceneError(path + ": not valid JSON: " + e.what());
    }
    return parseSceneDocument(document, path);
}

Scene parseSceneDocument(const json& document, const std::string& path) {
    Scene scene;
    scene.path = path;
    Field top(document, "", path);
    top.requireObject({"camera", "materials", "shapes", "lights", "render"});
    for (const char* key : {"camera", "materials", "shapes"})
        if (!top.has(key)) top.failMissing(key, "an object or array as in docs/scene-format.md");
    parseCamera(top["camera"], scene.camera);
    std::map<std::string, int> materials;
    parseMaterials(top["materials"], scene, materials);
    parseShapes(top["shapes"], scene, materials);
    // Without a "lights" array, emitting shapes must light the scene.
    if (top.has("lights")) parseLights(top["lights"], scene);
    else if (scene.lights.empty()) top.failMissing("lights", "an array of lights (or a shape with an \"emission\")");
    if (top.has("render")) parseRender(top["render"], scene.render);
    finalizeScene(scene);
    // A point light far beyond the scene's size is aimed at it through a cone whose 1 - cos
    // is (size / distance)^2 / 2: past 1e12 sizes that leaves float's normal range.
    Bounds geometry;
    for (const Primitive& p : scene.primitives) geometry.grow(primitiveBounds(p));
    glm::dvec3 centre = glm::dvec3(geometry.lo + geometry.hi) * 0.5;
    double size = glm::length(glm::dvec3(geometry.hi - geometry.lo)) * 0.5;
    const json& lights = top.has("lights") ? top["lights"].value() : json::array();
    for (size_t i = 0; i < lights.size(); ++i) {
        const json& light = lights[i];
        if (!light.contains("position")) continue;
        glm::vec3 p = top["lights"].at(i)["position"].point();
        double distance = glm::length(glm::dvec3(p) - centre);
        if (size > 0 && distance > kMaxLightDistanceOverSize * size) {
            std::ostringstream why;
            why << "a point within 1e12 times the geometry's size (" << size << ") of it; this one is " << distance / size
                << " times as far, beyond what float can aim photons from (a sun: put it 1e6 sizes away, intensity times distance^2)";
            top["lights"].at(i)["position"].fail(why.str());
        }
    }
    return scene;
}

Scene loadScene(const std::string& path, const SceneLoadOptions& options) {
    if (path.empty()) throw SceneError("the scene file's path is empty; expected a JSON scene file");
    if (mitsuba::isMitsubaXml(path)) {
        json document = mitsuba::translateMitsubaXml(path, options);
        try {
            return parseSceneDocument(document, path);
        } catch (const SceneError& e) {
            throw SceneError(std::string(e.what()) + " (in the JSON scene the Mitsuba XML translates to: `ppmcl convert` writes it)");
        }
    }
    if (std::filesystem::is_directory(path)) throw SceneError(path + ": is a directory; expected a JSON scene file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw SceneError(path + ": cannot open the scene file");
    std::stringstream text;
    text << in.rdbuf();
    if (in.bad()) throw SceneError(path + ": cannot read the scene file");
    return parseScene(text.str(), path);
}

} // namespace ppmcl
