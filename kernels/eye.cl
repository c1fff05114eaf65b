/* Eye pass: one camera ray through each pixel centre, split at mirrors and glass with the
 * Fresnel weights (depth-first, so the stack never holds more than maxDepth + 1 rays); a
 * HitPoint is stored at the first diffuse surface of every branch. */
#include "shared/geometry.h"
#include "shared/optics.h"

typedef struct {
    float3 origin;
    float3 direction;
    float3 weight;
    int depth;
} EyeRay;

__kernel void eyePass(__global const Primitive* primitives, __global const BvhNode* nodes,
                      __global const Material* materials, __global const Light* lights,
                      int lightCount, __global const Camera* camera,
                      __global HitPoint* hitPoints, volatile __global uint* hitPointCount,
                      uint capacity, __global float4* emission, int maxDepth) {
    int pixel = get_global_id(0);
    if (pixel >= camera->width * camera->height) return;
    int x = pixel % camera->width, y = pixel / camera->width;
    float ndcX = 2.0f * (x + 0.5f) / camera->width - 1.0f;
    float ndcY = 1.0f - 2.0f * (y + 0.5f) / camera->height;

    /* EYE_STACK_SIZE >= maxDepth + 2, rounded up to a power of two so that few program
     * variants serve every depth. */
    EyeRay stack[EYE_STACK_SIZE];
    int stackSize = 1;
    stack[0].origin = camera->eye.xyz;
    stack[0].direction = normalize(camera->forward.xyz + camera->right.xyz * ndcX + camera->up.xyz * ndcY);
    stack[0].weight = (float3)(1.0f);
    stack[0].depth = 0;
    float3 emitted = (float3)(0.0f);

    while (stackSize > 0) {
        EyeRay ray = stack[--stackSize];
        int primitiveIndex;
        float t = traceRay(nodes, primitives, ray.origin, ray.direction, 0.0f,
                           NO_HIT, 0, &primitiveIndex);
#ifdef HAS_SPHERE_LIGHTS
        /* Area lights are seen by eye rays but do not block photons or shadow rays. */
        int lightHit = 0;
        for (int i = 0; i < lightCount; ++i) {
            if (lights[i].type != LIGHT_SPHERE) continue;
            float tLight = intersectSphere(lights[i].position.xyz, lights[i].position.w,
                                           ray.origin, ray.direction, 0.0f, t);
            if (tLight < t) {
                t = tLight;
                lightHit = i + 1;
            }
        }
        if (lightHit) {
            emitted += ray.weight * lights[lightHit - 1].radiance.xyz;
            continue;
        }
#endif
        if (t == NO_HIT) continue;
        __global const Primitive* primitive = primitives + primitiveIndex;
        __global const Material* material = materials + primitive->material;
        SurfaceHit hit = surfaceHit(primitive, ray.origin, ray.direction, t);
        float3 point = hit.point, normal = hit.normal;
        int entering = dot(ray.direction, normal) < 0.0f;
        float3 facing = entering ? normal : -normal;

        if (material->type == MATERIAL_DIFFUSE) {
            float3 weight = ray.weight * material->color.xyz * (1.0f / PI_F);
#ifndef STORE_ZERO_WEIGHT
            /* A black surface reflects nothing: its HitPoint would only slow the photon pass. */
            if (weight.x == 0.0f && weight.y == 0.0f && weight.z == 0.0f) continue;
#endif
            uint index = atomic_inc(hitPointCount);
            if (index < capacity) {
                __global HitPoint* hitPoint = hitPoints + index;
                hitPoint->position = (float4)(point, hit.offset); /* w: the spawn offset of shadow rays */
                hitPoint->normal = (float4)(facing, 0.0f);
                hitPoint->weight = (float4)(weight, 0.0f);
                hitPoint->pixel = pixel;
            }
            continue;
        }
        if (ray.depth >= maxDepth) continue;
        EyeRay reflected;
        reflected.origin = point + facing * hit.offset;
        reflected.direction = reflectDirection(ray.direction, facing);
        reflected.depth = ray.depth + 1;
#ifdef HAS_MIRROR
        if (material->type == MATERIAL_MIRROR) {
            reflected.weight = ray.weight * material->color.xyz;
            if (fmax(reflected.weight.x, fmax(reflected.weight.y, reflected.weight.z)) >= MIN_PATH_WEIGHT)
                stack[stackSize++] = reflected;
            continue;
        }
#endif
#ifdef HAS_GLASS
        float eta = entering ? 1.0f / material->ior : material->ior;
        float cosIncident = -dot(ray.direction, facing), cosTransmitted;
        float reflectance = fresnelDielectric(cosIncident, eta, &cosTransmitted);
        reflected.weight = ray.weight * reflectance;
        if (fmax(reflected.weight.x, fmax(reflected.weight.y, reflected.weight.z)) >= MIN_PATH_WEIGHT)
            stack[stackSize++] = reflected;
        if (reflectance < 1.0f) {
            EyeRay refracted;
            refracted.origin = point - facing * hit.offset;
            refracted.direction = refractDirection(ray.direction, facing, eta, cosIncident, cosTransmitted);
            refracted.weight = ray.weight * (1.0f - reflectance) * material->color.xyz;
            refracted.depth = ray.depth + 1;
            if (fmax(refracted.weight.x, fmax(refracted.weight.y, refracted.weight.z)) >= MIN_PATH_WEIGHT)
                stack[stackSize++] = refracted;
        }
#endif
    }
    emission[pixel] = (float4)(emitted, 0.0f);
}
