/* Photon pass: one work-item traces one photon from a light (chosen in proportion to power,
 * its direction guided toward geometry and specular shapes: emission.h) through mirrors,
 * glass and diffuse bounces (Russian roulette, guided toward specular shapes:
 * bounce_guiding.h; maxDepth interactions), and at every diffuse hit updates each HitPoint
 * within its current radius. */
#include "bounce_guiding.h"
#include "emission.h"
#include "hitpoint_response.h"
#include "hitpoint_update.h"
#include "shared/kdtree.h"
#include "shared/materials.h"
#include "shared/optics.h"
#include "shared/textures.h"
#include "scene_view.h"

/* HitPoints receive only photons that land on a surface facing their way, within 60 degrees:
 * not those on the other side, nor those on another wall that meets theirs at an edge. */
#define NORMAL_COSINE_MIN 0.5f

/* What photons deposit into: the HitPoints, their statistics and their kd-tree, and the
 * radius schedule the statistics shrink by. */
typedef struct {
    __global const HitPoint* hitPoints;
    __global HitPointState* states;
    __global const KdNode* kdNodes;
    __global const float* kdMaxRadius2;
    __global const float* radius2Table;
    ScheduleTail schedule;
    int kdFirstLeaf;
} HitPointView;

static inline void depositPhoton(float3 point, float3 facing, float3 direction, float3 flux, const HitPointView* view,
                          __global const Material* materials) {
    __global const HitPoint* hitPoints = view->hitPoints;
    __global const KdNode* kdNodes = view->kdNodes;
    __global const float* kdMaxRadius2 = view->kdMaxRadius2;
    int kdFirstLeaf = view->kdFirstLeaf;
    __global const float4* leafPoints = kdLeafPoints(kdNodes, kdFirstLeaf);
#ifdef NO_DEPOSITS
    return;
#endif
    for (int leaf = kdFindLeaf(0, point, kdNodes, kdMaxRadius2, kdFirstLeaf); leaf >= 0;
         leaf = kdFindLeaf(kdSkipSubtree(leaf), point, kdNodes, kdMaxRadius2, kdFirstLeaf)) {
        int end = kdNodes[leaf].first + kdNodes[leaf].count;
        float leafRadius2 = kdMaxRadius2[leaf];
        for (int i = kdNodes[leaf].first; i < end; ++i) {
            float4 leafPoint = leafPoints[i];
            float3 offset = point - leafPoint.xyz;
            float distance2 = dot(offset, offset);
            /* Beyond every radius in the leaf, or on the other side: no update, so no response
             * (a GGX evaluation at a glossy HitPoint) is computed for it. (Testing the
             * HitPoint's own radius first, from its statistics, was no faster.) */
            if (distance2 > leafRadius2 || dot(hitPoints[i].normal.xyz, facing) <= NORMAL_COSINE_MIN) continue;
            /* The statistics' index comes with the position, not from the HitPoint's second
             * cache line. */
            __global HitPointState* state = view->states + kdLeafState(leafPoint.w);
            float3 weight = hitPoints[i].weight.xyz * hitPointResponse(hitPoints + i, materials, -direction);
#ifdef HAS_SHADING_NORMALS
            /* The photons' density counts flux per area, cos with the geometric normal; the
             * shading normal's cosine is what the HitPoint's BSDF weighs (Veach, 5.3). */
            weight = weight * (fabs(dot(direction, decodeOctahedral(hitPoints[i].shadingNormal))) /
                               fmax(fabs(dot(direction, hitPoints[i].normal.xyz)), 1e-4f));
#endif
            updateHitPoint(state, distance2, flux * weight, view->radius2Table, view->schedule);
        }
    }
}

__kernel void tracePhotons(SCENE_PARAMETERS __global const EmissionCone* cones, __global const float4* specularSpheres,
                           __global const HitPoint* hitPoints, __global HitPointState* states, __global const KdNode* kdNodes,
                           __global const float* kdMaxRadius2, __global const float* radius2Table,
                           PhotonPassParameters parameters) {
    uint id = get_global_id(0);
    if (id >= parameters.photonCount) return;
    SceneView scene = SCENE_VIEW(parameters.lightCount);
    HitPointView deposits = {hitPoints, states, kdNodes, kdMaxRadius2, radius2Table, parameters.schedule, parameters.kdFirstLeaf};
    int specularSphereCount = parameters.specularSphereCount;
    float causticBoost = parameters.causticBoost;
    PathSampler sampler = randomPathSampler(rngCreate(parameters.seed, parameters.firstPhoton + id));
    float3 origin, direction, flux;
    EmissionStratum stratum = emissionStratum(parameters.seed, parameters.firstPhoton + id);
    emitPhoton(&scene, cones, specularSpheres, specularSphereCount, causticBoost, &sampler.rng, stratum, &origin, &direction, &flux);
    if (flux.x == 0.0f && flux.y == 0.0f && flux.z == 0.0f) return;

    for (int depth = 0; depth < parameters.maxDepth; ++depth) {
        RayHit met;
        float t = traceSceneRay(&scene, origin, direction, NO_HIT, 0, &met);
        if (t == NO_HIT) return;
        SurfacePoint surface = surfacePoint(&scene, met, origin, direction, t);
        __global const Material* material = surface.material;
        SurfaceHit hit = surface.hit;
        float3 albedo = surface.albedo, point = hit.point, facing = surface.facing, shadingFacing = surface.shadingFacing;
        int entering = surface.entering;
        if (materialHoldsHitPoints(material)) {
#ifdef DIRECT_BY_RAYS
            /* Light straight from a light source is sampled by shadow rays instead. */
            if (depth > 0)
#endif
                depositPhoton(point, facing, direction, flux, &deposits, materials);
        }
#ifdef HAS_BOUNCE_GUIDING
        if (materialIsLambertian(material)) {
            float survival = fmax(albedo.x, fmax(albedo.y, albedo.z));
            if (rngNextFloat(&sampler.rng) >= survival) return;
            float bounceWeight;
            direction = guidedBounce(point, facing, specularSpheres, specularSphereCount, causticBoost, &sampler.rng, &bounceWeight);
            if (bounceWeight == 0.0f) return;
            flux *= albedo / survival * bounceWeight;
            origin = point + facing * hit.offset;
            continue;
        }
#endif
        MaterialSample next = sampleMaterial(material, -direction, shadingFacing, entering, albedo, &sampler);
        keepToTheSurfaceSides(&next, facing);
#ifdef HAS_SHADING_NORMALS
        /* Light travels the other way than the eye's importance: Veach's adjoint BSDF for
         * shading normals (thesis, 5.3), |wo.ns| |wi.ng| / (|wo.ng| |wi.ns|). */
        next.weight = next.weight * adjointShadingFactor(-direction, next.direction, facing, shadingFacing);
#endif
        /* Russian roulette where the photon has just been stored (so the flux never grows:
         * weights are at most 1); through mirrors and glass it keeps its path and is scaled,
         * since caustic photons are the scarce ones. */
        float survival = fmax(next.weight.x, fmax(next.weight.y, next.weight.z));
        if (survival <= 0.0f) return;
        if (materialHoldsHitPoints(material) && survival < 1.0f) {
            if (rngNextFloat(&sampler.rng) >= survival) return;
            flux *= next.weight / survival;
        } else {
            flux *= next.weight;
        }
        origin = point + (next.transmitted ? -facing : facing) * hit.offset;
        direction = next.direction;
    }
}
