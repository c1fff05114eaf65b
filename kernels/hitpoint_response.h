/* What a HitPoint returns toward the eye of light arriving from `incoming` (a unit vector
 * from the HitPoint toward where the light comes from), per unit of its stored weight: its
 * material's response (kernels/shared/materials.h), skipped on a diffuse surface, where it is
 * 1 (outgoing.w = 0; glossy conductors and plastic have 1). Photon deposits and shadow rays both ask it, so the two agree. */
#ifndef PPMCL_HITPOINT_RESPONSE_H
#define PPMCL_HITPOINT_RESPONSE_H

#include "shared/geometry.h"
#include "shared/materials.h"
#include "shared/types.h"

static inline float3 hitPointResponse(__global const HitPoint* hitPoint, __global const Material* materials, float3 incoming) {
#if defined(HAS_CONDUCTOR) || defined(HAS_PLASTIC)
    if (hitPoint->outgoing.w > 0.0f)
#ifdef HAS_SHADING_NORMALS
        return materialResponse(materials + hitPoint->material, decodeOctahedral(hitPoint->shadingNormal), hitPoint->outgoing.xyz,
                                incoming);
#else
        return materialResponse(materials + hitPoint->material, hitPoint->normal.xyz, hitPoint->outgoing.xyz, incoming);
#endif
#endif
    return (float3)(1.0f);
}

#endif
