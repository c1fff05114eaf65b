/* Photon emission: a light chosen in proportion to power, then a direction by the light's
 * guided strategies (host/scene/emission_guide.h chooses them; any choice stays unbiased,
 * since every photon's flux is divided by the density of all strategies together). */
#ifndef PPMCL_EMISSION_H
#define PPMCL_EMISSION_H
#include "bounce_guiding.h"
#include "shared/optics.h"

/* Mirroring a uniform direction into the half-spaces facing the geometry keeps it uniform
 * there; a direction pointing away from a slab the light is outside of can never reach any
 * geometry, so nothing is lost. */
inline float3 mirrorTowardGeometry(float3 d, float4 signs) {
    return (float3)(signs.x == 0.0f ? d.x : signs.x * fabs(d.x), signs.y == 0.0f ? d.y : signs.y * fabs(d.y),
                    signs.z == 0.0f ? d.z : signs.z * fabs(d.z));
}

inline int towardGeometry(float3 d, float4 signs) {
    return signs.x * d.x >= 0.0f && signs.y * d.y >= 0.0f && signs.z * d.z >= 0.0f;
}

inline void emitPhoton(__global const Light* lights, int lightCount, __global const EmissionCone* cones,
                       __global const float4* specularSpheres, int specularSphereCount, float causticBoost,
                       float rayEpsilon, Rng* rng, float3* origin, float3* direction, float3* flux) {
    float choice = rngNextFloat(rng);
    int index = lightCount - 1;
    for (int i = 0; i < lightCount - 1; ++i) {
        if (choice < lights[i].selectCdf) { index = i; break; }
    }
    __global const Light* light = lights + index;
    *flux = light->power.xyz / light->selectProbability;
    float u1 = rngNextFloat(rng), u2 = rngNextFloat(rng);
#ifdef HAS_SPHERE_LIGHTS
    if (light->type == LIGHT_SPHERE) {
        /* Uniform point on the sphere, cosine-weighted direction: a Lambertian emitter, whose
         * directions are guided toward specular shapes just as a diffuse bounce's are. */
        float3 normal = sampleUniformSphere(u1, u2);
        float3 surface = light->position.xyz + normal * light->position.w;
        *origin = surface + normal * rayEpsilon;
#ifdef HAS_BOUNCE_GUIDING
        float weight;
        *direction = guidedBounce(surface, normal, specularSpheres, specularSphereCount, causticBoost, rng, &weight);
        *flux *= weight; /* 0 for a cone direction into the light: the photon carries nothing */
#else
        *direction = sampleCosineHemisphere(normal, rngNextFloat(rng), rngNextFloat(rng));
#endif
        return;
    }
#endif
    *origin = light->position.xyz;
    float4 signs = light->emissionSigns;
#ifdef HAS_EMISSION_CONES
    if (light->coneCount > 0) {
        float strategy = rngNextFloat(rng);
        int chosen = -1, end = light->firstCone + light->coneCount;
        if (strategy >= light->uniformProbability) {
            chosen = end - 1;
            for (int c = light->firstCone; c < end - 1; ++c) {
                if (strategy < cones[c].selectCdf) { chosen = c; break; }
            }
        }
        float3 d = chosen < 0 ? mirrorTowardGeometry(sampleUniformSphere(u1, u2), signs)
                              : sampleCone(cones[chosen].axis.xyz, cones[chosen].oneMinusCosMax, u1, u2);
        /* Density (per steradian) of all strategies at d; the chosen cone counts even where
         * rounding puts d a hair outside it. The flux is that of a uniform photon, P / 4 pi
         * per steradian, over this density. */
        float density = towardGeometry(d, signs) ? light->uniformProbability / (4.0f * PI_F * signs.w) : 0.0f;
        for (int c = light->firstCone; c < end; ++c) {
            if (c == chosen || dot(d, cones[c].axis.xyz) >= cones[c].cosMax) density += cones[c].density;
        }
        *direction = d;
        *flux *= 1.0f / (4.0f * PI_F * density);
        return;
    }
#endif
    *direction = mirrorTowardGeometry(sampleUniformSphere(u1, u2), signs);
    *flux *= signs.w;
}

#endif
