/* Photon emission: a light chosen in proportion to power, then a direction by the light's
 * guided strategies (host/scene/emission_guide.h chooses them; any choice stays unbiased,
 * since every photon's flux is divided by the density of all strategies together). */
#ifndef PPMCL_EMISSION_H
#define PPMCL_EMISSION_H
#include "bounce_guiding.h"
#include "shared/environment.h"
#include "shared/geometry.h"
#include "shared/lights.h"
#include "shared/optics.h"
#include "scene_view.h"

/* Mirroring a uniform direction into the half-spaces facing the geometry keeps it uniform
 * there; a direction pointing away from a slab the light is outside of can never reach any
 * geometry, so nothing is lost. */
static inline float3 mirrorTowardGeometry(float3 d, float4 signs) {
    return (float3)(signs.x == 0.0f ? d.x : signs.x * fabs(d.x), signs.y == 0.0f ? d.y : signs.y * fabs(d.y),
                    signs.z == 0.0f ? d.z : signs.z * fabs(d.z));
}

static inline int towardGeometry(float3 d, float4 signs) {
    return signs.x * d.x >= 0.0f && signs.y * d.y >= 0.0f && signs.z * d.z >= 0.0f;
}

/* Does the ray (origin, unit direction) pass within the sphere (xyz centre, w radius)? */
static inline int rayMeetsSphere(float3 origin, float3 direction, float4 sphere) {
    float3 toCentre = sphere.xyz - origin;
    float along = dot(toCentre, direction);
    float3 chord = toCentre - direction * along;
    return dot(chord, chord) <= sphere.w * sphere.w;
}

/* Distance back from `point` along -direction to where the ray enters the sphere (0 if the
 * sphere lies wholly behind the point's ray), computed from the sphere's centre, so every
 * quantity is of the scene's size, not the far light's distance. */
static inline float entryDistanceBehind(float3 point, float3 direction, float4 sphere) {
    float3 fromCentre = point - sphere.xyz;
    float along = dot(fromCentre, direction);
    float3 chord = fromCentre - direction * along;
    float discriminant = sphere.w * sphere.w - dot(chord, chord);
    return fmax(along + sqrt(fmax(discriminant, 0.0f)), 0.0f);
}

/* Is d inside cone c? For a light outside the scene sphere the test is geometric (does the
 * photon's ray meet the cone's sphere), since d and the cone's cosine both round to 1 in a
 * cone narrower than float's steps; elsewhere the cosine test. */
static inline int insideCone(__global const EmissionCone* cone, __global const Light* light, float3 origin, float3 d) {
    if (light->sceneSphere.w > 0.0f) {
        float sinMax2 = cone->oneMinusCosMax * (2.0f - cone->oneMinusCosMax);
        return rayMeetsSphere(origin, d, (float4)(cone->centre.xyz, cone->centre.w * sqrt(sinMax2)));
    }
    return dot(d, cone->axis.xyz) >= cone->cosMax;
}

/* A Lambertian emitter's direction from `surface` (sphere and quad lights, emitting shapes):
 * cosine-weighted, guided toward specular shapes as a diffuse bounce is; the flux takes the
 * guided strategy's weight (0 for a cone direction into the light: the photon carries nothing). */
static inline float3 lambertianEmission(float3 surface, float3 normal, __global const float4* specularSpheres, int specularSphereCount,
                                 float causticBoost, Rng* rng, float3* flux) {
#ifdef HAS_BOUNCE_GUIDING
    float weight;
    float3 direction = guidedBounce(surface, normal, specularSpheres, specularSphereCount, causticBoost, rng, &weight);
    *flux *= weight;
    return direction;
#else
    return sampleCosineHemisphere(normal, rngNextFloat(rng), rngNextFloat(rng));
#endif
}

/* Where a photon takes the two numbers that place it on its light (a direction, or a point
 * of an area light): photons are taken in blocks of 65,536 by their index in the whole
 * render, each block a 256 x 256 grid of cells over [0, 1)^2 in 256 tiles of 16 x 16. Photon
 * i of a block takes tile i / 256 in bit-reversed Morton order and, within it, cell i % 256 in
 * Morton order, jittered within the cell. Consecutive photons, which one work-group traces
 * one after the other on PoCL, then leave in nearby directions and deposit into nearby
 * HitPoints, whose kd-tree nodes, HitPoints and statistics are still in cache
 * (docs/benchmarks.md, "The photon pass: where the time goes"), while the tiles of a block
 * that a render ends inside are spread over the square (in plain Morton order they were one
 * corner of it: 2.5 % in the image sum at 300k photons, tests/test_stability.cpp's edge
 * cases). Each block XORs the cells' column and row with random masks (a random digital
 * shift): every photon is uniform on the square, so nothing is biased, and of two photons of
 * a block that reach one HitPoint either comes first with probability 1/2, so the per-photon
 * rule, whose radius shrinks between them, does not favour one side of the HitPoint. The
 * numbers of photon i depend on the seed and i alone, not on the batches. */
typedef struct {
    uint cell;      /* the photon's index in its block */
    int stratified; /* 0: both numbers independent (no block) */
    uint mask;      /* the block's masks: the column's in bits 0-7, the row's in bits 8-15 */
    uint unused;
} EmissionStratum;

static inline EmissionStratum emissionStratum(ulong seed, ulong photon) {
    Rng blockRng = rngCreate(seed ^ 0x5EEDB10CUL, photon >> 16);
    EmissionStratum stratum;
    stratum.cell = (uint)(photon & 0xFFFFu);
    stratum.stratified = 1;
    stratum.mask = rngNextUint(&blockRng);
    stratum.unused = 0;
    return stratum;
}

/* The even bits of v, packed into the low half. */
static inline uint compactEvenBits(uint v) {
    v &= 0x55555555u;
    v = (v | (v >> 1)) & 0x33333333u;
    v = (v | (v >> 2)) & 0x0F0F0F0Fu;
    v = (v | (v >> 4)) & 0x00FF00FFu;
    v = (v | (v >> 8)) & 0x0000FFFFu;
    return v;
}

static inline uint reverseByte(uint v) {
    v = ((v & 0xF0u) >> 4) | ((v & 0x0Fu) << 4);
    v = ((v & 0xCCu) >> 2) | ((v & 0x33u) << 2);
    return ((v & 0xAAu) >> 1) | ((v & 0x55u) << 1);
}

static inline float2 emissionSquareSample(EmissionStratum stratum, Rng* rng) {
    float jitterX = rngNextFloat(rng), jitterY = rngNextFloat(rng);
    if (!stratum.stratified) return (float2)(jitterX, jitterY);
    uint tile = reverseByte(stratum.cell >> 8), inTile = stratum.cell & 0xFFu;
    uint column = ((compactEvenBits(tile) << 4) | compactEvenBits(inTile)) ^ (stratum.mask & 0xFFu);
    uint row = ((compactEvenBits(tile >> 1) << 4) | compactEvenBits(inTile >> 1)) ^ ((stratum.mask >> 8) & 0xFFu);
    const float cellWidth = 1.0f / 256.0f;
    float2 u = (float2)(((float)column + jitterX) * cellWidth, ((float)row + jitterY) * cellWidth);
    /* Rounding can carry u to exactly 1; the lights' samplers expect [0, 1). */
    return fmin(u, (float2)(0x1.fffffep-1f));
}

static inline void emitPhoton(const SceneView* scene, __global const EmissionCone* cones,
                       __global const float4* specularSpheres, int specularSphereCount, float causticBoost,
                       Rng* rng, EmissionStratum stratum, float3* origin, float3* direction, float3* flux) {
    __global const Light* lights = scene->lights;
    int lightCount = scene->lightCount;
    float choice = rngNextFloat(rng);
    int index = lightCount - 1;
    for (int i = 0; i < lightCount - 1; ++i) {
        if (choice < lights[i].selectCdf) { index = i; break; }
    }
    __global const Light* light = lights + index;
    *flux = light->power.xyz / light->selectProbability;
    float2 square = emissionSquareSample(stratum, rng);
    float u1 = square.x, u2 = square.y;
#ifdef HAS_SPHERE_LIGHTS
    if (light->type == LIGHT_SPHERE) {
        /* Uniform point on the sphere, cosine-weighted direction: a Lambertian emitter, whose
         * directions are guided toward specular shapes just as a diffuse bounce's are. */
        float3 normal = sampleUniformSphere(u1, u2);
        float3 surface = light->position.xyz + normal * light->position.w;
        *origin = surface + normal * sphereSpawnOffset(light->position.xyz, light->position.w, surface, normal);
        *direction = lambertianEmission(surface, normal, specularSpheres, specularSphereCount, causticBoost, rng, flux);
        return;
    }
#endif
#ifdef HAS_QUAD_LIGHTS
    if (light->type == LIGHT_QUAD) {
        /* Uniform point on the quad, cosine-weighted direction on its emitting side (a
         * Lambertian emitter), guided toward specular shapes as a diffuse bounce is. */
        float3 edge1 = light->edge1.xyz, edge2 = light->edge2.xyz, area = cross(edge1, edge2);
        float3 normal = area / length(area);
        float3 surface = light->position.xyz + edge1 * u1 + edge2 * u2;
        *origin = surface + normal * parallelogramSpawnOffset(light->position.xyz, edge1, edge2, normal, surface);
        *direction = lambertianEmission(surface, normal, specularSpheres, specularSphereCount, causticBoost, rng, flux);
        return;
    }
#endif
#ifdef HAS_MESH_LIGHTS
    if (light->type == LIGHT_MESH) {
        /* A triangle by area, a uniform point on it, a cosine-weighted direction on its
         * emitting side: the mesh is one Lambertian emitter. */
        __global const EmitterTriangle* triangle = scene->emitterTriangles + chooseEmitterTriangle(scene->emitterTriangles, light, &u1);
        float3 corner = triangle->corner.xyz, edge1 = triangle->edge1.xyz, edge2 = triangle->edge2.xyz;
        float3 area = cross(edge1, edge2), normal = area / length(area);
        float3 surface = sampleTriangle(corner, edge1, edge2, u1, u2);
        *origin = surface + normal * parallelogramSpawnOffset(corner, edge1, edge2, normal, surface);
        *direction = lambertianEmission(surface, normal, specularSpheres, specularSphereCount, causticBoost, rng, flux);
        return;
    }
#endif
#ifdef HAS_SPOT_LIGHTS
    if (light->type == LIGHT_SPOT) {
        /* Uniform in the cutoff cone (density 1 / (2 pi (1 - cos cutoff))); the flux is
         * I falloff / density, so no guiding: the cone is the spot's own. */
        *origin = light->position.xyz;
        *direction = sampleCone(light->edge1.xyz, light->edge2.z, u1, u2);
        *flux = light->radiance.xyz * (spotFalloff(light, dot(*direction, light->edge1.xyz)) * 2.0f * PI_F * light->edge2.z /
                                       light->selectProbability);
        return;
    }
#endif
#if defined(HAS_DIRECTIONAL_LIGHTS) || defined(HAS_ENVIRONMENT)
    if (light->type == LIGHT_DIRECTIONAL || light->type == LIGHT_ENVIRONMENT) {
        /* A uniform point of the disc facing the light that covers the scene's bounding
         * sphere, one diameter behind it: every photon carries E pi R^2 / N. An environment's
         * direction is uniform over the sphere, so its photons carry L 4 pi pi R^2 / N. */
        float3 along = light->edge1.xyz;
        if (light->type == LIGHT_ENVIRONMENT) {
            /* A direction toward the sky by the environment's luminance (uniform if constant):
             * the photon travels against it, carrying L / density pi R^2 / N. */
            float density;
            float3 toSky = sampleEnvironment(light, scene->textureImages, scene->texels, u1, u2, &density);
            along = -toSky;
            float3 radiance = environmentRadiance(light, scene->textureImages, scene->texels, toSky);
            float discArea = PI_F * light->sceneSphere.w * light->sceneSphere.w;
            *flux = density > 0.0f ? radiance * (discArea / density / light->selectProbability) : (float3)(0.0f);
        }
        float3 travel = along;
        float discRadius = light->sceneSphere.w;
        if (light->type == LIGHT_DIRECTIONAL && light->edge2.x > 0.0f) {
            /* A sun's direction, uniform in its cone; the disc (facing its axis) grows to cover
             * the scene along every such direction. */
            travel = sampleCone(along, light->edge2.x, u1, u2);
            *flux *= sunDirectionWeight(light, dot(travel, along));
            discRadius *= light->edge2.y;
        }
        if (light->type == LIGHT_ENVIRONMENT || light->edge2.x > 0.0f) {
            u1 = rngNextFloat(rng);
            u2 = rngNextFloat(rng);
        }
        float3 tangent, bitangent;
        orthonormalBasis(along, &tangent, &bitangent);
        float radius = discRadius * sqrt(u1), sinPhi, cosPhi;
        sinCosOfTurns(u2, &sinPhi, &cosPhi);
        *origin = light->sceneSphere.xyz - along * (2.0f * light->sceneSphere.w) +
                  (tangent * cosPhi + bitangent * sinPhi) * radius;
        *direction = travel;
        return;
    }
#endif
    *origin = light->position.xyz;
    float4 signs = light->emissionSigns;
    int sceneCone = light->sceneCone;
    int end = light->firstCone + light->coneCount;
    int chosen = sceneCone;
#ifdef HAS_EMISSION_CONES
    float strategy = light->coneCount > 0 ? rngNextFloat(rng) : 0.0f;
    if (strategy >= light->uniformProbability) {
        chosen = end - 1;
        for (int c = light->firstCone; c < end - 1; ++c) {
            if (strategy < cones[c].selectCdf) { chosen = c; break; }
        }
    }
#endif
    float3 d;
    if (chosen < 0) {
        d = mirrorTowardGeometry(sampleUniformSphere(u1, u2), signs);
    } else {
        float3 offAxis;
        __global const EmissionCone* cone = cones + chosen;
        d = sampleConeOffAxis(cone->axis.xyz, cone->oneMinusCosMax, u1, u2, &offAxis);
        if (light->sceneSphere.w > 0.0f) {
            /* light + distance d, written from the cone's centre: digits of the scene's size. */
            float3 target = cone->centre.xyz + offAxis * cone->centre.w;
            *origin = target - d * entryDistanceBehind(target, d, light->sceneSphere);
        }
    }
    /* Density (per steradian) of all strategies at d; the chosen cone counts even where
     * rounding puts d a hair outside it. The flux is that of a uniform photon, P / 4 pi per
     * steradian, over this density. */
    float density;
    if (sceneCone >= 0)
        density = chosen == sceneCone || insideCone(cones + sceneCone, light, *origin, d)
                      ? light->uniformProbability * cones[sceneCone].density : 0.0f;
    else
        density = towardGeometry(d, signs) ? light->uniformProbability / (4.0f * PI_F * signs.w) : 0.0f;
#ifdef HAS_EMISSION_CONES
    for (int c = light->firstCone; c < end; ++c) {
        if (c == chosen || insideCone(cones + c, light, *origin, d)) density += cones[c].density;
    }
#endif
    *direction = d;
    *flux *= density > 0.0f ? 1.0f / (4.0f * PI_F * density) : 0.0f;
}

#endif
