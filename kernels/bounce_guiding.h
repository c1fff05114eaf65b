/* Diffuse bounces guided toward specular shapes (caustic guiding after the light): from the
 * bounce point, each mirror or glass shape's bounding sphere subtends a cone, and the
 * directions in the cones get `boost` times the photons per unit of cosine-weighted solid
 * angle that the others get. The bounce weight is BRDF cos / (density of both strategies),
 * so the estimate stays unbiased; photons that bounce off a floor into a glass ball and light
 * its shadow are the ones this buys. The cones are recomputed in each loop rather than kept
 * in private arrays, to spare GPU registers. */
#ifndef PPMCL_BOUNCE_GUIDING_H
#define PPMCL_BOUNCE_GUIDING_H
#include "shared/optics.h"

/* The cone toward sphere s from point above the surface with the given normal; 0 when the
 * point is inside the sphere or the sphere lies wholly below the surface. */
static inline int bounceCone(float4 sphere, float3 point, float3 normal, float3* axis, float* oneMinusCos) {
    float3 toCentre = sphere.xyz - point;
    float distance2 = dot(toCentre, toCentre), radius2 = sphere.w * sphere.w;
    if (distance2 <= radius2) return 0;
    float distance = sqrt(distance2);
    *axis = toCentre / distance;
    if (dot(toCentre, normal) <= -sphere.w) return 0;
    *oneMinusCos = coneOneMinusCos(radius2 / distance2);
    return 1;
}

/* A direction for a photon leaving a diffuse surface, and its weight BRDF cos / density
 * relative to cosine sampling (1 where no cone exists; 0 for a cone direction below the
 * surface: the photon ends). */
static inline float3 guidedBounce(float3 point, float3 normal, __global const float4* spheres, int sphereCount,
                           float boost, Rng* rng, float* weight) {
    float totalSolidAngle = 0.0f, coneFraction = 0.0f, oneMinusCos;
    float3 axis;
    for (int s = 0; s < sphereCount; ++s) {
        if (!bounceCone(spheres[s], point, normal, &axis, &oneMinusCos)) continue;
        float solidAngle = 2.0f * PI_F * oneMinusCos;
        totalSolidAngle += solidAngle;
        coneFraction += solidAngle * fmax(dot(axis, normal), 0.0f) * (1.0f / PI_F);
    }
    /* share / (1 - share) = (boost - 1) f: as at emission (host/scene/emission_guide.cpp). */
    float share = totalSolidAngle > 0.0f ? (boost - 1.0f) * coneFraction / (1.0f + (boost - 1.0f) * coneFraction) : 0.0f;
    float u1 = rngNextFloat(rng), u2 = rngNextFloat(rng);
    int chosen = -1;
    float3 direction;
    if (rngNextFloat(rng) < share) {
        /* Cones in proportion to solid angle: one density, share / total, inside all of them. */
        float pick = rngNextFloat(rng) * totalSolidAngle;
        int last = -1;
        for (int s = 0; s < sphereCount; ++s) {
            if (!bounceCone(spheres[s], point, normal, &axis, &oneMinusCos)) continue;
            last = s;
            pick -= 2.0f * PI_F * oneMinusCos;
            if (pick <= 0.0f) { chosen = s; break; }
        }
        if (chosen < 0) chosen = last; /* rounding left pick a hair above 0 */
    }
    if (chosen >= 0) {
        bounceCone(spheres[chosen], point, normal, &axis, &oneMinusCos);
        direction = sampleCone(axis, oneMinusCos, u1, u2);
    } else {
        direction = sampleCosineHemisphere(normal, u1, u2);
    }
    float cosine = dot(direction, normal);
    if (cosine <= 0.0f) { *weight = 0.0f; return direction; }
    if (share == 0.0f) { *weight = 1.0f; return direction; }
    int inside = 0;
    for (int s = 0; s < sphereCount; ++s) {
        float3 coneAxis;
        float coneOneMinus;
        if (!bounceCone(spheres[s], point, normal, &coneAxis, &coneOneMinus)) continue;
        if (s == chosen || dot(direction, coneAxis) >= 1.0f - coneOneMinus) ++inside;
    }
    float density = (1.0f - share) * cosine * (1.0f / PI_F) + share * inside / totalSolidAngle;
    *weight = cosine * (1.0f / PI_F) / density;
    return direction;
}

#endif
