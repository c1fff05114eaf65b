/* Specular optics and direction sampling, shared by the eye and photon passes. */
#ifndef PPMCL_OPTICS_H
#define PPMCL_OPTICS_H

#include "portable.h"

#define PI_F 3.14159265358979323846f

/* sin and cos of 2 pi turns, for turns in [-1, 1] (a sampled angle): the nearest quarter
 * turn is split off exactly, the rest (within pi/4) goes to Taylor polynomials whose first
 * omitted terms are under 2e-9. OpenCL's sin and cos take any argument, and PoCL reduces
 * every one by its general path (__pocl_argReductionS: 5 % of the photon pass's samples);
 * this is also one implementation for host and device. Within 2 ulp of sin and cos. */
INLINE void sinCosOfTurns(float turns, float* sine, float* cosine) {
    float quarters = turns * 4.0f;
    float nearest = floor(quarters + 0.5f);
    float x = (quarters - nearest) * (0.5f * PI_F); /* the subtraction is exact (Sterbenz) */
    float x2 = x * x;
    float s = x * (1.0f + x2 * (-1.0f / 6.0f + x2 * (1.0f / 120.0f + x2 * (-1.0f / 5040.0f + x2 * (1.0f / 362880.0f)))));
    float c = 1.0f + x2 * (-0.5f + x2 * (1.0f / 24.0f + x2 * (-1.0f / 720.0f + x2 * (1.0f / 40320.0f + x2 * (-1.0f / 3628800.0f)))));
    int quadrant = (int)nearest & 3;
    if (quadrant == 0) {
        *sine = s;
        *cosine = c;
    } else if (quadrant == 1) {
        *sine = c;
        *cosine = -s;
    } else if (quadrant == 2) {
        *sine = -s;
        *cosine = -c;
    } else {
        *sine = -c;
        *cosine = s;
    }
}

INLINE float3 reflectDirection(float3 direction, float3 normal) {
    return direction - normal * (2.0f * dot(direction, normal));
}

/* Unpolarised Fresnel reflectance of a smooth dielectric. cosIncident >= 0 is measured on
 * the side the light comes from, eta = n_incident / n_transmitted. Returns 1 for total
 * internal reflection and writes cos of the transmitted angle otherwise. */
INLINE float fresnelDielectric(float cosIncident, float eta, float* cosTransmitted) {
    /* cos^2 t = 1 - eta^2 (1 - cos^2 i), grouped so nothing cancels at grazing incidence
     * (1 - cos^2 i in float loses cos i entirely below cos i ~ 2^-12). */
    float cos2Transmitted = (1.0f - eta * eta) + eta * eta * (cosIncident * cosIncident);
    if (cos2Transmitted <= 0.0f) {
        *cosTransmitted = 0.0f;
        return 1.0f;
    }
    float cosT = sqrt(cos2Transmitted);
    *cosTransmitted = cosT;
    float parallel = (cosIncident - eta * cosT) / (cosIncident + eta * cosT);
    float perpendicular = (eta * cosIncident - cosT) / (eta * cosIncident + cosT);
    return 0.5f * (parallel * parallel + perpendicular * perpendicular);
}

/* Snell refraction; `normal` faces the incident side, cosIncident = -dot(direction, normal). */
INLINE float3 refractDirection(float3 direction, float3 normal, float eta, float cosIncident,
                               float cosTransmitted) {
    return normalize(direction * eta + normal * (eta * cosIncident - cosTransmitted));
}

/* Any orthonormal pair completing n (Duff et al. 2017, branchless and robust). */
INLINE void orthonormalBasis(float3 n, float3* tangent, float3* bitangent) {
    float sign = n.z >= 0.0f ? 1.0f : -1.0f;
    float a = -1.0f / (sign + n.z);
    float b = n.x * n.y * a;
    *tangent = MAKE_FLOAT3(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    *bitangent = MAKE_FLOAT3(b, sign + n.y * n.y * a, -n.y);
}

INLINE float3 sampleCosineHemisphere(float3 normal, float u1, float u2) {
    float radius = sqrt(u1), sinPhi, cosPhi;
    sinCosOfTurns(u2, &sinPhi, &cosPhi);
    float3 tangent, bitangent;
    orthonormalBasis(normal, &tangent, &bitangent);
    return normalize(tangent * (radius * cosPhi) + bitangent * (radius * sinPhi) +
                     normal * sqrt(fmax(0.0f, 1.0f - u1)));
}

INLINE float3 sampleUniformSphere(float u1, float u2) {
    float z = 1.0f - 2.0f * u1;
    float r = sqrt(fmax(0.0f, 1.0f - z * z));
    float sinPhi, cosPhi;
    sinCosOfTurns(u2, &sinPhi, &cosPhi);
    return MAKE_FLOAT3(r * cosPhi, r * sinPhi, z);
}

/* 1 - cos(half-angle) of the cone that a sphere subtends, from sin^2 = (radius / distance)^2,
 * without the cancellation of 1 - sqrt(1 - sin^2): a far sphere light or shape subtends a cone
 * whose 1 - cos is under float's epsilon relative to 1. */
INLINE float coneOneMinusCos(float sinMax2) { return sinMax2 / (1.0f + sqrt(fmax(0.0f, 1.0f - sinMax2))); }

/* Uniform direction in the cone around axis with 1 - cos(half-angle) = oneMinusCosMax;
 * pdf 1 / (2 pi oneMinusCosMax). sin theta comes from 1 - cos theta, not from cos theta, so
 * narrow cones keep their shape. */
/* sampleCone that also returns direction - axis, computed from sin and 1 - cos rather than
 * by subtracting two unit vectors: in a cone narrower than float's steps between unit vectors
 * (a far light aimed at the scene) the direction itself rounds to a few values, but this
 * offset keeps every digit, so a far light can place where its photon lands. */
INLINE float3 sampleConeOffAxis(float3 axis, float oneMinusCosMax, float u1, float u2, float3* offAxis) {
    float oneMinusCos = u1 * oneMinusCosMax;
    float sinTheta = sqrt(fmax(0.0f, oneMinusCos * (2.0f - oneMinusCos)));
    float sinPhi, cosPhi;
    sinCosOfTurns(u2, &sinPhi, &cosPhi);
    float3 tangent, bitangent;
    orthonormalBasis(axis, &tangent, &bitangent);
    *offAxis = tangent * (sinTheta * cosPhi) + bitangent * (sinTheta * sinPhi) - axis * oneMinusCos;
    return normalize(axis + *offAxis);
}

INLINE float3 sampleCone(float3 axis, float oneMinusCosMax, float u1, float u2) {
    float3 unusedOffAxis;
    return sampleConeOffAxis(axis, oneMinusCosMax, u1, u2, &unusedOffAxis);
}

/* PCG32 (O'Neill 2014) seeded by a SplitMix64 hash of (seed, stream), so photon i of a render
 * gets the same random numbers whatever the batch size or the device. */
typedef struct {
    ulong state;
} Rng;

INLINE ulong splitMix64(ulong x) {
    x += 0x9E3779B97F4A7C15UL;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9UL;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBUL;
    return x ^ (x >> 31);
}

INLINE Rng rngCreate(ulong seed, ulong stream) {
    Rng rng;
    rng.state = splitMix64(seed ^ splitMix64(stream));
    return rng;
}

INLINE uint rngNextUint(Rng* rng) {
    ulong old = rng->state;
    rng->state = old * 6364136223846793005UL + 1442695040888963407UL;
    uint shifted = (uint)(((old >> 18) ^ old) >> 27);
    uint rotation = (uint)(old >> 59);
    return (shifted >> rotation) | (shifted << ((32u - rotation) & 31u));
}

/* Uniform in [0, 1): 24 random bits, so 1.0f is never returned. */
INLINE float rngNextFloat(Rng* rng) { return (float)(rngNextUint(rng) >> 8) * (1.0f / 16777216.0f); }

/* The index-th point of the van der Corput sequence in `base`, in [0, 1). */
INLINE float radicalInverse(uint index, uint base) {
    float inverseBase = 1.0f / (float)base, scale = inverseBase, result = 0.0f;
    while (index > 0) {
        result += (float)(index % base) * scale;
        index /= base;
        scale *= inverseBase;
    }
    return fmin(result, 0.99999994f);
}

/* Dimension `base` of the index-th Halton point, moved by `rotation` modulo 1 (Cranley and
 * Patterson): each pixel's own rotation keeps pixels uncorrelated while its samples over the
 * iterations stay stratified, so edges and texture in a pixel converge faster than at random. */
INLINE float rotatedHalton(uint index, uint base, float rotation) {
    float x = radicalInverse(index, base) + rotation;
    return x >= 1.0f ? x - 1.0f : x;
}

#endif
