/* Eye pass. Fixed (the thesis): one camera ray through each pixel centre, split at mirrors
 * and glass with the Fresnel weights (depth-first, so the stack never holds more than
 * maxDepth + 1 rays), a HitPoint at the first diffuse surface of every branch.
 * Stochastic (EYE_STOCHASTIC, SPPM): each iteration one path per pixel from a random point
 * of its filter, choosing reflection or refraction at glass with the Fresnel probability,
 * so the pixel gets at most one HitPoint per iteration, written to its own slot. */
#include "shared/camera.h"
#include "shared/environment.h"
#include "shared/estimator.h"
#include "shared/geometry.h"
#include "shared/materials.h"
#include "shared/optics.h"
#include "shared/textures.h"
#include "pixel_sample.h"
#include "scene_view.h"

typedef struct {
    float3 origin;
    float3 direction;
    float3 weight;
    int depth;
    float distance; /* along the path so far: the pixel's footprint grows with it */
    /* Scales the emission its first segment sees: where a stochastic path chose this branch
     * at glass, the emission of both branches' first segments is counted with their Fresnel
     * weights (the other one traced at once), so a light seen in a glass ball's reflection
     * needs no luck in the branch choice. */
    float emissionScale;
} EyeRay;

/* What an eye ray meets: the distance (NO_HIT: nothing), the primitive (-1 for a sphere
 * light, which eye rays see but which blocks nothing else), and the radiance it sees emitted
 * there: a sphere light, the front of an emitting shape (the side its normal faces), or the
 * environment where the ray leaves the scene. Shadow
 * rays sample direct light at HitPoints; eye paths see lights directly or through mirrors
 * and glass, which shadow rays cannot. */
static inline float traceEyeRay(const SceneView* scene, float3 origin, float3 direction, RayHit* met, float3* emitted) {
    __global const Light* lights = scene->lights;
    int lightCount = scene->lightCount;
    float t = traceSceneRay(scene, origin, direction, NO_HIT, 0, met);
    *emitted = (float3)(0.0f);
#ifdef HAS_SPHERE_LIGHTS
    int lightHit = -1;
    for (int i = 0; i < lightCount; ++i) {
        if (lights[i].type != LIGHT_SPHERE || lights[i].isShape) continue; /* shapes are met in the BVH */
        float tLight = intersectSphere(lights[i].position.xyz, lights[i].position.w, origin, direction, 0.0f, t);
        if (tLight < t) {
            t = tLight;
            lightHit = i;
        }
    }
    if (lightHit >= 0) {
        met->primitive = -1;
        *emitted = lights[lightHit].radiance.xyz;
        return t;
    }
#endif
#if defined(HAS_ENVIRONMENT) || defined(HAS_SUN_DISCS)
    /* Leaving the scene: the environment's radiance, and a sun's where the ray is within its disc.
     * Within the disc: 1 - cos <= 1 - cos theta, tested as |direction - toward the sun|^2 =
     * 2 (1 - cos), whose digits survive: 1 + dot rounds to 0 within 2.4e-4 rad of the axis,
     * which made a smaller sun look that large. */
    if (t == NO_HIT) {
        for (int i = 0; i < lightCount; ++i) {
            if (lights[i].type == LIGHT_ENVIRONMENT) *emitted += environmentRadiance(lights + i, scene->textureImages, scene->texels, direction);
            float3 offAxis = direction + lights[i].edge1.xyz;
            if (lights[i].type == LIGHT_DIRECTIONAL && lights[i].edge2.x > 0.0f && dot(offAxis, offAxis) <= 2.0f * lights[i].edge2.x)
                *emitted += lights[i].radiance.xyz * lights[i].edge2.z;
        }
        return t;
    }
#endif
#ifdef HAS_EMITTING_SHAPES
    /* Emitting shapes are never instanced (the loader refuses it): the primitive is in world coordinates. */
    if (t != NO_HIT && met->instance < 0 && scene->primitives[met->primitive].emitter > 0) {
        Primitive primitive = scene->primitives[met->primitive];
        if (emitsToward(&primitive, origin, direction, t)) *emitted = lights[primitive.emitter - 1].radiance.xyz;
    }
#endif
    return t;
}

static inline void pushEyeRay(EyeRay* stack, int* stackSize, EyeRay ray) {
    if (fmax(ray.weight.x, fmax(ray.weight.y, ray.weight.z)) >= MIN_PATH_WEIGHT) stack[(*stackSize)++] = ray;
}

__kernel void eyePass(SCENE_PARAMETERS __global const Camera* camera, __global HitPoint* hitPoints,
                      volatile __global uint* hitPointCount, __global float4* emission, __global HitPointState* states,
                      EyePassParameters parameters) {
    SceneView scene = SCENE_VIEW(parameters.lightCount);
    ulong seed = parameters.seed;
    uint iteration = parameters.iteration;
    int pixel = (int)(parameters.firstPixel + get_global_id(0));
    if (pixel >= (int)parameters.pixelEnd) return;
    int x = pixel % camera->width, y = pixel / camera->width;
    /* Pixel width at unit distance: the footprint of an eye path is this times its length. */
    float pixelAngle = 2.0f * length(camera->up.xyz) / camera->height;

    /* EYE_STACK_SIZE >= maxDepth + 2, rounded up to a power of two so that few program
     * variants serve every depth. */
    EyeRay stack[EYE_STACK_SIZE];
    int stackSize = 1;
#ifdef EYE_STOCHASTIC
    /* The point in the pixel's filter and on the lens: Halton over the iterations, rotated per pixel. */
    Rng pixelRng = pixelRotations(seed, pixel);
    float rasterX, rasterY, lensU, lensV;
    pixelSample(camera, pixel, iteration, &pixelRng, &rasterX, &rasterY, &lensU, &lensV);
    PathSampler sampler;
    sampler.rng = rngCreate(seed ^ 0xE7E9A55UL, ((ulong)(iteration + 1) << 32) + pixel);
    sampler.stratified[0] = rotatedHalton(iteration, 11, rngNextFloat(&pixelRng));
    sampler.stratified[1] = rotatedHalton(iteration, 13, rngNextFloat(&pixelRng));
    sampler.stratified[2] = rotatedHalton(iteration, 17, rngNextFloat(&pixelRng));
    sampler.used = 0;
    hitPoints[pixel].pixel = -1; /* none yet */
#else
    float rasterX = x + 0.5f, rasterY = y + 0.5f, lensU = 0.5f, lensV = 0.5f; /* the thesis' pinhole */
    PathSampler sampler = randomPathSampler(rngCreate(seed ^ 0xE7E9A55UL, (ulong)pixel)); /* glossy vertices only */
#endif
    float3 origin, direction;
    cameraRay(camera, rasterX, rasterY, lensU, lensV, &origin, &direction);
    stack[0].origin = origin;
    stack[0].direction = direction;
    stack[0].weight = (float3)(1.0f);
    stack[0].depth = 0;
    stack[0].distance = 0.0f;
    stack[0].emissionScale = 1.0f;
    float3 emitted = (float3)(0.0f);

    while (stackSize > 0) {
        EyeRay ray = stack[--stackSize];
        RayHit met;
        float3 lightSeen;
        float t = traceEyeRay(&scene, ray.origin, ray.direction, &met, &lightSeen);
        emitted += ray.weight * ray.emissionScale * lightSeen;
        if (t == NO_HIT || met.primitive < 0) continue; /* a sphere light (seen, blocking nothing else) or nothing */
        SurfacePoint surface = surfacePoint(&scene, met, ray.origin, ray.direction, t);
        __global const Material* material = surface.material;
        SurfaceHit hit = surface.hit;
        float3 albedo = surface.albedo, point = hit.point, facing = surface.facing, shadingFacing = surface.shadingFacing;
        int entering = surface.entering;
        float distance = ray.distance + t;

        if (materialHoldsHitPoints(material)) {
            float3 weight = ray.weight * hitPointWeight(material, albedo);
            float coat = hitPointCoatReflectance(material, -ray.direction, shadingFacing);
            if (coat > 0.0f) {
                /* A coat mirrors part of the path before the HitPoint takes the rest. */
                EyeRay mirrored;
                mirrored.origin = point + facing * hit.offset;
                mirrored.direction = reflectDirection(ray.direction, shadingFacing);
                mirrored.weight = ray.weight * material->coat.xyz;
                if (dot(mirrored.direction, facing) <= 0.0f) mirrored.weight = (float3)(0.0f); /* below the surface */
                mirrored.depth = ray.depth + 1;
                mirrored.distance = distance;
                int followed = ray.depth < parameters.maxDepth;
#ifdef EYE_STOCHASTIC
                /* One of the two, chosen with the coat's probability; the first segment of
                 * the mirrored one is looked along either way, for emission (EyeRay.emissionScale). */
                if (nextDecision(&sampler) < coat) {
                    mirrored.emissionScale = coat;
                    if (followed) pushEyeRay(stack, &stackSize, mirrored);
                    continue;
                }
#if defined(HAS_SPHERE_LIGHTS) || defined(HAS_EMITTING_SHAPES) || defined(HAS_ENVIRONMENT) || defined(HAS_SUN_DISCS)
                if (followed) {
                    RayHit unused;
                    float3 mirroredLight;
                    traceEyeRay(&scene, mirrored.origin, mirrored.direction, &unused, &mirroredLight);
                    emitted += mirrored.weight * coat * mirroredLight;
                }
#endif
#else
                /* The thesis' pass follows both: the mirrored ray and the HitPoint, each weighted. */
                mirrored.weight *= coat;
                mirrored.emissionScale = 1.0f;
                if (followed) pushEyeRay(stack, &stackSize, mirrored);
                weight *= 1.0f - coat;
#endif
            }
#ifndef STORE_ZERO_WEIGHT
            /* A black surface reflects nothing: its HitPoint would only slow the photon pass. */
            if (weight.x == 0.0f && weight.y == 0.0f && weight.z == 0.0f) continue;
#endif
            float footprint = distance * pixelAngle;
#ifdef EYE_STOCHASTIC
            uint index = pixel;
            /* The pixel's first HitPoint sets its R0 (radiusFootprints > 0: auto). */
            if (parameters.radiusFootprints > 0.0f && states[pixel].radius2 == 0.0f)
                states[pixel].radius2 = autoInitialRadius2(footprint, parameters.radiusFootprints);
#else
            uint index = atomic_inc(hitPointCount);
#endif
            if (index < parameters.capacity) {
                __global HitPoint* hitPoint = hitPoints + index;
                hitPoint->position = (float4)(point, hit.offset); /* w: the spawn offset of shadow rays */
                hitPoint->normal = (float4)(facing, footprint);
                hitPoint->weight = (float4)(weight, 0.0f);
                hitPoint->outgoing = (float4)(-ray.direction, materialIsLambertian(material) ? 0.0f : 1.0f);
                hitPoint->pixel = pixel;
                hitPoint->state = pixel; /* the fixed eye pass's host gives each its own */
                hitPoint->material = surface.materialIndex;
                hitPoint->shadingNormal = encodeOctahedral(shadingFacing);
            }
            continue;
        }
        if (ray.depth >= parameters.maxDepth) continue;
        MaterialSample next = sampleMaterial(material, -ray.direction, shadingFacing, entering, albedo, &sampler);
        keepToTheSurfaceSides(&next, facing);
        EyeRay chosen, other;
        chosen.origin = point + (next.transmitted ? -facing : facing) * hit.offset;
        chosen.direction = next.direction;
        chosen.depth = ray.depth + 1;
        chosen.distance = distance;
        chosen.emissionScale = 1.0f;
        other = chosen;
        other.origin = point + (next.otherTransmitted ? -facing : facing) * hit.offset;
        other.direction = next.otherDirection;
        int split = next.otherWeight.x > 0.0f || next.otherWeight.y > 0.0f || next.otherWeight.z > 0.0f;
#ifdef EYE_STOCHASTIC
        /* One branch, chosen with its probability: the weight keeps its size. */
#if defined(HAS_SPHERE_LIGHTS) || defined(HAS_EMITTING_SHAPES) || defined(HAS_ENVIRONMENT) || defined(HAS_SUN_DISCS)
        /* The other branch's first segment, for its emission only (see EyeRay.emissionScale). */
        if (split) {
            RayHit unused;
            float3 otherLight;
            traceEyeRay(&scene, other.origin, other.direction, &unused, &otherLight);
            emitted += ray.weight * next.otherWeight * (1.0f - next.branchProbability) * otherLight;
            chosen.emissionScale = next.branchProbability;
        }
#endif
        chosen.weight = ray.weight * next.weight;
        pushEyeRay(stack, &stackSize, chosen);
#else
        /* The thesis' eye pass follows both branches of a smooth dielectric, each weighted. */
        chosen.weight = ray.weight * next.weight * (split ? next.branchProbability : 1.0f);
        pushEyeRay(stack, &stackSize, chosen);
        if (split) {
            other.weight = ray.weight * next.otherWeight * (1.0f - next.branchProbability);
            pushEyeRay(stack, &stackSize, other);
        }
#endif
    }
#ifdef EYE_STOCHASTIC
    emission[pixel] += (float4)(emitted, 0.0f); /* summed over iterations, averaged by the host */
#else
    emission[pixel] = (float4)(emitted, 0.0f);
#endif
}
