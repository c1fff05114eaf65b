// Emission guided by the scene: photons leave point lights only where they can count.
//  - guiding: a light outside the box of all geometry along an axis emits only toward it,
//    and one outside the box's bounding sphere only into the cone of that sphere when that is
//    smaller (and its photons start where they enter the sphere: far lights stay exact);
//  - caustic guiding: a share of each point light's photons goes into cones around the
//    bounding spheres of mirror and glass shapes (Jensen's projection maps), where caustics
//    start. Every photon is weighted by the density of all strategies (EmissionCone), so the
//    image stays unbiased whatever the share.
// Sphere lights get no emission cones (their photons start all over the light's surface);
// their cosine-weighted directions are guided from the emission point as a diffuse bounce's
// are (kernels/bounce_guiding.h).
#pragma once
#include <vector>

#include "scene/scene.h"

namespace ppmcl {

struct EmissionGuide {
    // The lights in units of the brightest light's power (largest component), powerUnit W:
    // photon fluxes and their sums stay near 1 on the device whether a scene's lights give
    // milliwatts or 1e37 W; the renderer multiplies the image by powerUnit in double.
    std::vector<Light> lights;
    double powerUnit = 1;
    std::vector<EmissionCone> cones; // [light.firstCone, + coneCount) belong to each light
    int causticLights = 0;           // point lights that got cones
    int sceneConeLights = 0;         // point lights that emit only into the scene's cone
    // Bounding spheres (centre, w = radius) of the mirror and glass shapes, toward which
    // diffuse bounces are guided; empty without caustic guiding.
    std::vector<float4> specularSpheres;
    bool guidesBounces() const { return !specularSpheres.empty(); }
    // The share of a light's directions that guiding never samples (they miss all geometry).
    double skippedDirections(const Light& light) const;
};

// Cones past this count per light (and per bounce) are merged into one around all specular shapes.
constexpr int kMaxConesPerLight = 16;

// causticBoost: photons per steradian toward specular shapes over those elsewhere (> 1; 1 or
// less: no cones).
EmissionGuide guideEmission(const Scene& scene, const Skips& skips, double causticBoost);

} // namespace ppmcl
