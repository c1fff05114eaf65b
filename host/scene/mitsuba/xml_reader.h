// Reading Mitsuba 3 XML (docs/mitsuba-xml.md): the files (with <include>), <default> and
// $name substitution, ids and <ref>, and each plugin's properties, every one of which must be
// used by the translation or refused: a file's contents are never silently dropped.
#pragma once
#include <pugixml.hpp>

#include <glm/glm.hpp>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <set>
#include <string>
#include <vector>

#include "scene/scene_loader.h"

namespace ppmcl::mitsuba {

using nlohmann::json;

using TranslateOptions = SceneLoadOptions;

// A <transform>: the matrix Mitsuba composes (each element applied after the ones before it),
// and, where it is a single <lookat>, that element's target (a camera's look_at as written).
struct XmlTransform {
    glm::dmat4 matrix{1.0};
    std::optional<glm::dvec3> lookAtTarget;
};

class Plugin;

// The files of one scene and what they define, and where messages go.
class XmlScene {
public:
    XmlScene(const std::string& path, const TranslateOptions& options);

    // "FILE:LINE: <tag type="T">: " for a message about `node`.
    std::string where(pugi::xml_node node) const;
    [[noreturn]] void fail(pugi::xml_node node, const std::string& message) const;
    // What ppmcl cannot render: refused, or under --approximate replaced by `substitute` and listed.
    void approximate(pugi::xml_node node, const std::string& what, const std::string& substitute);
    void note(pugi::xml_node node, const std::string& message);
    // A note given once per `key` (the sampler's sample count, the integrator's type).
    void noteOnce(const std::string& key, pugi::xml_node node, const std::string& message);

    // An attribute's value after $name substitution; "" if absent.
    std::string attribute(pugi::xml_node node, const char* name) const;
    // The objects at the top of the scene, includes expanded in place, in document order.
    const std::vector<pugi::xml_node>& topLevel() const { return topLevel_; }
    // The object a <ref id> names; fails at `reference` for an id no object has.
    pugi::xml_node resolve(pugi::xml_node reference) const;
    const std::string& mainFile() const { return files_.front()->path; }

private:
    struct File {
        std::string path;
        std::string text;
        pugi::xml_document document;
        std::vector<size_t> lineStarts; // offsets where each line begins
        int line(ptrdiff_t offset) const;
    };
    const File& fileOf(pugi::xml_node node) const;
    void readFile(const std::string& path, pugi::xml_node includedFrom, int depth);
    void readDefault(pugi::xml_node node);

    TranslateOptions options_;
    std::vector<std::unique_ptr<File>> files_;
    std::map<std::string, std::string> defaults_;
    std::map<std::string, pugi::xml_node> ids_;
    std::vector<pugi::xml_node> topLevel_;
    std::set<std::string> notedOnce_;
};

// The tags Mitsuba uses for plugins (objects), as opposed to properties.
bool isObjectTag(const std::string& tag);

// One plugin element (<bsdf type="...">, <shape>, ...): its properties are looked up by name,
// and finish() refuses those no lookup used (or, under --approximate, lists them as ignored).
class Plugin {
public:
    Plugin(XmlScene& scene, pugi::xml_node node);

    XmlScene& scene() const { return scene_; }
    pugi::xml_node node() const { return node_; }
    std::string tag() const { return node_.name(); }
    std::string type() const { return scene_.attribute(node_, "type"); }
    std::string id() const { return scene_.attribute(node_, "id"); }

    bool has(const std::string& name) const;
    // The property's element, for messages; the plugin's own where it is absent.
    pugi::xml_node at(const std::string& name) const;

    std::optional<double> number(const std::string& name); // <float> or <integer>
    double number(const std::string& name, double fallback) { return number(name).value_or(fallback); }
    std::optional<long long> integer(const std::string& name);
    std::optional<bool> boolean(const std::string& name);
    std::optional<std::string> string(const std::string& name);
    // <rgb>, a one-valued <spectrum> (grey) or a <float> (grey).
    std::optional<glm::dvec3> color(const std::string& name);
    std::optional<glm::dvec3> point(const std::string& name); // <point> or <vector>
    std::optional<XmlTransform> transform(const std::string& name);

    // Nested objects of `tag` (<bsdf>, <emitter>, ...) and the objects their <ref>s name,
    // whatever their name attribute; each is then used.
    std::vector<pugi::xml_node> objects(const std::string& tag);
    // The nested object or <ref> named `name` (a texture in place of a colour), if any.
    std::optional<pugi::xml_node> namedObject(const std::string& name);

    // Every property and nested object must have been used: otherwise an error (or, under
    // --approximate, a note that ppmcl ignores it).
    void finish();
    // A property whose value ppmcl renders alike whatever it is: used, with a note once.
    void ignore(const std::string& name, const std::string& why);
    // Values other than Mitsuba's default that ppmcl cannot render: refused or approximated.
    void requireDefault(const std::string& name, double fallback, const std::string& substitute);
    void requireDefault(const std::string& name, bool fallback, const std::string& substitute);
    void requireDefault(const std::string& name, const std::string& fallback, const std::string& substitute);

private:
    pugi::xml_node property(const std::string& name, const std::vector<std::string>& tags);
    std::vector<double> numbers(pugi::xml_node element, const char* attribute, size_t lo, size_t hi) const;

    XmlScene& scene_;
    pugi::xml_node node_;
    std::vector<pugi::xml_node> children_;
    std::set<size_t> used_;
};

// Numbers separated by commas or white space, as Mitsuba writes vectors; fails at `node`.
std::vector<double> parseNumbers(const XmlScene& scene, pugi::xml_node node, const std::string& text);

// Fails at `node` for an attribute other than `names` and `optional`, or one of `names` missing.
void requireAttributes(const XmlScene& scene, pugi::xml_node node, const std::vector<std::string>& names,
                       const std::vector<std::string>& optional = {});

json toJson(glm::dvec3 v);

} // namespace ppmcl::mitsuba
