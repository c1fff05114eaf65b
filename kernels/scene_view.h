/* The scene as one value: a tracing kernel takes SCENE_PARAMETERS first (the buffers of
 * SCENE_BUFFERS, kernels/shared/pass_parameters.h, in that order) and gathers them with
 * SCENE_VIEW, so the functions below it take one SceneView instead of eight pointers. */
#ifndef PPMCL_SCENE_VIEW_H
#define PPMCL_SCENE_VIEW_H

#include "shared/geometry.h"
#include "shared/materials.h"
#include "shared/pass_parameters.h"
#include "shared/textures.h"
#include "shared/types.h"

#define SCENE_VIEW_FIELD(type, name) __global const type* name;
typedef struct {
    SCENE_BUFFERS(SCENE_VIEW_FIELD)
    int lightCount;
} SceneView;
#undef SCENE_VIEW_FIELD

/* Each buffer as a parameter, each followed by a comma: the kernel's own arguments follow. */
#define SCENE_PARAMETER(type, name) __global const type* name,
#define SCENE_PARAMETERS SCENE_BUFFERS(SCENE_PARAMETER)
#define SCENE_INITIALISER(type, name) name,
#define SCENE_VIEW(lightCountValue) {SCENE_BUFFERS(SCENE_INITIALISER) (lightCountValue)}

/* What a ray met: the primitive, and the instance it was met in (-1: the scene's own). */
typedef struct {
    int primitive;
    int instance;
} RayHit;

static inline float traceSceneRay(const SceneView* scene, float3 origin, float3 direction, float tMax, int anyHit, RayHit* hit) {
    return traceRay(scene->nodes, scene->primitives, scene->instances, origin, direction, 0.0f, tMax, anyHit, &hit->primitive,
                    &hit->instance);
}

/* Whether anything lies on the ray before tMax (a shadow ray). */
static inline int occluded(const SceneView* scene, float3 origin, float3 direction, float tMax) {
    RayHit unused;
    return traceSceneRay(scene, origin, direction, tMax, 1, &unused) != NO_HIT;
}

/* The primitive a ray met, in world coordinates: a private copy that the code after the hit reads. */
static inline Primitive hitPrimitive(const SceneView* scene, RayHit hit) {
#ifdef HAS_INSTANCES
    if (hit.instance >= 0) return instancePrimitive(scene->primitives + hit.primitive, scene->instances + hit.instance);
#endif
    return scene->primitives[hit.primitive];
}

/* A surface point as every pass reads it after a hit: where (moved onto the surface), its
 * material and the albedo there, and its sides toward the arriving ray. */
typedef struct {
    SurfaceHit hit;
    int materialIndex;
    __global const Material* material;
    float3 albedo;
    int entering;         /* the ray arrives on the outward normal's side */
    float3 facing;        /* the geometric normal on the arriving side */
    float3 shadingFacing; /* the shading normal on that side */
} SurfacePoint;

static inline SurfacePoint surfacePoint(const SceneView* scene, RayHit met, float3 origin, float3 direction, float t) {
    SurfacePoint s;
    Primitive primitive = hitPrimitive(scene, met);
    s.materialIndex = primitive.material;
    s.material = scene->materials + primitive.material;
    s.hit = surfaceHit(&primitive, origin, direction, t);
#ifdef HAS_MESH_UVS
    meshTextureCoordinates(&primitive, scene->triangleUvs, &s.hit);
#endif
    s.albedo = materialAlbedo(s.material, s.hit.u, s.hit.v, scene->textureImages, scene->texels);
    s.entering = dot(direction, s.hit.normal) < 0.0f;
    s.facing = s.entering ? s.hit.normal : -s.hit.normal;
    s.shadingFacing = surfaceShadingSide(s.hit, s.entering, -direction);
    return s;
}

#endif
