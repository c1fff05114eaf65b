// BSDFs (diffuse, dielectric, roughdielectric, thindielectric, conductor, roughconductor,
// plastic, roughplastic, twosided) and their textures (checkerboard, bitmap) onto ppmcl's materials.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "scene/mitsuba/translation.h"

namespace ppmcl::mitsuba {
namespace {

// Mitsuba's named indices of refraction (its ior.h: Hecht's Optics, at about 589 nm).
struct NamedIor {
    const char* name;
    double value;
};
const NamedIor kIors[] = {
    {"vacuum", 1.0},          {"helium", 1.000036},         {"hydrogen", 1.000132},  {"air", 1.000277},
    {"carbon dioxide", 1.00045}, {"water", 1.3330},         {"acetone", 1.36},       {"ethanol", 1.361},
    {"carbon tetrachloride", 1.461}, {"glycerol", 1.4729},  {"benzene", 1.501},      {"silicone oil", 1.52045},
    {"bromine", 1.661},       {"water ice", 1.31},          {"fused quartz", 1.458}, {"pyrex", 1.470},
    {"acrylic glass", 1.49},  {"polypropylene", 1.49},      {"bk7", 1.5046},         {"sodium chloride", 1.544},
    {"amber", 1.55},          {"pet", 1.5750},              {"diamond", 2.419},
};

// A number, or one of Mitsuba's names (case-insensitive, as Mitsuba looks them up).
double ior(Plugin& bsdf, const std::string& name, const char* fallback) {
    std::string text = fallback;
    if (bsdf.has(name)) {
        pugi::xml_node element = bsdf.at(name);
        if (std::string(element.name()) != "string") return *bsdf.number(name);
        text = *bsdf.string(name);
    }
    std::string lower = text;
    for (char& c : lower) c = char(std::tolower((unsigned char)c));
    for (const NamedIor& entry : kIors)
        if (lower == entry.name) return entry.value;
    std::string list;
    for (const NamedIor& entry : kIors) list += std::string(list.empty() ? "" : ", ") + entry.name;
    bsdf.scene().fail(bsdf.at(name), "unknown index of refraction \"" + text + "\"; expected a number or one of " + list);
}

// ppmcl's ior is the inside's over the outside's.
double relativeIor(Plugin& bsdf, const char* interior) {
    return ior(bsdf, "int_ior", interior) / ior(bsdf, "ext_ior", "air");
}

// The GGX alpha of a rough BSDF: Mitsuba's default distribution is Beckmann, which ppmcl has not.
double roughness(Plugin& bsdf) {
    XmlScene& xml = bsdf.scene();
    std::string distribution = bsdf.string("distribution").value_or("beckmann");
    if (distribution != "ggx" && distribution != "beckmann") xml.fail(bsdf.at("distribution"), "expected distribution ggx or beckmann");
    if (distribution == "beckmann")
        xml.approximate(bsdf.at("distribution"), "the Beckmann distribution (Mitsuba's default for rough BSDFs): ppmcl's microfacets are GGX",
                        "GGX of the same alpha");
    double alpha = bsdf.number("alpha", 0.1);
    if (bsdf.has("alpha_u") || bsdf.has("alpha_v")) {
        if (bsdf.has("alpha")) xml.fail(bsdf.at("alpha"), "both alpha and alpha_u/alpha_v; expected one");
        double u = bsdf.number("alpha_u", 0.1), v = bsdf.number("alpha_v", 0.1);
        alpha = u;
        if (u != v) {
            std::ostringstream what;
            what << "anisotropic roughness alpha_u " << u << " != alpha_v " << v << ": ppmcl's is isotropic";
            xml.approximate(bsdf.at("alpha_u"), what.str(), "alpha " + std::to_string(std::sqrt(u * v)) + " (their geometric mean)");
            alpha = std::sqrt(u * v);
        }
    }
    bsdf.requireDefault("sample_visible", true, "sampling of visible normals");
    return alpha;
}

// The checkerboard's to_uv: a uniform scale k gives ppmcl's scale 2 k (checks per unit of u and v).
double checkerboardScale(Plugin& texture) {
    XmlScene& xml = texture.scene();
    std::optional<XmlTransform> toUv = texture.transform("to_uv");
    if (!toUv) return 2;
    const glm::dmat4& m = toUv->matrix;
    bool scaleOnly = m[0][1] == 0 && m[1][0] == 0 && m[3][0] == 0 && m[3][1] == 0 && m[0][0] == m[1][1] && m[0][0] > 0;
    if (!scaleOnly) {
        xml.approximate(texture.at("to_uv"), "a to_uv other than one uniform positive scale: ppmcl's checkerboard only scales",
                        "its x scale");
        return 2 * std::fabs(m[0][0]);
    }
    return 2 * m[0][0];
}

// A bitmap's lookup as ppmcl's image scale: Mitsuba reads the image at to_uv(u, v) with v = 0
// at its top row, ppmcl with v = 0 at its bottom row, so v's scale changes sign (the shapes
// carry Mitsuba's own texture coordinates; the 1 of 1 - v vanishes as the image repeats). A
// to_uv of scales alone, each non-zero; anything else is approximated by its diagonal.
std::vector<double> bitmapScale(Plugin& texture) {
    std::optional<XmlTransform> toUv = texture.transform("to_uv");
    if (!toUv) return {1, -1};
    const glm::dmat4& m = toUv->matrix;
    bool scaleOnly = m[0][1] == 0 && m[1][0] == 0 && m[3][0] == 0 && m[3][1] == 0 && m[0][0] != 0 && m[1][1] != 0;
    if (!scaleOnly) {
        texture.scene().approximate(texture.at("to_uv"), "a bitmap's to_uv other than a scale of u and v: ppmcl's image textures only scale",
                                    "its diagonal");
        return {m[0][0] != 0 ? m[0][0] : 1, m[1][1] != 0 ? -m[1][1] : -1};
    }
    return {m[0][0], -m[1][1]};
}

json texture(Translation& t, pugi::xml_node node) {
    Plugin tex(t.xml, node);
    json out;
    if (tex.type() == "checkerboard") {
        json checkerboard = json::object();
        for (const char* name : {"color0", "color1"})
            if (std::optional<glm::dvec3> c = tex.color(name)) checkerboard[name] = toJson(*c);
        checkerboard["scale"] = checkerboardScale(tex);
        out = {{"checkerboard", checkerboard}};
    } else if (tex.type() == "bitmap") {
        std::optional<std::string> file = tex.string("filename");
        if (!file) t.xml.fail(node, "missing filename");
        out = {{"texture", *file}, {"scale", bitmapScale(tex)}};
        tex.requireDefault("filter_type", std::string("bilinear"), "bilinear");
        tex.requireDefault("wrap_mode", std::string("repeat"), "repeat");
        tex.requireDefault("raw", false, "sRGB decoding");
    } else {
        t.xml.approximate(node, "texture type " + tex.type() + ": ppmcl has checkerboard and bitmap", "grey 0.5");
        tex.finish();
        return toJson(glm::dvec3(0.5));
    }
    tex.finish();
    return out;
}

// A colour, or a texture in its place (ppmcl's albedo forms).
json albedo(Translation& t, Plugin& bsdf, const std::string& name, double fallback) {
    if (std::optional<pugi::xml_node> nested = bsdf.namedObject(name)) {
        if (std::string(nested->name()) != "texture") t.xml.fail(*nested, "expected " + name + " as a colour or a <texture>");
        return texture(t, *nested);
    }
    return toJson(bsdf.color(name).value_or(glm::dvec3(fallback)));
}

void requireUnitSpecular(Plugin& bsdf, const char* name) {
    if (std::optional<glm::dvec3> c = bsdf.color(name))
        if (*c != glm::dvec3(1))
            bsdf.scene().approximate(bsdf.at(name), std::string(name) + " other than 1: ppmcl's material has no such factor", "1");
}

// Mitsuba's named conductors that ppmcl has as "metal"; "none" is a perfect mirror.
json conductor(Translation& t, Plugin& bsdf) {
    json out = {{"type", "conductor"}};
    if (std::optional<glm::dvec3> reflectance = bsdf.color("specular_reflectance")) out["reflectance"] = toJson(*reflectance);
    std::string material = bsdf.string("material").value_or("none");
    bool indexGiven = bsdf.has("eta") || bsdf.has("k");
    if (indexGiven && material != "none") t.xml.fail(bsdf.at("material"), "both material and eta/k; expected one (as Mitsuba)");
    if (indexGiven) {
        // Mitsuba's defaults where one is given: eta 0, k 1.
        glm::dvec3 eta = bsdf.color("eta").value_or(glm::dvec3(0)), k = bsdf.color("k").value_or(glm::dvec3(1));
        if (!(std::min({eta.x, eta.y, eta.z}) > 0)) {
            t.xml.approximate(bsdf.at("eta"), "eta of 0: ppmcl's complex index needs eta > 0", "eta 1e-4");
            eta = glm::max(eta, glm::dvec3(1e-4));
        }
        out["eta"] = toJson(eta);
        out["k"] = toJson(k);
    } else if (material == "Au" || material == "Ag" || material == "Cu" || material == "Al") {
        out["metal"] = material; // ppmcl's RGB triples of the same measurements (docs/mitsuba-xml.md)
    } else if (material != "none") {
        t.xml.approximate(bsdf.at("material"), "conductor material \"" + material + "\": ppmcl names Au, Ag, Cu and Al",
                          "a conductor of its specular_reflectance without Fresnel term");
    }
    return out;
}

json translate(Translation& t, pugi::xml_node node, std::string& noteForTwosided, bool insideTwosided = false) {
    Plugin bsdf(t.xml, node);
    std::string type = bsdf.type();
    json out;
    if (type == "diffuse") {
        out = {{"type", "diffuse"}, {"albedo", albedo(t, bsdf, "reflectance", 0.5)}};
        if (!insideTwosided)
            t.xml.noteOnce("one-sided diffuse", node, "Mitsuba's diffuse without <twosided> is black from behind; ppmcl's reflects on both sides");
    } else if (type == "dielectric" || type == "roughdielectric" || type == "thindielectric") {
        if (type == "thindielectric")
            t.xml.approximate(node, "thindielectric (a sheet without thickness): ppmcl's glass refracts at every surface",
                              "dielectric of the same index");
        out = {{"type", "dielectric"}, {"ior", relativeIor(bsdf, "bk7")}};
        requireUnitSpecular(bsdf, "specular_reflectance");
        if (std::optional<glm::dvec3> tint = bsdf.color("specular_transmittance")) out["tint"] = toJson(*tint);
        if (type == "roughdielectric") out["roughness"] = roughness(bsdf);
    } else if (type == "conductor" || type == "roughconductor") {
        out = conductor(t, bsdf);
        if (type == "roughconductor") out["roughness"] = roughness(bsdf);
    } else if (type == "plastic" || type == "roughplastic") {
        out = {{"type", "plastic"}, {"albedo", albedo(t, bsdf, "diffuse_reflectance", 0.5)}, {"ior", relativeIor(bsdf, "polypropylene")}};
        // The coat's mirror reflection scaled, as ppmcl's field of the same name.
        if (std::optional<glm::dvec3> specular = bsdf.color("specular_reflectance")) out["specular_reflectance"] = toJson(*specular);
        bsdf.requireDefault("nonlinear", false, "linear (no internal scattering)");
        // ppmcl's plastic is smooth: a rough coat would need Mitsuba's precomputed tables.
        if (type == "roughplastic") {
            roughness(bsdf); // read, so its parameters count as understood
            t.xml.approximate(node, "BSDF type roughplastic: ppmcl's plastic has a smooth coat", "a smooth plastic");
        }
    } else if (type == "twosided") {
        // One level only: nested twosideds (or one reached again through <ref>) would recurse without end.
        if (insideTwosided) t.xml.fail(node, "a <twosided> inside a <twosided>; expected a one-sided BSDF inside it");
        std::vector<pugi::xml_node> nested = bsdf.objects("bsdf");
        if (nested.empty()) t.xml.fail(node, "expected a nested <bsdf>");
        if (nested.size() > 1)
            t.xml.approximate(nested[1], "a second BSDF for the back: ppmcl's materials are the same on both sides", "the front's");
        std::string ignored;
        out = translate(t, nested[0], ignored, true);
        // ppmcl's diffuse (and the plastic's diffuse base) is two-sided already; say what else it wraps.
        if (out["type"] != "diffuse") noteForTwosided = "<twosided> around a " + out["type"].get<std::string>() + ": ppmcl renders it as it is";
    } else {
        t.xml.approximate(node, "BSDF type " + type + ": ppmcl has diffuse, dielectric, conductor and plastic",
                          "diffuse of albedo 0.5");
        out = {{"type", "diffuse"}, {"albedo", toJson(glm::dvec3(0.5))}};
        bsdf.finish();
        return out;
    }
    bsdf.finish();
    return out;
}

} // namespace

std::string translateBsdf(Translation& t, pugi::xml_node node) {
    auto known = t.materialNames.find(node.internal_object());
    if (known != t.materialNames.end()) return known->second;
    std::string twosidedNote;
    json material = translate(t, node, twosidedNote);
    if (!twosidedNote.empty()) t.xml.note(node, twosidedNote);
    // An id names the material; an unnamed BSDF is named by where it is.
    std::string name = t.xml.attribute(node, "id");
    if (name.empty()) {
        std::string where = t.xml.where(node);
        name = "bsdf at " + std::filesystem::path(where.substr(0, where.find(": <"))).filename().string();
    }
    t.scene["materials"][name] = material;
    t.materialNames[node.internal_object()] = name;
    return name;
}

} // namespace ppmcl::mitsuba
