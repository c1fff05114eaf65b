#include "scene/mitsuba/mitsuba_xml.h"

#include <algorithm>
#include <filesystem>

#include "scene/mitsuba/translation.h"
#include "util/errors.h"

namespace ppmcl::mitsuba {
namespace fs = std::filesystem;

bool isMitsubaXml(const std::string& path) {
    std::string extension = fs::path(path).extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return extension == ".xml";
}

json translateMitsubaXml(const std::string& path, const SceneLoadOptions& options) {
    XmlScene xml(path, options);
    Translation t(xml);
    t.scene["materials"] = json::object();
    t.scene["shapes"] = json::array();
    bool sensor = false;
    for (pugi::xml_node node : xml.topLevel()) {
        std::string tag = node.name();
        if (tag == "sensor") {
            if (sensor) {
                xml.approximate(node, "a second sensor: ppmcl renders one camera", "the first sensor");
                continue;
            }
            sensor = true;
            translateSensor(t, node);
        } else if (tag == "integrator") {
            translateIntegrator(t, node);
        } else if (tag == "shape") {
            translateShape(t, node);
        } else if (tag == "emitter") {
            translateEmitter(t, node);
        } else if (tag == "bsdf") {
            translateBsdf(t, node);
        } else if (tag == "texture") {
            // Declared for <ref>: translated where a BSDF uses it.
            if (xml.attribute(node, "id").empty()) xml.fail(node, "a top-level texture without id; expected an id for <ref>");
        } else if (tag == "medium" || tag == "phase" || tag == "volume") {
            xml.approximate(node, "participating media: ppmcl renders surfaces only", "left out");
        } else {
            xml.fail(node, "unknown element; expected sensor, integrator, shape, emitter, bsdf, texture, default or include");
        }
    }
    if (!sensor) throw SceneError(path + ": no <sensor>; expected a <sensor type=\"perspective\"> (ppmcl's camera)");
    return t.scene;
}

namespace {

template <typename Function> void forEachFile(json& value, const Function& function) {
    if (value.is_object()) {
        for (auto it = value.begin(); it != value.end(); ++it) {
            if ((it.key() == "file" || it.key() == "texture") && it.value().is_string()) function(it.value());
            else forEachFile(it.value(), function);
        }
    } else if (value.is_array()) {
        for (json& element : value) forEachFile(element, function);
    }
}

} // namespace

void rebaseFiles(json& scene, const std::string& from, const std::string& to) {
    fs::path source = fs::absolute(from.empty() ? "." : from), target = fs::absolute(to.empty() ? "." : to);
    forEachFile(scene, [&](json& name) {
        fs::path file = name.get<std::string>();
        if (file.is_absolute() || file.empty()) return;
        name = (source / file).lexically_normal().lexically_relative(target.lexically_normal()).generic_string();
    });
}

} // namespace ppmcl::mitsuba
