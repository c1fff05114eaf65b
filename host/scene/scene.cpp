#include "scene/scene.h"

#include <algorithm>
#include <cmath>

namespace ppmcl {

const char* toString(UpdateRule rule) { return rule == UpdateRule::PerPhoton ? "photon" : "batch"; }
const char* toString(CountingRule rule) { return rule == CountingRule::Alpha ? "alpha" : "unit"; }
const char* toString(DirectLight mode) { return mode == DirectLight::Photons ? "photons" : "rays"; }

bool Scene::hasPrimitive(int type) const {
    return std::any_of(primitives.begin(), primitives.end(), [&](const Primitive& p) { return p.type == type; });
}
bool Scene::hasMaterial(int type) const {
    // Only materials some primitive uses count: an unused glass needs no glass code.
    return std::any_of(primitives.begin(), primitives.end(),
                       [&](const Primitive& p) { return materials[p.material].type == type; });
}
bool Scene::hasLight(int type) const {
    return std::any_of(lights.begin(), lights.end(), [&](const Light& l) { return l.type == type; });
}
int Scene::triangleCount() const {
    return (int)std::count_if(primitives.begin(), primitives.end(),
                              [](const Primitive& p) { return p.type == PRIMITIVE_TRIANGLE; });
}

bool Scene::canInterreflect() const {
    if (hasMaterial(MATERIAL_MIRROR) || hasMaterial(MATERIAL_GLASS) || hasPrimitive(PRIMITIVE_SPHERE)) return true;
    if (primitives.empty()) return false;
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
    camera.width = spec.width;
    camera.height = spec.height;
    return camera;
}

std::vector<Light> guidedLights(const Scene& scene, bool enabled) {
    std::vector<Light> lights = scene.lights;
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (const Primitive& p : scene.primitives) {
        glm::vec3 a(p.a.x, p.a.y, p.a.z);
        auto grow = [&](glm::vec3 q) { lo = glm::min(lo, q); hi = glm::max(hi, q); };
        if (p.type == PRIMITIVE_SPHERE) {
            grow(a - glm::vec3(p.a.w));
            grow(a + glm::vec3(p.a.w));
        } else {
            glm::vec3 e1(p.edge1.x, p.edge1.y, p.edge1.z), e2(p.edge2.x, p.edge2.y, p.edge2.z);
            grow(a); grow(a + e1); grow(a + e2); grow(a + e1 + e2);
        }
    }
    for (Light& light : lights) {
        float signs[3] = {0, 0, 0}, fraction = 1;
        glm::vec3 c(light.position.x, light.position.y, light.position.z);
        if (enabled && light.type == LIGHT_POINT)
            for (int k = 0; k < 3; ++k) {
                if (c[k] > hi[k]) signs[k] = -1;
                if (c[k] < lo[k]) signs[k] = 1;
                if (signs[k] != 0) fraction *= 0.5f;
            }
        light.emissionSigns = float4{signs[0], signs[1], signs[2], fraction};
    }
    return lights;
}

void finalizeScene(Scene& scene) {
    // A light without power emits no photon; keeping it would only give it probability 0.
    scene.lights.erase(std::remove_if(scene.lights.begin(), scene.lights.end(),
                                      [](const Light& l) { return l.power.x + l.power.y + l.power.z <= 0; }),
                       scene.lights.end());
    double total = 0;
    for (const Light& light : scene.lights) total += (light.power.x + light.power.y + light.power.z) / 3.0;
    double cumulative = 0;
    for (Light& light : scene.lights) {
        double share = (light.power.x + light.power.y + light.power.z) / 3.0 / total;
        cumulative += share;
        light.selectProbability = float(share);
        light.selectCdf = float(cumulative);
    }
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    auto grow = [&](glm::vec3 p) { lo = glm::min(lo, p); hi = glm::max(hi, p); };
    for (const Primitive& p : scene.primitives) {
        glm::vec3 a(p.a.x, p.a.y, p.a.z);
        if (p.type == PRIMITIVE_SPHERE) {
            grow(a - glm::vec3(p.a.w));
            grow(a + glm::vec3(p.a.w));
        } else {
            glm::vec3 e1(p.edge1.x, p.edge1.y, p.edge1.z), e2(p.edge2.x, p.edge2.y, p.edge2.z);
            grow(a); grow(a + e1); grow(a + e2);
            if (p.type == PRIMITIVE_QUAD) grow(a + e1 + e2);
        }
    }
    for (const Light& l : scene.lights) {
        glm::vec3 c(l.position.x, l.position.y, l.position.z);
        float r = l.type == LIGHT_SPHERE ? l.position.w : 0.0f;
        grow(c - glm::vec3(r));
        grow(c + glm::vec3(r));
    }
    scene.boundsLo = lo;
    scene.boundsHi = hi;
    for (Light& light : scene.lights) light.emissionSigns = float4{0, 0, 0, 1};
}

} // namespace ppmcl
