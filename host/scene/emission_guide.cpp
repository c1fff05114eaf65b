#include "scene/emission_guide.h"

#include <cmath>

namespace ppmcl {
namespace {

struct Sphere {
    glm::dvec3 centre;
    double radius;
};

// Bounding spheres of the shapes whose surfaces turn photons into caustic photons.
std::vector<Sphere> specularSpheres(const Scene& scene) {
    std::vector<Sphere> spheres;
    Bounds all;
    for (const Primitive& p : scene.primitives) {
        if (scene.materials[p.material].type == MATERIAL_DIFFUSE) continue;
        Bounds box = primitiveBounds(p);
        all.grow(box);
        if (p.type == PRIMITIVE_SPHERE) spheres.push_back({glm::dvec3(p.a.x, p.a.y, p.a.z), p.a.w});
        else spheres.push_back({glm::dvec3(box.lo + box.hi) * 0.5, glm::length(glm::dvec3(box.hi - box.lo)) * 0.5});
    }
    if (spheres.size() > size_t(kMaxConesPerLight))
        spheres = {{glm::dvec3(all.lo + all.hi) * 0.5, glm::length(glm::dvec3(all.hi - all.lo)) * 0.5}};
    return spheres;
}

// Per axis: -1 or +1 where the light lies outside the geometry's slab (directions must point
// back into it), else 0; returns the fraction of the sphere of directions left.
float halfSpaceSigns(const Light& light, const Bounds& geometry, float signs[3]) {
    float fraction = 1;
    float c[3] = {light.position.x, light.position.y, light.position.z};
    for (int k = 0; k < 3; ++k) {
        signs[k] = c[k] > geometry.hi[k] ? -1.0f : c[k] < geometry.lo[k] ? 1.0f : 0.0f;
        if (signs[k] != 0) fraction *= 0.5f;
    }
    return fraction;
}

} // namespace

EmissionGuide guideEmission(const Scene& scene, const Skips& skips, double causticBoost) {
    EmissionGuide guide;
    guide.lights = scene.lights;
    Bounds geometry;
    for (const Primitive& p : scene.primitives) geometry.grow(primitiveBounds(p));
    std::vector<Sphere> specular = skips.causticGuiding && causticBoost > 1 ? specularSpheres(scene) : std::vector<Sphere>{};
    for (const Sphere& s : specular)
        guide.specularSpheres.push_back(float4{float(s.centre.x), float(s.centre.y), float(s.centre.z), float(s.radius)});
    for (Light& light : guide.lights) {
        float signs[3] = {0, 0, 0}, fraction = 1;
        if (skips.guiding && light.type == LIGHT_POINT && !geometry.empty()) fraction = halfSpaceSigns(light, geometry, signs);
        light.emissionSigns = float4{signs[0], signs[1], signs[2], fraction};
        light.uniformProbability = 1;
        light.firstCone = int(guide.cones.size());
        light.coneCount = 0;
        if (light.type != LIGHT_POINT || specular.empty()) continue;

        glm::dvec3 position(light.position.x, light.position.y, light.position.z);
        std::vector<EmissionCone> cones;
        std::vector<double> solidAngles;
        double totalSolidAngle = 0;
        bool inside = false;
        for (const Sphere& s : specular) {
            glm::dvec3 toCentre = s.centre - position;
            double distance = glm::length(toCentre);
            if (distance <= s.radius * (1 + 1e-6)) { inside = true; break; }
            double sin2 = (s.radius / distance) * (s.radius / distance);
            double oneMinusCos = sin2 / (1 + std::sqrt(1 - sin2));
            EmissionCone cone{};
            glm::dvec3 axis = toCentre / distance;
            cone.axis = float4{float(axis.x), float(axis.y), float(axis.z), 0};
            cone.oneMinusCosMax = float(oneMinusCos);
            cone.cosMax = float(1 - oneMinusCos);
            // The solid angle of the cone the kernel samples: that of the float 1 - cos.
            solidAngles.push_back(2 * M_PI * double(cone.oneMinusCosMax));
            totalSolidAngle += solidAngles.back();
            cones.push_back(cone);
        }
        // A light inside a specular shape's bounds, or cones covering half of what the light
        // sees anyway, would gain nothing: the uniform directions already find the shapes.
        double allowedSolidAngle = 4 * M_PI * fraction, coneFraction = totalSolidAngle / allowedSolidAngle;
        if (inside || coneFraction >= 0.5) continue;
        // The share s of photons sent into the cones makes their density causticBoost (K)
        // times that of the other directions: s / (1 - s) = (K - 1) f, f the cones' part of the
        // solid angle. So the extra work is bounded, (K - 1) f of the photons, however small or
        // large the shapes look from the light. Cones share in proportion to solid angle, so
        // every cone gets the same density, share / total solid angle.
        double causticShare = (causticBoost - 1) * coneFraction / (1 + (causticBoost - 1) * coneFraction);
        double cumulative = 1 - causticShare;
        for (size_t c = 0; c < cones.size(); ++c) {
            cumulative += causticShare * solidAngles[c] / totalSolidAngle;
            cones[c].selectCdf = float(cumulative);
            cones[c].density = float(causticShare / totalSolidAngle);
        }
        light.uniformProbability = float(1 - causticShare);
        light.coneCount = int(cones.size());
        guide.cones.insert(guide.cones.end(), cones.begin(), cones.end());
        guide.causticLights += 1;
    }
    return guide;
}

} // namespace ppmcl
