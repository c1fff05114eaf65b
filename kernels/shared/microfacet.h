/* A rough conductor: GGX (Trowbridge-Reitz) microfacets with height-correlated Smith masking
 * (Heitz 2014, "Understanding the masking-shadowing function in microfacet-based BRDFs") and
 * visible-normal sampling (Heitz 2018, "Sampling the GGX distribution of visible normals").
 *
 * Directions live in a local shading frame, z = the normal, and point away from the surface
 * (wo toward the viewer or the previous vertex, wi toward the next). `alpha` is the GGX alpha,
 * equal to the scene file's `roughness` (Mitsuba's convention); values below
 * MICROFACET_MIN_ALPHA are taken as MICROFACET_MIN_ALPHA, where D's peak 1 / (pi alpha^2) is
 * still far from float's range. The reflectance is a constant the caller multiplies in (no
 * angular Fresnel yet), so that roughness 0, loaded as today's mirror, and a tiny roughness
 * agree.
 *
 * Every quantity is written through s = sqrt(cos^2 + alpha^2 sin^2) of each direction, for
 * which the Smith terms need no division by a cosine:
 *   1 + Lambda(w) = (cos + s) / (2 cos),   G1(w) = 2 cos / (cos + s),
 *   G2(wo, wi) = 2 cos_o cos_i / (s_o cos_i + s_i cos_o),
 * so the BSDF, the pdf and the sampling weight stay finite down to grazing directions. */
#ifndef PPMCL_MICROFACET_H
#define PPMCL_MICROFACET_H

#include "portable.h"
#include "optics.h"

#define MICROFACET_MIN_ALPHA 1e-4f
/* Keeps the denominators that vanish only when both directions are at the horizon (where
 * the BSDF is legitimately unbounded) from reaching 0; with D <= 1 / (pi 1e-8) the results
 * stay below 1e38. */
#define MICROFACET_MIN_DENOMINATOR 1e-30f

typedef struct {
    float3 tangent, bitangent, normal;
} ShadingFrame;

/* Any frame completing a unit normal (Duff et al. 2017, through orthonormalBasis). */
INLINE ShadingFrame shadingFrame(float3 unitNormal) {
    ShadingFrame f;
    orthonormalBasis(unitNormal, &f.tangent, &f.bitangent);
    f.normal = unitNormal;
    return f;
}

INLINE float3 toLocal(ShadingFrame f, float3 v) {
    return MAKE_FLOAT3(dot(v, f.tangent), dot(v, f.bitangent), dot(v, f.normal));
}

INLINE float3 toWorld(ShadingFrame f, float3 v) {
    return f.tangent * v.x + f.bitangent * v.y + f.normal * v.z;
}

INLINE float microfacetAlpha(float alpha) { return fmax(alpha, MICROFACET_MIN_ALPHA); }

/* sqrt(cos^2 + alpha^2 sin^2) of a unit direction: >= min(1, alpha) |w| > 0. */
INLINE float smithScale(float3 w, float alpha) {
    return sqrt(w.z * w.z + alpha * alpha * (w.x * w.x + w.y * w.y));
}

/* D(m) = alpha^2 / (pi (m_x^2 + m_y^2 + alpha^2 m_z^2)^2) for a unit m, the tan-free form of
 * 1 / (pi alpha^2 cos^4 (1 + tan^2 / alpha^2)^2); its denominator is >= alpha^4 >= 1e-16.
 * 0 for m below the surface. */
INLINE float ggxDistribution(float3 m, float alpha) {
    if (m.z <= 0.0f) return 0.0f;
    alpha = microfacetAlpha(alpha);
    float a2 = alpha * alpha;
    float t = m.x * m.x + m.y * m.y + a2 * m.z * m.z;
    return a2 / (PI_F * fmax(t * t, MICROFACET_MIN_DENOMINATOR));
}

/* Smith masking of direction w by microfacets of normal m: 2 cos / (cos + s), in [0, 1];
 * 0 where w is on the back of m or below the surface. */
INLINE float smithG1(float3 w, float3 m, float alpha) {
    if (w.z <= 0.0f || dot(w, m) <= 0.0f) return 0.0f;
    float s = smithScale(w, microfacetAlpha(alpha));
    return 2.0f * w.z / fmax(w.z + s, MICROFACET_MIN_DENOMINATOR);
}

/* Height-correlated masking-shadowing 1 / (1 + Lambda(wo) + Lambda(wi)), in [0, 1]. */
INLINE float smithG2(float3 wo, float3 wi, float3 m, float alpha) {
    if (wo.z <= 0.0f || wi.z <= 0.0f || dot(wo, m) <= 0.0f || dot(wi, m) <= 0.0f) return 0.0f;
    alpha = microfacetAlpha(alpha);
    float so = smithScale(wo, alpha), si = smithScale(wi, alpha);
    return 2.0f * wo.z * wi.z / fmax(so * wi.z + si * wo.z, MICROFACET_MIN_DENOMINATOR);
}

/* A microfacet normal drawn with density G1(wo, m) max(0, wo.m) D(m) / cos_o, for wo above
 * the surface (wo.z > 0) and u1, u2 in [0, 1): the hemisphere of wo stretched to alpha 1,
 * a point on the projected disk of that hemisphere, back to alpha. */
INLINE float3 sampleGgxVisibleNormal(float3 wo, float alpha, float u1, float u2) {
    alpha = microfacetAlpha(alpha);
    float3 stretched = normalize(MAKE_FLOAT3(alpha * wo.x, alpha * wo.y, wo.z));
    float lengthSquared = stretched.x * stretched.x + stretched.y * stretched.y;
    /* At normal incidence any tangent will do. */
    float3 t1 = lengthSquared > 0.0f
                    ? MAKE_FLOAT3(-stretched.y, stretched.x, 0.0f) * (1.0f / sqrt(lengthSquared))
                    : MAKE_FLOAT3(1.0f, 0.0f, 0.0f);
    float3 t2 = cross(stretched, t1);
    float radius = sqrt(u1), sinPhi, cosPhi;
    sinCosOfTurns(u2, &sinPhi, &cosPhi);
    float p1 = radius * cosPhi, p2 = radius * sinPhi;
    /* The disk's half behind the stretched wo is foreshortened by (1 + cos) / 2. */
    float blend = 0.5f * (1.0f + stretched.z);
    p2 = (1.0f - blend) * sqrt(fmax(0.0f, 1.0f - p1 * p1)) + blend * p2;
    float3 onHemisphere = t1 * p1 + t2 * p2 + stretched * sqrt(fmax(0.0f, 1.0f - p1 * p1 - p2 * p2));
    float3 m = MAKE_FLOAT3(alpha * onHemisphere.x, alpha * onHemisphere.y, fmax(0.0f, onHemisphere.z));
    /* |m| >= alpha |onHemisphere| unless m is the normal itself. */
    return m * (1.0f / fmax(length(m), MICROFACET_MIN_DENOMINATOR));
}

/* The half vector of a reflection pair; |wo + wi| >= cos_o + cos_i > 0 above the surface. */
INLINE float3 reflectionHalfVector(float3 wo, float3 wi) {
    float3 h = wo + wi;
    return h * (1.0f / fmax(length(h), MICROFACET_MIN_DENOMINATOR));
}

/* f / reflectance = D G2 / (4 cos_o cos_i) = D / (2 (s_o cos_i + s_i cos_o)); 0 unless both
 * directions are above the surface. Symmetric in wo, wi by construction (reciprocity). */
INLINE float conductorBsdf(float3 wo, float3 wi, float alpha) {
    if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
    alpha = microfacetAlpha(alpha);
    float d = ggxDistribution(reflectionHalfVector(wo, wi), alpha);
    float so = smithScale(wo, alpha), si = smithScale(wi, alpha);
    return d / (2.0f * fmax(so * wi.z + si * wo.z, MICROFACET_MIN_DENOMINATOR));
}

/* Density of sampleConductor's wi per solid angle: the visible-normal density times the
 * Jacobian 1 / (4 wo.m) of reflection, G1(wo) D(m) / (4 cos_o) = D / (2 (cos_o + s_o)), whose
 * denominator is >= 2 alpha. 0 unless both directions are above the surface: the reflected
 * directions that fall below it (weight 0) carry the rest of the unit mass. */
INLINE float conductorPdf(float3 wo, float3 wi, float alpha) {
    if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
    alpha = microfacetAlpha(alpha);
    float d = ggxDistribution(reflectionHalfVector(wo, wi), alpha);
    return d / (2.0f * (wo.z + smithScale(wo, alpha)));
}

/* wi by reflecting wo about a visible normal; *weight = f cos_i / (reflectance pdf)
 * = G2 / G1(wo) = cos_i (cos_o + s_o) / (s_o cos_i + s_i cos_o), in [0, 1] (s_i >= cos_i);
 * 0 where wi falls below the surface or wo is not above it. */
INLINE float3 sampleConductor(float3 wo, float alpha, float u1, float u2, float* weight) {
    if (wo.z <= 0.0f) {
        *weight = 0.0f;
        return MAKE_FLOAT3(-wo.x, -wo.y, wo.z);
    }
    alpha = microfacetAlpha(alpha);
    float3 m = sampleGgxVisibleNormal(wo, alpha, u1, u2);
    float3 wi = m * (2.0f * dot(wo, m)) - wo;
    if (wi.z <= 0.0f) {
        *weight = 0.0f;
        return wi;
    }
    float so = smithScale(wo, alpha), si = smithScale(wi, alpha);
    float w = wi.z * (wo.z + so) / fmax(so * wi.z + si * wo.z, MICROFACET_MIN_DENOMINATOR);
    *weight = fmin(w, 1.0f);
    return wi;
}

#endif
