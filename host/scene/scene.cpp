#include "scene/scene.h"

#include "kernels/shared/materials.h"
#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ppmcl {

const char* toString(UpdateRule rule) { return rule == UpdateRule::PerPhoton ? "photon" : "batch"; }
const char* toString(CountingRule rule) { return rule == CountingRule::Alpha ? "alpha" : "unit"; }
const char* toString(DirectLight mode) { return mode == DirectLight::Photons ? "photons" : "rays"; }
const char* toString(EyeMode mode) { return mode == EyeMode::Fixed ? "fixed" : "stochastic"; }

uint64_t resolvedBatch(const RenderSettings& settings, int width, int height) {
    if (settings.batch > 0) return settings.batch;
    if (settings.eye == EyeMode::Fixed) return 1'000'000;
    return std::clamp<uint64_t>(uint64_t(std::llround(kPhotonsPerPixel * double(width) * double(height))), 1024, uint64_t(1) << 28);
}

std::string describeInitialRadius(const RenderSettings& settings) {
    char text[64];
    if (settings.initialRadius > 0) std::snprintf(text, sizeof text, "%g", settings.initialRadius);
    else std::snprintf(text, sizeof text, "auto (%g pixel footprints)", settings.radiusFootprints);
    return text;
}

bool Scene::hasPrimitive(int type) const {
    return std::any_of(primitives.begin(), primitives.end(), [&](const Primitive& p) { return p.type == type; });
}
bool Scene::hasMaterial(int type) const {
    // Only materials some primitive uses count: an unused glass needs no glass code.
    return std::any_of(primitives.begin(), primitives.end(),
                       [&](const Primitive& p) { return materials[p.material].type == type; });
}
bool Scene::hasTexture() const {
    return std::any_of(primitives.begin(), primitives.end(),
                       [&](const Primitive& p) { return materials[p.material].texture != TEXTURE_NONE; });
}
bool isBlackDiffuse(const Material& m) {
    auto black = [](const float4& c) { return c.x == 0 && c.y == 0 && c.z == 0; };
    return m.type == MATERIAL_DIFFUSE && black(m.color) && (m.texture == TEXTURE_NONE || black(m.color1));
}
bool Scene::hasLight(int type) const {
    return std::any_of(lights.begin(), lights.end(), [&](const Light& l) { return l.type == type; });
}
int Scene::triangleCount() const {
    size_t count = 0;
    for (const Primitive& p : primitives)
        count += p.type == PRIMITIVE_TRIANGLE ? 1 : p.type == PRIMITIVE_INSTANCE ? instancedMeshes[size_t(instances[size_t(p.attributes)].mesh)].triangles.size() : 0;
    return int(std::min<size_t>(count, size_t(INT32_MAX)));
}
size_t Scene::storedTriangleCount() const {
    size_t count = size_t(std::count_if(primitives.begin(), primitives.end(), [](const Primitive& p) { return p.type == PRIMITIVE_TRIANGLE; }));
    for (const InstancedMesh& mesh : instancedMeshes) count += mesh.triangles.size();
    return count;
}
bool Scene::hasSmoothShading() const {
    auto smooth = [](const Primitive& p) { return (p.attributes & PRIMITIVE_SMOOTH) != 0 && p.type == PRIMITIVE_TRIANGLE; };
    return std::any_of(primitives.begin(), primitives.end(), smooth) ||
           std::any_of(instancedMeshes.begin(), instancedMeshes.end(),
                       [&](const InstancedMesh& m) { return std::any_of(m.triangles.begin(), m.triangles.end(), smooth); });
}

bool Scene::hasEmittingShape() const {
    return std::any_of(lights.begin(), lights.end(), [](const Light& l) { return l.isShape != 0; });
}

bool Scene::hasAreaLight() const {
    bool sunDisc = std::any_of(lights.begin(), lights.end(), [](const Light& l) { return l.type == LIGHT_DIRECTIONAL && l.edge2.x > 0; });
    return sunDisc || hasLight(LIGHT_SPHERE) || hasLight(LIGHT_QUAD) || hasLight(LIGHT_MESH) || hasLight(LIGHT_ENVIRONMENT);
}

bool Scene::canInterreflect() const {
    if (std::any_of(primitives.begin(), primitives.end(),
                    [&](const Primitive& p) { return materialMakesCaustics(&materials[p.material]); }))
        return true;
    if (primitives.empty()) return false;
    if (hasPrimitive(PRIMITIVE_INSTANCE)) return true; // a mesh placed anywhere: assumed to see the rest
    if (hasPrimitive(PRIMITIVE_SPHERE)) {
        // A lone sphere lit from outside is convex to every photon: its outside cannot see
        // itself. Lit from inside, its inside lights itself.
        if (primitives.size() > 1) return true;
        glm::dvec3 centre(primitives[0].a.x, primitives[0].a.y, primitives[0].a.z);
        double radius = primitives[0].a.w;
        return std::any_of(lights.begin(), lights.end(), [&](const Light& l) {
            double reach = l.type == LIGHT_SPHERE ? l.position.w : 0.0;
            return glm::length(glm::dvec3(l.position.x, l.position.y, l.position.z) - centre) <= radius + reach;
        });
    }
    auto vec = [](float4 v) { return glm::dvec3(v.x, v.y, v.z); };
    glm::dvec3 normal = glm::normalize(glm::cross(vec(primitives[0].edge1), vec(primitives[0].edge2)));
    double offset = glm::dot(normal, vec(primitives[0].a));
    for (const Primitive& p : primitives) {
        glm::dvec3 n = glm::normalize(glm::cross(vec(p.edge1), vec(p.edge2)));
        double scale = std::max(1.0, std::fabs(offset));
        if (std::fabs(std::fabs(glm::dot(n, normal)) - 1) > 1e-9 || std::fabs(glm::dot(normal, vec(p.a)) - offset) > 1e-6 * scale)
            return true;
    }
    return false;
}

static float4 toFloat4(glm::vec3 v, float w = 0) { return float4{v.x, v.y, v.z, w}; }

Camera makeCamera(const CameraSpec& spec) {
    glm::vec3 forward = glm::normalize(spec.lookAt - spec.eye);
    glm::vec3 right = glm::normalize(glm::cross(forward, spec.up));
    glm::vec3 up = glm::cross(right, forward);
    float tanHalf = std::tan(glm::radians(spec.fovY) * 0.5f);
    float aspect = float(spec.width) / float(spec.height);
    Camera camera{};
    camera.eye = toFloat4(spec.eye);
    camera.forward = toFloat4(forward);
    camera.right = toFloat4(right * (tanHalf * aspect));
    camera.up = toFloat4(up * tanHalf);
    camera.lensRight = toFloat4(right);
    camera.lensUp = toFloat4(up);
    camera.width = spec.width;
    camera.height = spec.height;
    camera.filter = spec.filter;
    camera.apertureRadius = spec.apertureRadius;
    // In double: eye and lookAt may be 2e15 apart in each coordinate.
    camera.focusDistance = spec.focusDistance > 0 ? spec.focusDistance
                                                  : float(glm::length(glm::dvec3(spec.lookAt) - glm::dvec3(spec.eye)));
    return camera;
}

Bounds primitiveBounds(const Primitive& p) {
    Bounds box;
    glm::vec3 a(p.a.x, p.a.y, p.a.z);
    if (p.type == PRIMITIVE_SPHERE) {
        box.grow(a - glm::vec3(p.a.w));
        box.grow(a + glm::vec3(p.a.w));
    } else if (p.type == PRIMITIVE_INSTANCE) {
        box.grow(a);
        box.grow(glm::vec3(p.edge1.x, p.edge1.y, p.edge1.z));
    } else {
        glm::vec3 e1(p.edge1.x, p.edge1.y, p.edge1.z), e2(p.edge2.x, p.edge2.y, p.edge2.z);
        box.grow(a);
        box.grow(a + e1);
        box.grow(a + e2);
        if (p.type == PRIMITIVE_QUAD) box.grow(a + e1 + e2);
    }
    return box;
}

void selectLightsByWeight(std::vector<Light>& lights, const std::vector<double>& weights) {
    double total = 0;
    for (double w : weights) total += w;
    if (!(total > 0)) return;
    double cumulative = 0;
    for (size_t i = 0; i < lights.size(); ++i) {
        cumulative += weights[i] / total;
        lights[i].selectProbability = float(weights[i] / total);
        lights[i].selectCdf = float(cumulative);
    }
}

Sphere geometryBoundingSphere(const std::vector<Primitive>& primitives) {
    Bounds geometry;
    for (const Primitive& p : primitives) geometry.grow(primitiveBounds(p));
    if (geometry.empty()) return {glm::dvec3(0), 0};
    return {glm::dvec3(geometry.lo + geometry.hi) * 0.5, glm::length(glm::dvec3(geometry.hi - geometry.lo)) * 0.5 * (1 + 1e-5)};
}

bool isDistantLight(const Light& l) { return l.type == LIGHT_DIRECTIONAL || l.type == LIGHT_ENVIRONMENT; }

float4 sphereOf(const Sphere& s) { return float4{float(s.centre.x), float(s.centre.y), float(s.centre.z), float(s.radius)}; }

void finalizeScene(Scene& scene) {
    // A directional light's photons leave a disc covering the scene: its power is E pi R^2.
    Sphere bounding = geometryBoundingSphere(scene.primitives);
    // An environment's, uniform directions into the same disc: L 4 pi (pi R^2).
    for (Light& l : scene.lights) {
        double disc = M_PI * bounding.radius * bounding.radius;
        // A sun's disc outgrows the scene's by edge2.y (shared/lights.h).
        double sunScale = l.type == LIGHT_DIRECTIONAL && l.edge2.x > 0 ? double(l.edge2.y) * l.edge2.y : 1;
        double scale = l.type == LIGHT_DIRECTIONAL ? disc * sunScale : l.type == LIGHT_ENVIRONMENT ? 4 * M_PI * disc : 0;
        // An environment image's integral over the sphere (edge1, shared/environment.h) replaces 4 pi L.
        const float4& perArea = l.type == LIGHT_ENVIRONMENT && l.image >= 0 ? l.edge1 : l.radiance;
        if (l.type == LIGHT_ENVIRONMENT && l.image >= 0) scale = disc;
        if (scale > 0) l.power = float4{float(perArea.x * scale), float(perArea.y * scale), float(perArea.z * scale), 0};
    }
    // A light without power emits no photon; keeping it would only give it probability 0.
    // Emitting shapes name their light by index, so the indices that remain are renumbered.
    std::vector<int> renumbered(scene.lights.size(), 0);
    std::vector<Light> kept;
    for (size_t i = 0; i < scene.lights.size(); ++i) {
        const Light& l = scene.lights[i];
        if (l.power.x + l.power.y + l.power.z <= 0) continue;
        kept.push_back(l);
        renumbered[i] = int(kept.size()); // 1 + the new index
    }
    scene.lights.swap(kept);
    for (Primitive& p : scene.primitives)
        if (p.emitter > 0) p.emitter = renumbered[size_t(p.emitter - 1)];
    std::vector<double> powers;
    for (const Light& light : scene.lights) powers.push_back((double(light.power.x) + light.power.y + light.power.z) / 3);
    selectLightsByWeight(scene.lights, powers);
    Bounds bounds;
    for (const Primitive& p : scene.primitives) bounds.grow(primitiveBounds(p));
    for (const Light& l : scene.lights) {
        if (isDistantLight(l)) continue; // from infinitely far: no position
        glm::vec3 c(l.position.x, l.position.y, l.position.z);
        float r = l.type == LIGHT_SPHERE ? l.position.w : 0.0f;
        bounds.grow(c - glm::vec3(r));
        bounds.grow(c + glm::vec3(r));
    }
    scene.boundsLo = bounds.lo;
    scene.boundsHi = bounds.hi;
    for (Light& light : scene.lights) {
        light.emissionSigns = float4{0, 0, 0, 1};
        light.sceneSphere = isDistantLight(light) ? sphereOf(bounding) : float4{0, 0, 0, 0};
        light.sceneCone = -1;
        light.uniformProbability = 1;
        light.coneCount = 0;
    }
}

} // namespace ppmcl
