/* Direct light by shadow rays at the HitPoints (--direct rays): point, spot and directional
 * lights exactly, sphere, quad and mesh lights and the environment by one sample per call. Adds the radiance toward the eye
 * (the HitPoint's weight times irradiance E) into directSum of its statistics, which no other
 * HitPoint of the same pass shares; the host divides by the number of calls. */
#include "hitpoint_response.h"
#include "shared/environment.h"
#include "shared/geometry.h"
#include "shared/lights.h"
#include "shared/optics.h"
#include "scene_view.h"

/* The numbers for one area-light sample. Stochastic: one sample per iteration, the
 * iteration's Halton point (dimensions 19, 23) rotated per pixel and light, so a pixel's
 * penumbra samples stay stratified; fixed: the random stream. */
static inline void lightSample(__global const HitPoint* hitPoint, int light, ulong seed, ulong sampleIndex, Rng* rng, float* u1,
                        float* u2) {
#ifdef EYE_STOCHASTIC
    Rng rotation = rngCreate(seed ^ 0x5A3D0EUL, ((ulong)hitPoint->pixel << 8) + (ulong)light);
    *u1 = rotatedHalton((uint)sampleIndex, 19, rngNextFloat(&rotation));
    *u2 = rotatedHalton((uint)sampleIndex, 23, rngNextFloat(&rotation));
#else
    *u1 = rngNextFloat(rng);
    *u2 = rngNextFloat(rng);
#endif
}

/* The cosine light arriving along `direction` is weighed by: the shading normal's, where the
 * direction is above the surface itself (geometric normal) too; else 0. */
static inline float receiverCosine(float3 direction, float3 geometric, float3 shading) {
    return dot(direction, geometric) > 0.0f ? fmax(dot(direction, shading), 0.0f) : 0.0f;
}

__kernel void directLight(SCENE_PARAMETERS __global const HitPoint* hitPoints, __global float4* directSum,
                          DirectLightParameters parameters) {
    uint i = parameters.firstHitPoint + get_global_id(0);
    if (i >= parameters.hitPointCount) return;
    ulong seed = parameters.seed, sampleIndex = parameters.sampleIndex;
    int lightCount = parameters.lightCount;
    SceneView scene = SCENE_VIEW(lightCount);
    float3 point = hitPoints[i].position.xyz;
    float3 normal = hitPoints[i].normal.xyz;
    float3 origin = point + normal * hitPoints[i].position.w; /* the eye pass stored the spawn offset in w */
#ifdef HAS_SHADING_NORMALS
    float3 shading = decodeOctahedral(hitPoints[i].shadingNormal);
#else
    float3 shading = normal;
#endif
    /* Streams by (call, HitPoint), disjoint whatever the HitPoint count of each pass. */
    Rng rng = rngCreate(seed ^ 0xD1EC7UL, (sampleIndex << 32) + i);
    float3 irradiance = (float3)(0.0f);
    for (int l = 0; l < lightCount; ++l) {
        __global const Light* light = lights + l;
        /* Distance and cosine from the HitPoint itself: an offset origin would bias grazing
         * light by offset / height. Only the shadow ray starts from the offset. */
        float3 toLight = light->position.xyz - point;
        float distance2 = dot(toLight, toLight);
        float distance = sqrt(distance2);
#ifdef HAS_SPHERE_LIGHTS
        if (light->type == LIGHT_SPHERE) {
            float radius = light->position.w;
            if (distance <= radius) continue; /* inside the emitter: it is not seen from here */
            float oneMinusCosMax = coneOneMinusCos(radius * radius / distance2);
            float u1, u2;
            lightSample(hitPoints + i, l, seed, sampleIndex, &rng, &u1, &u2);
            float3 direction = sampleCone(toLight / distance, oneMinusCosMax, u1, u2);
            float cosine = receiverCosine(direction, normal, shading);
            if (cosine <= 0.0f) continue;
            float tLight = intersectSphere(light->position.xyz, radius, origin, direction, 0.0f, NO_HIT);
            if (tLight == NO_HIT) tLight = distance - radius; /* grazing the rim in float */
            /* An emitting sphere shape is in the BVH: the shadow ray stops short of it by the
             * spawn offset of the point it aims at, so it does not shadow its own light. */
            if (light->isShape) {
                float3 target = origin + direction * tLight;
                float3 outward = normalize(target - light->position.xyz);
                tLight -= sphereSpawnOffset(light->position.xyz, radius, target, outward);
                if (tLight <= 0.0f) continue;
            }
            if (occluded(&scene, origin, direction, tLight))
                continue;
            irradiance += light->radiance.xyz * (cosine * 2.0f * PI_F * oneMinusCosMax * hitPointResponse(hitPoints + i, materials, direction));
            continue;
        }
#endif
#ifdef HAS_QUAD_LIGHTS
        if (light->type == LIGHT_QUAD) {
            /* A point uniform on the quad (density 1 / A): E += L cos cos' A / d^2. */
            float u1, u2;
            lightSample(hitPoints + i, l, seed, sampleIndex, &rng, &u1, &u2);
            float3 edge1 = light->edge1.xyz, edge2 = light->edge2.xyz, area = cross(edge1, edge2);
            float3 target = light->position.xyz + edge1 * u1 + edge2 * u2;
            float3 toPoint = target - point;
            float pointDistance2 = dot(toPoint, toPoint), pointDistance = sqrt(pointDistance2);
            float3 direction = toPoint / pointDistance;
            float cosine = receiverCosine(direction, normal, shading);
            float areaCosine = -dot(direction, area); /* cos' times A: the emitting side only */
            if (cosine <= 0.0f || areaCosine <= 0.0f) continue;
            /* The shadow ray stops short of the quad by its spawn offset: the quad itself is
             * in the BVH and must not shadow its own light. */
            float3 shadowRay = target - origin;
            float shadowLength = length(shadowRay);
            float stop = shadowLength - parallelogramSpawnOffset(light->position.xyz, edge1, edge2, area / length(area), target);
            if (stop <= 0.0f ||
                occluded(&scene, origin, shadowRay / shadowLength, stop))
                continue;
            irradiance += light->radiance.xyz * (cosine * areaCosine / pointDistance2 * hitPointResponse(hitPoints + i, materials, direction));
            continue;
        }
#endif
#ifdef HAS_MESH_LIGHTS
        if (light->type == LIGHT_MESH) {
            /* A point uniform by area over the whole mesh (density 1 / A): E += L cos cos' A / d^2. */
            float u1, u2;
            lightSample(hitPoints + i, l, seed, sampleIndex, &rng, &u1, &u2);
            __global const EmitterTriangle* triangle = emitterTriangles + chooseEmitterTriangle(emitterTriangles, light, &u1);
            float3 corner = triangle->corner.xyz, edge1 = triangle->edge1.xyz, edge2 = triangle->edge2.xyz;
            float3 area = cross(edge1, edge2), emitting = area / length(area);
            float3 target = sampleTriangle(corner, edge1, edge2, u1, u2);
            float3 toPoint = target - point;
            float pointDistance2 = dot(toPoint, toPoint), pointDistance = sqrt(pointDistance2);
            float3 direction = toPoint / pointDistance;
            float cosine = receiverCosine(direction, normal, shading);
            float lightCosine = -dot(direction, emitting); /* the emitting side only */
            if (cosine <= 0.0f || lightCosine <= 0.0f) continue;
            float3 shadowRay = target - origin;
            float shadowLength = length(shadowRay);
            float stop = shadowLength - parallelogramSpawnOffset(corner, edge1, edge2, emitting, target);
            if (stop <= 0.0f ||
                occluded(&scene, origin, shadowRay / shadowLength, stop))
                continue;
            irradiance += light->radiance.xyz * (cosine * lightCosine * light->position.w / pointDistance2 *
                                                 hitPointResponse(hitPoints + i, materials, direction));
            continue;
        }
#endif
#ifdef HAS_ENVIRONMENT
        if (light->type == LIGHT_ENVIRONMENT) {
            /* Constant: a cosine-weighted direction, which gives pi L unshadowed. An image: a
             * direction by its luminance, L cos / density. */
            float u1, u2;
            lightSample(hitPoints + i, l, seed, sampleIndex, &rng, &u1, &u2);
            float3 direction;
            float3 arriving;
            if (light->image < 0) {
                direction = sampleCosineHemisphere(shading, u1, u2);
                arriving = light->radiance.xyz * PI_F;
            } else {
                float density;
                direction = sampleEnvironment(light, textureImages, texels, u1, u2, &density);
                float cosine = receiverCosine(direction, normal, shading);
                if (cosine <= 0.0f || density <= 0.0f) continue;
                arriving = environmentRadiance(light, textureImages, texels, direction) * (cosine / density);
            }
            if (dot(direction, normal) <= 0.0f) continue; /* below the surface itself */
            if (occluded(&scene, origin, direction, NO_HIT)) continue;
            irradiance += arriving * hitPointResponse(hitPoints + i, materials, direction);
            continue;
        }
#endif
#ifdef HAS_DIRECTIONAL_LIGHTS
        if (light->type == LIGHT_DIRECTIONAL) {
            /* E cos from the direction the light comes from, unless anything lies that way; a
             * sun's direction is drawn from its cone, each weighted to keep E. */
            float3 towardLight = -light->edge1.xyz;
            float sunWeight = 1.0f;
            if (light->edge2.x > 0.0f) {
                float u1, u2;
                lightSample(hitPoints + i, l, seed, sampleIndex, &rng, &u1, &u2);
                towardLight = sampleCone(towardLight, light->edge2.x, u1, u2);
                sunWeight = sunShadowRayWeight(light);
            }
            float cosine = receiverCosine(towardLight, normal, shading) * sunWeight;
            if (cosine <= 0.0f ||
                occluded(&scene, origin, towardLight, NO_HIT))
                continue;
            irradiance += light->radiance.xyz * (cosine * hitPointResponse(hitPoints + i, materials, towardLight));
            continue;
        }
#endif
        /* A point light; a spot is one scaled by its falloff toward the HitPoint. */
        float falloff = 1.0f;
#ifdef HAS_SPOT_LIGHTS
        if (light->type == LIGHT_SPOT) {
            falloff = spotFalloff(light, -dot(toLight, light->edge1.xyz) / distance);
            if (falloff <= 0.0f) continue;
        }
#endif
        float3 direction = toLight / distance;
        float cosine = receiverCosine(direction, normal, shading);
        if (cosine <= 0.0f) continue;
        float3 shadowRay = light->position.xyz - origin;
        float shadowLength = length(shadowRay);
        if (occluded(&scene, origin, shadowRay / shadowLength, shadowLength))
            continue;
        irradiance += light->radiance.xyz * (falloff * cosine / distance2 * hitPointResponse(hitPoints + i, materials, direction));
    }
    directSum[hitPoints[i].state] += (float4)(irradiance * hitPoints[i].weight.xyz, 0.0f);
}
