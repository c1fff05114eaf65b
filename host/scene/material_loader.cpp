// Materials: each named one checked field by field into the Material the kernels read
// (kernels/shared/types.h, whose meaning kernels/shared/materials.h gives).
#include <cmath>
#include <map>

#include "kernels/shared/optics.h"
#include "scene/scene_fields.h"

namespace ppmcl::scene_file {
namespace {

const char* const kMaterialTypes = "\"diffuse\", \"mirror\", \"dielectric\" (or \"glass\"), \"conductor\" or \"plastic\"";

// Complex refractive indices (eta + i k, relative to air) of the named metals, at the red,
// green and blue primaries' wavelengths (about 650, 550 and 450 nm), from Palik's measured
// spectra: the triples RGB renderers commonly use for them.
struct Metal {
    const char* name;
    glm::vec3 eta, k;
};
const Metal kMetals[] = {
    {"Au", {0.143119f, 0.374957f, 1.44248f}, {3.98316f, 2.38572f, 1.60322f}},
    {"Ag", {0.155265f, 0.116723f, 0.138342f}, {4.82835f, 3.12225f, 2.14696f}},
    {"Cu", {0.200438f, 0.924033f, 1.10221f}, {3.91295f, 2.45285f, 2.14219f}},
    {"Al", {1.65746f, 0.880369f, 0.521229f}, {9.22387f, 6.26952f, 4.837f}},
};

// "metal": a name from kMetals, or "eta" and "k" given as 3 numbers each.
void parseComplexIndex(const Field& m, Material& material) {
    if (m.has("metal") && (m.has("eta") || m.has("k"))) m["metal"].fail("either a named metal or \"eta\" and \"k\", not both");
    if (m.has("metal")) {
        std::string name = m["metal"].string();
        for (const Metal& metal : kMetals)
            if (name == metal.name) {
                material.eta = toFloat4(metal.eta, 1.0f);
                material.k = toFloat4(metal.k);
                return;
            }
        m["metal"].fail("\"Au\", \"Ag\", \"Cu\" or \"Al\"");
    }
    if (m.has("eta") != m.has("k")) m.failMissing(m.has("eta") ? "k" : "eta", "3 numbers (the complex index eta + i k)");
    if (m.has("eta")) {
        glm::vec3 eta = m["eta"].color(100), k = m["k"].color(100);
        if (!(std::min({eta.x, eta.y, eta.z}) > 0)) m["eta"].fail("3 numbers in (0, 100]");
        material.eta = toFloat4(eta, 1.0f);
        material.k = toFloat4(k);
    }
}

// Beyond a million checks per unit of u, the checks' indices stop being exact in float.
constexpr double kMaxCheckerboardScale = 1e6;

// An image texture's scale of (u, v): a number or [su, sv], each non-zero (a negative one
// mirrors) and within the checkerboard's bound, beyond which texel positions stop being exact.
glm::vec2 textureScale(const Field& field) {
    const json& value = field.value();
    bool pair = value.is_array() && value.size() == 2;
    if (!value.is_number() && !pair) field.fail("a number or an array of 2 numbers (the scale of u and of v)");
    glm::vec2 scale;
    for (int axis = 0; axis < 2; ++axis) {
        Field component = pair ? field.at(axis) : field;
        double s = component.number(-kMaxCheckerboardScale, kMaxCheckerboardScale, false, false);
        if (s == 0) component.fail("a non-zero number in [-1e6, 1e6]");
        scale[axis] = float(s);
    }
    return scale;
}

// A diffuse albedo: 3 components, {"texture": "file.png", "scale": s} (an image), or
// {"checkerboard": {"color0", "color1", "scale"}} with Mitsuba's defaults (0.4 and 0.2 grey)
// and 2 checks per unit of u and v (2 x 2 on a quad).
void parseAlbedo(const Field& albedo, Material& material, Scene& scene) {
    if (!albedo.value().is_object()) {
        material.color = toFloat4(albedo.color(1));
        return;
    }
    albedo.requireObject({"checkerboard", "texture", "scale"});
    if (albedo.has("texture") && albedo.has("checkerboard")) albedo["texture"].fail("either a texture or a checkerboard, not both");
    if (albedo.has("texture")) {
        material.texture = TEXTURE_IMAGE;
        material.image = loadTextureImage(scene, albedo["texture"]);
        material.color = float4{0.5f, 0.5f, 0.5f, 0}; // only where a kernel reads no textures: never
        glm::vec2 scale = albedo.has("scale") ? textureScale(albedo["scale"]) : glm::vec2(1);
        material.color1 = float4{scale.x, scale.y, 0, 0};
        return;
    }
    if (albedo.has("scale")) albedo["scale"].fail("a scale beside \"texture\" (a checkerboard's goes inside \"checkerboard\")");
    if (!albedo.has("checkerboard"))
        albedo.failMissing("checkerboard", "an object with color0, color1 and scale (or \"texture\": an image file)");
    Field checkerboard = albedo["checkerboard"];
    checkerboard.requireObject({"color0", "color1", "scale"});
    material.texture = TEXTURE_CHECKERBOARD;
    material.color = toFloat4(checkerboard.has("color0") ? checkerboard["color0"].color(1) : glm::vec3(0.4f));
    double scale = 2;
    if (checkerboard.has("scale")) {
        Field field = checkerboard["scale"];
        scale = field.positive();
        if (scale > kMaxCheckerboardScale) field.fail("a number in (0, 1e6]");
    }
    material.color1 = toFloat4(checkerboard.has("color1") ? checkerboard["color1"].color(1) : glm::vec3(0.2f), float(scale));
}

// 1 / (ior^2 (1 - Fdr)) of a plastic coat, Fdr = integral of F(mu) 2 mu dmu over the
// cosines mu of light inside meeting it (total internal reflection included), by the
// midpoint rule in double over the kernels' own Fresnel term: exactly what makes a white
// plastic conserve energy in materials.h, where a fitted Fdr would leave it off by its fit.
double plasticDiffuseNormalisation(float ior) {
    const int steps = 1 << 16;
    double sum = 0;
    for (int i = 0; i < steps; ++i) {
        double mu = (i + 0.5) / steps;
        float cosTransmitted;
        sum += fresnelDielectric(float(mu), ior, &cosTransmitted) * 2 * mu;
    }
    double insideReflectance = sum / steps;
    return 1 / (double(ior) * ior * (1 - insideReflectance));
}

} // namespace

void parseMaterials(const Field& materials, Scene& scene, std::map<std::string, int>& index) {
    if (!materials.value().is_object() || materials.value().empty())
        materials.fail("an object of named materials");
    for (auto it = materials.value().begin(); it != materials.value().end(); ++it) {
        Field m = materials[it.key().c_str()];
        if (!m.value().is_object()) m.fail("an object");
        if (!m.has("type")) m.failMissing("type", kMaterialTypes);
        std::string type = m["type"].string();
        Material material{};
        auto reflectance = [&] { return toFloat4(m.has("reflectance") ? m["reflectance"].color(1) : glm::vec3(1)); };
        auto roughness = [&] { return m.has("roughness") ? float(m["roughness"].number(0, 1, false, false)) : 0.0f; };
        if (type == "diffuse") {
            m.requireObject({"type", "albedo"});
            if (!m.has("albedo")) m.failMissing("albedo", "3 components in [0, 1], or {\"checkerboard\": {...}}");
            material.type = MATERIAL_DIFFUSE;
            parseAlbedo(m["albedo"], material, scene);
        } else if (type == "mirror") {
            m.requireObject({"type", "reflectance"});
            material.type = MATERIAL_MIRROR;
            material.color = reflectance();
        } else if (type == "dielectric" || type == "glass") {
            m.requireObject({"type", "ior", "tint", "roughness"});
            material.type = MATERIAL_DIELECTRIC;
            material.ior = m.has("ior") ? float(m["ior"].number(0, 10, true, false)) : 1.5f;
            material.color = toFloat4(m.has("tint") ? m["tint"].color(1) : glm::vec3(1));
            material.roughness = roughness();
        } else if (type == "conductor") {
            m.requireObject({"type", "reflectance", "roughness", "metal", "eta", "k"});
            material.color = reflectance();
            material.roughness = roughness();
            parseComplexIndex(m, material);
            // A smooth conductor is the mirror: the kernels' mirror path serves it, and only
            // rough ones need microfacet code.
            material.type = material.roughness > 0 ? MATERIAL_CONDUCTOR : MATERIAL_MIRROR;
        } else if (type == "plastic") {
            m.requireObject({"type", "albedo", "ior", "specular_reflectance"});
            if (!m.has("albedo")) m.failMissing("albedo", "3 components in [0, 1], or {\"checkerboard\": {...}}");
            material.type = MATERIAL_PLASTIC;
            parseAlbedo(m["albedo"], material, scene);
            // Mitsuba's default: polypropylene (1.49) in air (1.000277).
            material.ior = m.has("ior") ? float(m["ior"].number(0, 10, true, false)) : float(1.49 / 1.000277);
            glm::vec3 specular = m.has("specular_reflectance") ? m["specular_reflectance"].color(1) : glm::vec3(1);
            material.coat = toFloat4(specular, float(plasticDiffuseNormalisation(material.ior)));
        } else {
            m["type"].fail(kMaterialTypes);
        }
        index[it.key()] = int(scene.materials.size());
        scene.materialNames.push_back(it.key());
        scene.materials.push_back(material);
    }
}

} // namespace ppmcl::scene_file
