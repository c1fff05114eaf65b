/* Every material, in one place: what it does to a ray (sampleMaterial), whether eye paths
 * stop on it and hold a HitPoint there (materialHoldsHitPoints, hitPointWeight), and what
 * such a HitPoint returns of light from a direction (materialResponse). The eye pass, the
 * photon pass and the shadow rays all ask these, so the three agree, and each asks through
 * one switch over the material types with no default branch: a new type that is not handled
 * everywhere is a compiler warning (-Wswitch on the host), never a silent fall into another.
 *
 * Conventions: `wo` is a unit vector from the surface toward where the ray came from, `facing`
 * the geometric normal on wo's side, and `entering` says whether that side is the outside
 * (the dielectric's ior is inside over outside). Weights are f |cos| / pdf: what the path's
 * throughput (eye) or the photon's flux is multiplied by. Radiance is not scaled by eta^2 at
 * a refraction, in both passes alike, which is exact for a closed dielectric seen and lit
 * from outside (the factors of entering and leaving cancel). */
#ifndef PPMCL_MATERIALS_H
#define PPMCL_MATERIALS_H

#include "geometry.h"
#include "microfacet.h"
#include "optics.h"
#include "types.h"

/* The random numbers of a path, drawn as its materials need them. Eye paths take their first
 * STRATIFIED_DECISIONS from the iteration's Halton point (rotated per pixel: kernels/eye.cl),
 * so over the iterations a pixel sends close to F of its paths each way at the first glass
 * it meets instead of a binomial count; later ones, and all of a photon's, come from rng. */
#define STRATIFIED_DECISIONS 3

typedef struct {
    Rng rng;
    float stratified[STRATIFIED_DECISIONS];
    int used;
} PathSampler;

INLINE PathSampler randomPathSampler(Rng rng) {
    PathSampler sampler;
    sampler.rng = rng;
    sampler.used = STRATIFIED_DECISIONS;
    return sampler;
}

INLINE float nextDecision(PathSampler* sampler) {
    float u = sampler->used < STRATIFIED_DECISIONS ? sampler->stratified[sampler->used] : rngNextFloat(&sampler->rng);
    sampler->used += 1;
    return u;
}

/* A conductor at least this rough holds HitPoints (its lobe is wide enough for a density
 * estimate over the radius); a smoother one, and every dielectric, is sampled through by eye
 * paths, as a mirror is. */
#define GLOSSY_HITPOINT_ROUGHNESS 0.2f

/* One sampled continuation. A smooth dielectric also reports the branch it did not take
 * (otherWeight > 0), so that the fixed eye pass can follow both and the stochastic one can
 * look along the other for emission: the chosen branch was taken with branchProbability,
 * and both weights are those of a branch taken with certainty (f cos, not divided). */
typedef struct {
    float3 direction;
    float3 weight; /* 0: absorbed, or the sampled direction fell below the surface */
    int transmitted; /* leaves on the far side of the surface: spawn the next ray there */
    float branchProbability;
    float3 otherDirection;
    float3 otherWeight;
    int otherTransmitted;
} MaterialSample;

/* Unpolarised Fresnel reflectance of a conductor of complex index eta + i k relative to the
 * outside, at cos theta = cosine (Lagarde 2013, "Memo on Fresnel equations": written without
 * tan theta, so grazing incidence needs no special case). */
INLINE float fresnelConductorChannel(float cosine, float eta, float k) {
    float cos2 = cosine * cosine, sin2 = fmax(0.0f, 1.0f - cos2);
    float t0 = eta * eta - k * k - sin2;
    float a2PlusB2 = sqrt(t0 * t0 + 4.0f * eta * eta * k * k);
    float t1 = a2PlusB2 + cos2;
    float a = sqrt(fmax(0.0f, 0.5f * (a2PlusB2 + t0)));
    float t2 = 2.0f * a * cosine;
    float rs = (t1 - t2) / fmax(t1 + t2, MICROFACET_MIN_DENOMINATOR);
    float t3 = cos2 * a2PlusB2 + sin2 * sin2;
    float t4 = t2 * sin2;
    float rp = rs * (t3 - t4) / fmax(t3 + t4, MICROFACET_MIN_DENOMINATOR);
    return 0.5f * (rp + rs);
}

/* The Fresnel term of a mirror or conductor at cos theta: that of its complex index where it
 * has one (eta.w = 1: a named metal), else 1 (its colour alone is its reflectance). */
INLINE float3 conductorFresnel(GLOBAL const Material* m, float cosine) {
    if (m->eta.w == 0.0f) return MAKE_FLOAT3(1.0f, 1.0f, 1.0f);
    cosine = fmin(fmax(cosine, 0.0f), 1.0f);
    return MAKE_FLOAT3(fresnelConductorChannel(cosine, m->eta.x, m->k.x), fresnelConductorChannel(cosine, m->eta.y, m->k.y),
                       fresnelConductorChannel(cosine, m->eta.z, m->k.z));
}

INLINE float3 conductorReflectance(GLOBAL const Material* m, float cosine) {
    return XYZ(m->color) * conductorFresnel(m, cosine);
}

/* The weight G2 / G1(wo) of a direction drawn from the visible normals, reflected or
 * refracted: |cos_i| (cos_o + s_o) / (s_o |cos_i| + s_i cos_o), in [0, 1]. */
INLINE float visibleNormalWeight(float3 wo, float3 wi, float alpha) {
    alpha = microfacetAlpha(alpha);
    float cosI = fabs(wi.z);
    float so = smithScale(wo, alpha), si = smithScale(wi, alpha);
    return fmin(cosI * (wo.z + so) / fmax(so * cosI + si * wo.z, MICROFACET_MIN_DENOMINATOR), 1.0f);
}

INLINE MaterialSample noSample(float3 direction) {
    MaterialSample s;
    s.direction = direction;
    s.weight = MAKE_FLOAT3(0.0f, 0.0f, 0.0f);
    s.transmitted = 0;
    s.branchProbability = 1.0f;
    s.otherDirection = direction;
    s.otherWeight = MAKE_FLOAT3(0.0f, 0.0f, 0.0f);
    s.otherTransmitted = 0;
    return s;
}

/* A smooth dielectric: reflect or refract, chosen with the Fresnel probability by u. */
INLINE MaterialSample sampleSmoothDielectric(GLOBAL const Material* m, float3 wo, float3 facing, int entering, float u) {
    float eta = entering ? 1.0f / m->ior : m->ior;
    float cosIncident = dot(wo, facing), cosTransmitted;
    float reflectance = fresnelDielectric(cosIncident, eta, &cosTransmitted);
    float3 reflected = reflectDirection(-wo, facing);
    MaterialSample s = noSample(reflected);
    if (reflectance >= 1.0f) {
        s.weight = MAKE_FLOAT3(1.0f, 1.0f, 1.0f);
        return s;
    }
    float3 refracted = refractDirection(-wo, facing, eta, cosIncident, cosTransmitted);
    int reflect = u < reflectance;
    float3 tint = XYZ(m->color);
    s.direction = reflect ? reflected : refracted;
    s.transmitted = !reflect;
    s.weight = reflect ? MAKE_FLOAT3(1.0f, 1.0f, 1.0f) : tint;
    s.branchProbability = reflect ? reflectance : 1.0f - reflectance;
    s.otherDirection = reflect ? refracted : reflected;
    s.otherTransmitted = reflect;
    s.otherWeight = reflect ? tint : MAKE_FLOAT3(1.0f, 1.0f, 1.0f);
    if (reflectance <= 0.0f) s.otherWeight = MAKE_FLOAT3(0.0f, 0.0f, 0.0f);
    return s;
}

/* A rough dielectric (Walter et al. 2007, "Microfacet models for refraction through rough
 * surfaces"): a visible GGX normal m, then reflection or refraction about m with the Fresnel
 * probability of wo . m; the weight is G2 / G1(wo) either way (times the tint through). */
INLINE MaterialSample sampleRoughDielectric(GLOBAL const Material* m, float3 wo, float3 facing, int entering,
                                            PathSampler* sampler) {
    float u0 = nextDecision(sampler), u1 = nextDecision(sampler), u2 = nextDecision(sampler);
    ShadingFrame frame = shadingFrame(facing);
    float3 localWo = toLocal(frame, wo);
    MaterialSample s = noSample(reflectDirection(-wo, facing));
    if (localWo.z <= 0.0f) return s;
    float3 normal = sampleGgxVisibleNormal(localWo, m->roughness, u1, u2);
    float eta = entering ? 1.0f / m->ior : m->ior;
    float cosIncident = dot(localWo, normal), cosTransmitted;
    if (cosIncident <= 0.0f) return s;
    float microfacetReflectance = fresnelDielectric(cosIncident, eta, &cosTransmitted);
    float3 localWi;
    if (u0 < microfacetReflectance) {
        localWi = reflectDirection(-localWo, normal);
        if (localWi.z <= 0.0f) return s;
        s.weight = MAKE_FLOAT3(1.0f, 1.0f, 1.0f) * visibleNormalWeight(localWo, localWi, m->roughness);
    } else {
        localWi = refractDirection(-localWo, normal, eta, cosIncident, cosTransmitted);
        if (localWi.z >= 0.0f) return s;
        s.weight = XYZ(m->color) * visibleNormalWeight(localWo, localWi, m->roughness);
        s.transmitted = 1;
    }
    s.direction = toWorld(frame, localWi);
    return s;
}

INLINE MaterialSample sampleConductorMaterial(GLOBAL const Material* m, float3 wo, float3 facing, PathSampler* sampler) {
    float u1 = nextDecision(sampler), u2 = nextDecision(sampler);
    ShadingFrame frame = shadingFrame(facing);
    float3 localWo = toLocal(frame, wo);
    float sampleWeight;
    float3 localWi = sampleConductor(localWo, m->roughness, u1, u2, &sampleWeight);
    MaterialSample s = noSample(toWorld(frame, localWi));
    if (sampleWeight == 0.0f) return s;
    /* The Fresnel term of the visible normal the reflection used. */
    float3 halfVector = reflectionHalfVector(localWo, localWi);
    s.weight = conductorReflectance(m, dot(localWo, halfVector)) * sampleWeight;
    return s;
}

/* Plastic (Mitsuba's `plastic` in its default, linear form): a Lambertian base under a smooth
 * dielectric coat of index ior. The coat reflects F(cos theta) as a mirror; light it lets
 * through scatters in the base and between base and coat before it leaves, which coat.w =
 * 1 / (ior^2 (1 - Fdr)) sums (Fdr: the coat's cosine-weighted reflectance from inside, which
 * the loader integrates). The diffuse part albedo coat.w (1 - F(cos_i)) (1 - F(cos_o)) / pi
 * is reciprocal, and over a white base it and the coat's reflection conserve energy exactly
 * at every angle, since 1 - Fdr = (1 - Fdr from outside) / ior^2. */
INLINE float plasticCoatReflectance(GLOBAL const Material* m, float cosine) {
    float cosTransmitted;
    return fresnelDielectric(fmin(fabs(cosine), 1.0f), 1.0f / m->ior, &cosTransmitted);
}

/* A direction through the coat and the base: mirrored with the coat's Fresnel probability
 * (weight: its specular reflectance), else cosine-distributed, weight albedo coat.w (1 - F_i)
 * once the (1 - F_o) of the choice cancels. Photons and eye paths alike, the BSDF being
 * reciprocal. */
INLINE MaterialSample samplePlastic(GLOBAL const Material* m, float3 wo, float3 facing, float3 albedo, PathSampler* sampler) {
    if (nextDecision(sampler) < plasticCoatReflectance(m, dot(wo, facing))) {
        MaterialSample s = noSample(reflectDirection(-wo, facing));
        s.weight = XYZ(m->coat);
        return s;
    }
    float u1 = nextDecision(sampler), u2 = nextDecision(sampler);
    MaterialSample s = noSample(sampleCosineHemisphere(facing, u1, u2));
    s.weight = albedo * (m->coat.w * (1.0f - plasticCoatReflectance(m, dot(s.direction, facing))));
    return s;
}

/* The next direction at a surface (albedo: a diffuse or plastic one's there, materialAlbedo in
 * shared/textures.h), with the numbers it needs from the path's sampler. A kernel holds
 * the cases of the types its scene has (HAS_MIRROR, HAS_CONDUCTOR, HAS_GLASS, HAS_PLASTIC;
 * the host compiles all), so a scene without glass carries no dielectric code. */
INLINE MaterialSample sampleMaterial(GLOBAL const Material* m, float3 wo, float3 facing, int entering, float3 albedo,
                                     PathSampler* sampler) {
    switch ((MaterialType)m->type) {
    case MATERIAL_DIFFUSE: {
        float u1 = nextDecision(sampler), u2 = nextDecision(sampler);
        MaterialSample s = noSample(sampleCosineHemisphere(facing, u1, u2));
        s.weight = albedo;
        return s;
    }
    case MATERIAL_MIRROR: {
#if !defined(__OPENCL_VERSION__) || defined(HAS_MIRROR)
        MaterialSample s = noSample(reflectDirection(-wo, facing));
        s.weight = conductorReflectance(m, dot(wo, facing));
        return s;
#endif
        break;
    }
    case MATERIAL_CONDUCTOR:
#if !defined(__OPENCL_VERSION__) || defined(HAS_CONDUCTOR)
        return sampleConductorMaterial(m, wo, facing, sampler);
#endif
        break;
    case MATERIAL_DIELECTRIC:
#if !defined(__OPENCL_VERSION__) || defined(HAS_GLASS)
        if (m->roughness == 0.0f) return sampleSmoothDielectric(m, wo, facing, entering, nextDecision(sampler));
        return sampleRoughDielectric(m, wo, facing, entering, sampler);
#endif
        break;
    case MATERIAL_PLASTIC:
#if !defined(__OPENCL_VERSION__) || defined(HAS_PLASTIC)
        return samplePlastic(m, wo, facing, albedo, sampler);
#endif
        break;
    }
    return noSample(wo); /* a type this kernel was built without: unreachable */
}

/* The shading normal on the side a ray arrives from (entering: the outside), falling back to
 * the geometric one where the arriving direction is behind the shading normal (which a tilted
 * vertex normal allows at grazing angles): materials sample about a normal they are above. */
INLINE float3 surfaceShadingSide(SurfaceHit hit, int entering, float3 wo) {
    float3 geometric = entering ? hit.normal : -hit.normal;
#ifdef __OPENCL_VERSION__
#ifndef HAS_SHADING_NORMALS
    return geometric;
#endif
#endif
    float3 shading = entering ? hit.shading : -hit.shading;
    return dot(wo, shading) > 0.0f ? shading : geometric;
}

/* A direction sampled about a shading normal may leave on the wrong side of the surface
 * itself (a reflection below it, a refraction above it): that sample carries nothing. */
INLINE void keepToTheSurfaceSides(MaterialSample* s, float3 facing) {
    if ((dot(s->direction, facing) > 0.0f) == (s->transmitted != 0)) s->weight = MAKE_FLOAT3(0.0f, 0.0f, 0.0f);
    if ((dot(s->otherDirection, facing) > 0.0f) == (s->otherTransmitted != 0)) s->otherWeight = MAKE_FLOAT3(0.0f, 0.0f, 0.0f);
}

/* Veach's correction of a photon's weight for shading normals: |wo.ns| |wi.ng| / (|wo.ng| |wi.ns|),
 * wo toward where it came from, wi where it goes; 1 where the two normals agree. */
INLINE float adjointShadingFactor(float3 wo, float3 wi, float3 geometric, float3 shading) {
    float denominator = fabs(dot(wo, geometric)) * fabs(dot(wi, shading));
    return denominator > 0.0f ? fabs(dot(wo, shading)) * fabs(dot(wi, geometric)) / denominator : 0.0f;
}

/* Whether an eye path ends on this material with a HitPoint, where photons are gathered. */
INLINE int materialHoldsHitPoints(GLOBAL const Material* m) {
    switch ((MaterialType)m->type) {
    case MATERIAL_DIFFUSE:
    case MATERIAL_PLASTIC:
        return 1;
    case MATERIAL_CONDUCTOR:
        return m->roughness >= GLOSSY_HITPOINT_ROUGHNESS;
    case MATERIAL_MIRROR:
    case MATERIAL_DIELECTRIC:
        return 0;
    }
    return 0;
}

/* Whether it turns light mostly into specular or narrow glossy directions (mirror, glass,
 * metal): what the host's caustic guiding aims photons at, and what rules out the skips of a
 * diffuse scene. Plastic's coat mirrors a few percent, not worth aiming photons at; its
 * caustics are traced all the same, by sampleMaterial. */
INLINE int materialMakesCaustics(GLOBAL const Material* m) {
    switch ((MaterialType)m->type) {
    case MATERIAL_DIFFUSE:
    case MATERIAL_PLASTIC:
        return 0;
    case MATERIAL_MIRROR:
    case MATERIAL_DIELECTRIC:
    case MATERIAL_CONDUCTOR:
        return 1;
    }
    return 1;
}

/* The share of an eye path that a HitPoint's material mirrors before the HitPoint takes the
 * rest (plastic's coat, at the eye's angle): the path goes on along the mirror direction with
 * this probability (stochastic eye pass) or this weight (fixed). 0 for every other material. */
INLINE float hitPointCoatReflectance(GLOBAL const Material* m, float3 wo, float3 facing) {
#if !defined(__OPENCL_VERSION__) || defined(HAS_PLASTIC)
    if (m->type == MATERIAL_PLASTIC) return plasticCoatReflectance(m, dot(wo, facing));
#endif
    return 0.0f;
}

/* The colour a denoiser's albedo image takes where an eye path ends on this material: the
 * diffuse albedo (plastic's base), a conductor's reflectance; 1 for mirrors and glass, which
 * eye paths pass through. */
INLINE float3 materialReflectance(GLOBAL const Material* m, float3 albedo) {
    switch ((MaterialType)m->type) {
    case MATERIAL_DIFFUSE:
    case MATERIAL_PLASTIC:
        return albedo;
    case MATERIAL_CONDUCTOR:
        return XYZ(m->color);
    case MATERIAL_MIRROR:
    case MATERIAL_DIELECTRIC:
        return MAKE_FLOAT3(1.0f, 1.0f, 1.0f);
    }
    return MAKE_FLOAT3(1.0f, 1.0f, 1.0f);
}

/* Whether its scattering is Lambertian (photons may then be bounced by a guided strategy
 * in place of sampleMaterial's cosine lobe: kernels/bounce_guiding.h). */
INLINE int materialIsLambertian(GLOBAL const Material* m) { return m->type == MATERIAL_DIFFUSE; }

/* The part of a HitPoint's weight that does not depend on where light comes from: albedo / pi
 * on a diffuse surface (its albedo at the hit); albedo coat.w / pi on plastic
 * (the eye side's 1 - F_o is the eye pass's: hitPointCoatReflectance); the colour of a glossy
 * conductor, whose lobe and Fresnel term materialResponse gives per direction. */
INLINE float3 hitPointWeight(GLOBAL const Material* m, float3 albedo) {
    switch ((MaterialType)m->type) {
    case MATERIAL_DIFFUSE:
        return albedo * (1.0f / PI_F);
    case MATERIAL_PLASTIC:
        return albedo * (m->coat.w / PI_F);
    case MATERIAL_CONDUCTOR:
    case MATERIAL_MIRROR:
    case MATERIAL_DIELECTRIC:
        return XYZ(m->color);
    }
    return XYZ(m->color);
}

/* What a HitPoint with this material returns toward wo of light arriving from wi (a unit
 * vector toward where it comes from), per unit of its hitPointWeight: 1 on a diffuse
 * surface, the GGX lobe times the Fresnel term on a glossy conductor, the coat's
 * transmission 1 - F(cos_i) on plastic. */
INLINE float3 materialResponse(GLOBAL const Material* m, float3 normal, float3 wo, float3 wi) {
    switch ((MaterialType)m->type) {
    case MATERIAL_DIFFUSE:
        return MAKE_FLOAT3(1.0f, 1.0f, 1.0f);
    case MATERIAL_CONDUCTOR: {
        ShadingFrame frame = shadingFrame(normal);
        float3 localWo = toLocal(frame, wo), localWi = toLocal(frame, wi);
        float lobe = conductorBsdf(localWo, localWi, m->roughness);
        if (lobe == 0.0f) return MAKE_FLOAT3(0.0f, 0.0f, 0.0f);
        return conductorFresnel(m, dot(localWo, reflectionHalfVector(localWo, localWi))) * lobe;
    }
    case MATERIAL_PLASTIC: {
        /* What the coat lets in from wi; light from below the surface does not reach the base. */
        float cosine = dot(wi, normal);
        float transmitted = cosine > 0.0f ? 1.0f - plasticCoatReflectance(m, cosine) : 0.0f;
        return MAKE_FLOAT3(transmitted, transmitted, transmitted);
    }
    case MATERIAL_MIRROR:
    case MATERIAL_DIELECTRIC:
        return MAKE_FLOAT3(0.0f, 0.0f, 0.0f);
    }
    return MAKE_FLOAT3(0.0f, 0.0f, 0.0f);
}

#endif
