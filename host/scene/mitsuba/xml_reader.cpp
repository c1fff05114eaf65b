#include "scene/mitsuba/xml_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "scene/mitsuba/xml_transform.h"
#include "util/errors.h"

namespace ppmcl::mitsuba {
namespace fs = std::filesystem;

namespace {

// Deeper than this, an <include> chain is taken for a cycle.
constexpr int kMaxIncludeDepth = 16;

const char* const kObjectTags[] = {"scene", "sensor", "film", "rfilter", "sampler", "integrator", "shape", "bsdf",
                                   "texture", "emitter", "medium", "phase", "volume", "spectrum_object"};
const char* const kPropertyTags[] = {"float", "integer", "boolean", "string", "rgb", "spectrum", "point", "vector", "transform"};

bool isPropertyTag(const std::string& tag) {
    return std::find(std::begin(kPropertyTags), std::end(kPropertyTags), tag) != std::end(kPropertyTags);
}

std::string inQuotes(const std::string& text) { return "\"" + text + "\""; }

} // namespace

bool isObjectTag(const std::string& tag) {
    return std::find(std::begin(kObjectTags), std::end(kObjectTags), tag) != std::end(kObjectTags);
}

int XmlScene::File::line(ptrdiff_t offset) const {
    if (offset < 0) return 0;
    return int(std::upper_bound(lineStarts.begin(), lineStarts.end(), size_t(offset)) - lineStarts.begin());
}

XmlScene::XmlScene(const std::string& path, const TranslateOptions& options) : options_(options) {
    readFile(path, pugi::xml_node(), 0);
}

const XmlScene::File& XmlScene::fileOf(pugi::xml_node node) const {
    for (const auto& file : files_)
        if (node.root() == file->document) return *file;
    return *files_.front();
}

std::string XmlScene::where(pugi::xml_node node) const {
    const File& file = fileOf(node);
    std::string text = file.path + ":" + std::to_string(file.line(node.offset_debug())) + ": <" + node.name();
    for (const char* key : {"type", "name", "id"})
        if (node.attribute(key)) {
            text += std::string(" ") + key + "=" + inQuotes(node.attribute(key).value());
            break;
        }
    return text + ">: ";
}

void XmlScene::fail(pugi::xml_node node, const std::string& message) const { throw SceneError(where(node) + message); }

void XmlScene::approximate(pugi::xml_node node, const std::string& what, const std::string& substitute) {
    if (!options_.approximate) fail(node, what + " (--approximate: " + substitute + ")");
    if (options_.notes) *options_.notes << where(node) << "approximated: " << what << "; " << substitute << "\n";
}

void XmlScene::note(pugi::xml_node node, const std::string& message) {
    if (options_.notes) *options_.notes << where(node) << "note: " << message << "\n";
}

void XmlScene::noteOnce(const std::string& key, pugi::xml_node node, const std::string& message) {
    if (notedOnce_.insert(key).second) note(node, message);
}

// $name is replaced by the <default> of that name; \$ is a literal dollar sign.
std::string XmlScene::attribute(pugi::xml_node node, const char* name) const {
    std::string value = node.attribute(name).value(), out;
    for (size_t i = 0; i < value.size(); ++i) {
        if (value[i] == '\\' && i + 1 < value.size() && value[i + 1] == '$') {
            out += '$';
            ++i;
        } else if (value[i] == '$') {
            size_t end = i + 1;
            while (end < value.size() && (std::isalnum((unsigned char)value[end]) || value[end] == '_')) ++end;
            std::string key = value.substr(i + 1, end - i - 1);
            auto found = defaults_.find(key);
            if (found == defaults_.end())
                fail(node, "attribute " + std::string(name) + "=" + inQuotes(value) + ": undefined parameter $" + key +
                               "; expected a <default name=" + inQuotes(key) + " value=\"...\"/> before it");
            out += found->second;
            i = end - 1;
        } else {
            out += value[i];
        }
    }
    return out;
}

void XmlScene::readDefault(pugi::xml_node node) {
    requireAttributes(*this, node, {"name", "value"});
    std::string name = node.attribute("name").value();
    if (name.empty()) fail(node, "expected a non-empty name");
    // The first definition counts, as in Mitsuba (where the command line's -D comes first).
    defaults_.emplace(name, attribute(node, "value"));
}

void XmlScene::readFile(const std::string& path, pugi::xml_node includedFrom, int depth) {
    auto file = std::make_unique<File>();
    file->path = path;
    std::ifstream in(path, std::ios::binary);
    if (fs::is_directory(path) || !in) {
        std::string why = path + ": cannot open the " + (includedFrom ? "included " : "") + "scene file";
        if (includedFrom) fail(includedFrom, why);
        throw SceneError(why);
    }
    std::stringstream text;
    text << in.rdbuf();
    file->text = text.str();
    file->lineStarts.push_back(0);
    for (size_t i = 0; i < file->text.size(); ++i)
        if (file->text[i] == '\n') file->lineStarts.push_back(i + 1);
    pugi::xml_parse_result parsed = file->document.load_buffer(file->text.data(), file->text.size(),
                                                                pugi::parse_default, pugi::encoding_utf8);
    if (!parsed)
        throw SceneError(path + ":" + std::to_string(file->line(parsed.offset)) + ": not well-formed XML: " + parsed.description());
    File& current = *file;
    files_.push_back(std::move(file));
    pugi::xml_node root = current.document.document_element();
    if (std::string(root.name()) != "scene")
        throw SceneError(path + ":" + std::to_string(current.line(root.offset_debug())) + ": <" + root.name() +
                         ">: expected a Mitsuba scene, <scene version=\"3.0.0\">");
    requireAttributes(*this, root, {}, {"version"});
    std::string version = root.attribute("version").value();
    if (version.empty()) fail(root, "missing version; expected <scene version=\"3.0.0\">");
    if (!(version[0] == '2' || version[0] == '3') || (version.size() > 1 && version[1] != '.'))
        fail(root, "version " + inQuotes(version) + ": expected Mitsuba 2 or 3's format (version 2.x or 3.x; Mitsuba 0.6 files "
                   "use other names)");
    for (pugi::xml_node child : root.children()) {
        if (child.type() != pugi::node_element) {
            if (child.type() == pugi::node_pcdata) fail(root, "text outside any element; expected only elements");
            continue;
        }
        std::string tag = child.name();
        if (tag == "default") {
            readDefault(child);
        } else if (tag == "include") {
            requireAttributes(*this, child, {"filename"});
            std::string name = attribute(child, "filename");
            if (name.empty()) fail(child, "expected a filename");
            if (depth + 1 > kMaxIncludeDepth) fail(child, "includes nested deeper than 16 files (does a file include itself?)");
            fs::path included = name;
            // Relative to the including file, as Mitsuba resolves it.
            if (included.is_relative()) included = fs::path(path).parent_path() / included;
            if (!fs::exists(included)) fail(child, "included file " + inQuotes(included.string()) + " not found");
            readFile(included.string(), child, depth + 1);
        } else {
            topLevel_.push_back(child);
        }
    }
    // Ids of objects anywhere in this file, for <ref>.
    for (const pugi::xpath_node& found : root.select_nodes(".//*[@id]")) {
        pugi::xml_node element = found.node();
        if (!isObjectTag(element.name())) continue;
        std::string id = attribute(element, "id");
        if (!ids_.emplace(id, element).second) fail(element, "id " + inQuotes(id) + " given twice; expected each id once");
    }
}

pugi::xml_node XmlScene::resolve(pugi::xml_node reference) const {
    requireAttributes(*this, reference, {"id"}, {"name"});
    std::string id = attribute(reference, "id");
    auto found = ids_.find(id);
    if (found == ids_.end()) fail(reference, "no object has id " + inQuotes(id) + "; expected the id of a <bsdf>, <texture> or other object");
    return found->second;
}

std::vector<double> parseNumbers(const XmlScene& scene, pugi::xml_node node, const std::string& text) {
    std::vector<double> values;
    size_t i = 0;
    while (i < text.size()) {
        if (text[i] == ',' || std::isspace((unsigned char)text[i])) {
            ++i;
            continue;
        }
        size_t end = i;
        while (end < text.size() && text[end] != ',' && !std::isspace((unsigned char)text[end])) ++end;
        std::string token = text.substr(i, end - i);
        char* stop = nullptr;
        double x = std::strtod(token.c_str(), &stop);
        if (stop != token.c_str() + token.size() || !std::isfinite(x))
            scene.fail(node, "expected finite numbers, got " + inQuotes(text));
        values.push_back(x);
        i = end;
    }
    return values;
}

void requireAttributes(const XmlScene& scene, pugi::xml_node node, const std::vector<std::string>& names,
                       const std::vector<std::string>& optional) {
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    for (const std::string& n : optional) list += (list.empty() ? "" : ", ") + n;
    for (pugi::xml_attribute a : node.attributes())
        if (std::find(names.begin(), names.end(), a.name()) == names.end() &&
            std::find(optional.begin(), optional.end(), a.name()) == optional.end())
            scene.fail(node, "unknown attribute " + std::string(a.name()) + "; expected " + list);
    for (const std::string& n : names)
        if (!node.attribute(n.c_str())) scene.fail(node, "missing attribute " + n);
}

json toJson(glm::dvec3 v) { return json::array({v.x, v.y, v.z}); }

// ---- Plugin ----

Plugin::Plugin(XmlScene& scene, pugi::xml_node node) : scene_(scene), node_(node) {
    requireAttributes(scene, node, {}, {"type", "id", "name"});
    std::set<std::string> names;
    for (pugi::xml_node child : node.children()) {
        if (child.type() == pugi::node_pcdata) scene.fail(node, "text inside the element; expected only elements");
        if (child.type() != pugi::node_element) continue;
        std::string tag = child.name();
        if (!isPropertyTag(tag) && !isObjectTag(tag) && tag != "ref")
            scene.fail(child, "unknown element; expected a property (float, integer, boolean, string, rgb, spectrum, point, "
                              "vector, transform), a nested object or a <ref>");
        if (isPropertyTag(tag)) {
            std::string name = scene.attribute(child, "name");
            if (name.empty()) scene.fail(child, "missing name; expected the parameter's name");
            if (!names.insert(name).second) scene.fail(child, "parameter " + inQuotes(name) + " given twice; expected it once");
        }
        children_.push_back(child);
    }
}

bool Plugin::has(const std::string& name) const {
    for (pugi::xml_node child : children_)
        if (scene_.attribute(child, "name") == name) return true;
    return false;
}

pugi::xml_node Plugin::at(const std::string& name) const {
    for (pugi::xml_node child : children_)
        if (scene_.attribute(child, "name") == name) return child;
    return node_;
}

pugi::xml_node Plugin::property(const std::string& name, const std::vector<std::string>& tags) {
    for (size_t i = 0; i < children_.size(); ++i) {
        pugi::xml_node child = children_[i];
        if (scene_.attribute(child, "name") != name) continue;
        std::string tag = child.name();
        if (std::find(tags.begin(), tags.end(), tag) == tags.end()) {
            std::string list;
            for (const std::string& t : tags) list += (list.empty() ? "<" : " or <") + t + ">";
            scene_.fail(child, "expected " + name + " as " + list);
        }
        used_.insert(i);
        return child;
    }
    return pugi::xml_node();
}

// The numbers of `attribute`, between lo and hi of them; the element's other attributes
// must be name and this one.
std::vector<double> Plugin::numbers(pugi::xml_node element, const char* attribute, size_t lo, size_t hi) const {
    requireAttributes(scene_, element, {"name", attribute});
    std::vector<double> values = parseNumbers(scene_, element, scene_.attribute(element, attribute));
    if (values.size() < lo || values.size() > hi)
        scene_.fail(element, "expected " + std::to_string(lo) + (lo == hi ? "" : " or " + std::to_string(hi)) + " number" +
                                 (hi > 1 ? "s" : "") + ", got " + inQuotes(scene_.attribute(element, attribute)));
    return values;
}

std::optional<double> Plugin::number(const std::string& name) {
    pugi::xml_node element = property(name, {"float", "integer"});
    if (!element) return std::nullopt;
    return numbers(element, "value", 1, 1)[0];
}

std::optional<long long> Plugin::integer(const std::string& name) {
    pugi::xml_node element = property(name, {"integer"});
    if (!element) return std::nullopt;
    double x = numbers(element, "value", 1, 1)[0];
    if (std::floor(x) != x || std::fabs(x) > 9e15) scene_.fail(element, "expected an integer");
    return (long long)x;
}

std::optional<bool> Plugin::boolean(const std::string& name) {
    pugi::xml_node element = property(name, {"boolean"});
    if (!element) return std::nullopt;
    requireAttributes(scene_, element, {"name", "value"});
    std::string value = scene_.attribute(element, "value");
    std::transform(value.begin(), value.end(), value.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (value != "true" && value != "false") scene_.fail(element, "expected value=\"true\" or \"false\"");
    return value == "true";
}

std::optional<std::string> Plugin::string(const std::string& name) {
    pugi::xml_node element = property(name, {"string"});
    if (!element) return std::nullopt;
    requireAttributes(scene_, element, {"name", "value"});
    return scene_.attribute(element, "value");
}

std::optional<glm::dvec3> Plugin::color(const std::string& name) {
    for (pugi::xml_node child : children_)
        if (scene_.attribute(child, "name") == name && (isObjectTag(child.name()) || std::string(child.name()) == "ref"))
            scene_.fail(child, "expected " + name + " as a colour (<rgb> or a one-valued <spectrum>); ppmcl takes no texture here");
    pugi::xml_node element = property(name, {"rgb", "spectrum", "float"});
    if (!element) return std::nullopt;
    if (std::string(element.name()) == "spectrum") {
        if (element.attribute("filename"))
            scene_.fail(element, "a spectrum from a file; ppmcl renders RGB: expected one value (grey) or an <rgb>");
        std::string text = scene_.attribute(element, "value");
        if (text.find(':') != std::string::npos)
            scene_.fail(element, "a spectrum of wavelength:value pairs; ppmcl renders RGB: expected one value (grey) or an <rgb>");
        return glm::dvec3(numbers(element, "value", 1, 1)[0]);
    }
    std::vector<double> v = numbers(element, "value", 1, std::string(element.name()) == "rgb" ? 3 : 1);
    if (v.size() == 2) scene_.fail(element, "expected 1 or 3 numbers");
    return v.size() == 1 ? glm::dvec3(v[0]) : glm::dvec3(v[0], v[1], v[2]);
}

std::optional<glm::dvec3> Plugin::point(const std::string& name) {
    pugi::xml_node element = property(name, {"point", "vector"});
    if (!element) return std::nullopt;
    return readVector(scene_, element, {"name"}, std::nullopt);
}

std::optional<XmlTransform> Plugin::transform(const std::string& name) {
    pugi::xml_node element = property(name, {"transform"});
    if (!element) return std::nullopt;
    return parseTransform(scene_, element);
}

std::vector<pugi::xml_node> Plugin::objects(const std::string& tag) {
    std::vector<pugi::xml_node> found;
    for (size_t i = 0; i < children_.size(); ++i) {
        pugi::xml_node child = children_[i];
        pugi::xml_node object = std::string(child.name()) == "ref" ? scene_.resolve(child) : child;
        if (object.name() != tag) continue;
        used_.insert(i);
        found.push_back(object);
    }
    return found;
}

std::optional<pugi::xml_node> Plugin::namedObject(const std::string& name) {
    for (size_t i = 0; i < children_.size(); ++i) {
        pugi::xml_node child = children_[i];
        bool reference = std::string(child.name()) == "ref";
        if ((!reference && !isObjectTag(child.name())) || scene_.attribute(child, "name") != name) continue;
        used_.insert(i);
        return reference ? scene_.resolve(child) : child;
    }
    return std::nullopt;
}

void Plugin::ignore(const std::string& name, const std::string& why) {
    for (size_t i = 0; i < children_.size(); ++i)
        if (scene_.attribute(children_[i], "name") == name) {
            used_.insert(i);
            scene_.noteOnce(tag() + "." + name, children_[i], "ignored: " + why);
        }
}

void Plugin::requireDefault(const std::string& name, double fallback, const std::string& substitute) {
    std::optional<double> x = number(name);
    if (x && *x != fallback) {
        std::ostringstream what;
        what << name << " " << *x << " (Mitsuba's default " << fallback << "): ppmcl cannot render another";
        scene_.approximate(at(name), what.str(), substitute);
    }
}
void Plugin::requireDefault(const std::string& name, bool fallback, const std::string& substitute) {
    std::optional<bool> x = boolean(name);
    if (x && *x != fallback)
        scene_.approximate(at(name), name + " " + (*x ? "true" : "false") + ": ppmcl renders only " + (fallback ? "true" : "false"),
                           substitute);
}
void Plugin::requireDefault(const std::string& name, const std::string& fallback, const std::string& substitute) {
    std::optional<std::string> x = string(name);
    if (x && *x != fallback)
        scene_.approximate(at(name), name + " " + inQuotes(*x) + ": ppmcl renders only " + inQuotes(fallback), substitute);
}

void Plugin::finish() {
    for (size_t i = 0; i < children_.size(); ++i) {
        if (used_.count(i)) continue;
        pugi::xml_node child = children_[i];
        std::string name = scene_.attribute(child, "name");
        std::string what = isPropertyTag(child.name())
                               ? "unknown parameter " + inQuotes(name) + " of <" + tag() + " type=" + inQuotes(type()) + ">"
                               : "a nested <" + std::string(child.name()) + "> that <" + tag() + " type=" + inQuotes(type()) + "> cannot take";
        scene_.approximate(child, what, "ignored");
    }
}

} // namespace ppmcl::mitsuba
