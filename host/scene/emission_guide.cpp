#include "scene/emission_guide.h"

#include "kernels/shared/materials.h"
#include <algorithm>
#include <cmath>

namespace ppmcl {
namespace {

// Bounding spheres of the shapes whose surfaces turn photons into caustic photons.
std::vector<Sphere> specularSpheres(const Scene& scene) {
    std::vector<Sphere> spheres;
    Bounds all;
    for (const Primitive& p : scene.primitives) {
        if (!materialMakesCaustics(&scene.materials[p.material])) continue;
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

// The cone of directions from `position` toward a sphere, its 1 - cos computed without
// cancellation (a far sphere's is under float's epsilon).
EmissionCone coneToward(glm::dvec3 position, const Sphere& s) {
    glm::dvec3 toCentre = s.centre - position;
    double distance = glm::length(toCentre);
    double sin2 = (s.radius / distance) * (s.radius / distance);
    double oneMinusCos = sin2 / (1 + std::sqrt(1 - sin2));
    EmissionCone cone{};
    glm::dvec3 axis = toCentre / distance;
    cone.axis = float4{float(axis.x), float(axis.y), float(axis.z), 0};
    cone.centre = float4{float(s.centre.x), float(s.centre.y), float(s.centre.z), float(distance)};
    cone.oneMinusCosMax = float(oneMinusCos);
    cone.cosMax = float(1 - oneMinusCos);
    return cone;
}

// The solid angle of the cone the kernel samples: that of the float 1 - cos.
double solidAngle(const EmissionCone& cone) { return 2 * M_PI * double(cone.oneMinusCosMax); }

} // namespace

double EmissionGuide::skippedDirections(const Light& light) const {
    if (light.sceneCone >= 0) return 1 - solidAngle(cones[size_t(light.sceneCone)]) / (4 * M_PI);
    return 1 - light.emissionSigns.w;
}

EmissionGuide guideEmission(const Scene& scene, const Skips& skips, double causticBoost) {
    EmissionGuide guide;
    guide.lights = scene.lights;
    double brightest = 0;
    for (const Light& light : guide.lights)
        brightest = std::max({brightest, double(light.power.x), double(light.power.y), double(light.power.z)});
    guide.powerUnit = brightest > 0 ? brightest : 1;
    for (Light& light : guide.lights) {
        auto scaled = [&](float4 v) { return float4{float(v.x / guide.powerUnit), float(v.y / guide.powerUnit), float(v.z / guide.powerUnit), v.w}; };
        light.power = scaled(light.power);
        light.radiance = scaled(light.radiance);
    }
    Bounds geometry;
    for (const Primitive& p : scene.primitives) geometry.grow(primitiveBounds(p));
    std::vector<Sphere> specular = skips.causticGuiding && causticBoost > 1 ? specularSpheres(scene) : std::vector<Sphere>{};
    for (const Sphere& s : specular)
        guide.specularSpheres.push_back(float4{float(s.centre.x), float(s.centre.y), float(s.centre.z), float(s.radius)});
    Sphere bounding = geometryBoundingSphere(scene.primitives);
    for (Light& light : guide.lights) {
        float signs[3] = {0, 0, 0}, fraction = 1;
        if (skips.guiding && light.type == LIGHT_POINT && !geometry.empty()) fraction = halfSpaceSigns(light, geometry, signs);
        light.emissionSigns = float4{signs[0], signs[1], signs[2], fraction};
        light.sceneSphere = isDistantLight(light) ? sphereOf(bounding) : float4{0, 0, 0, 0};
        light.sceneCone = -1;
        light.uniformProbability = 1;
        light.coneCount = 0;
        glm::dvec3 position(light.position.x, light.position.y, light.position.z);
        double allowedSolidAngle = 4 * M_PI * fraction;
        if (skips.guiding && light.type == LIGHT_POINT && !geometry.empty() && bounding.radius > 0 &&
            glm::length(position - bounding.centre) > bounding.radius * (1 + 1e-6)) {
            // Outside every piece of geometry's bounding sphere: nothing lies between the light
            // and the sphere, so photons may start where they enter it (emission.h), and where
            // the sphere looks smaller than the guided half-spaces, only its cone is sampled
            // (a sun 1e6 m away sees the scene in 1e-12 sr, not in an eighth of the sphere).
            light.sceneSphere = sphereOf(bounding);
            EmissionCone cone = coneToward(position, bounding);
            if (solidAngle(cone) < allowedSolidAngle) {
                cone.density = float(1 / solidAngle(cone));
                allowedSolidAngle = solidAngle(cone);
                light.sceneCone = int(guide.cones.size());
                light.emissionSigns = float4{0, 0, 0, 1};
                guide.cones.push_back(cone);
                guide.sceneConeLights += 1;
            }
        }
        light.firstCone = int(guide.cones.size());
        if (light.type != LIGHT_POINT || specular.empty()) continue;

        std::vector<EmissionCone> cones;
        std::vector<double> solidAngles;
        double totalSolidAngle = 0;
        bool inside = false;
        for (const Sphere& s : specular) {
            if (glm::length(s.centre - position) <= s.radius * (1 + 1e-6)) { inside = true; break; }
            cones.push_back(coneToward(position, s));
            solidAngles.push_back(solidAngle(cones.back()));
            totalSolidAngle += solidAngles.back();
        }
        // A light inside a specular shape's bounds, or cones covering half of what the light
        // sees anyway, would gain nothing: the uniform directions already find the shapes.
        double coneFraction = totalSolidAngle / allowedSolidAngle;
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
    // Lights are chosen in proportion to the power they send into the directions guiding
    // samples, not their total: a sun that sees the scene in 1e-12 of its sphere would
    // otherwise take nearly every photon from a lamp beside the scene. The guided flux
    // already carries the sampled share, so every photon of every light carries about the
    // same flux.
    std::vector<double> weights;
    for (const Light& light : guide.lights)
        weights.push_back((double(light.power.x) + light.power.y + light.power.z) / 3 * (1 - guide.skippedDirections(light)));
    selectLightsByWeight(guide.lights, weights);
    return guide;
}

} // namespace ppmcl
