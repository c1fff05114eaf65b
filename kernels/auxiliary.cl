/* The auxiliary pass (AOVs, for denoisers): per pixel and iteration, one path from the same
 * filter and lens point as the stochastic eye pass, through mirrors and glass (choosing a
 * branch as the stochastic eye pass does) to the first surface that holds HitPoints, which
 * adds the path weight times its reflectance (albedo), its shading normal on the eye's side
 * and the path length to it (depth) into per-pixel sums. A path that leaves the scene, or
 * ends on glass after maxDepth vertices, adds zeros; the host divides by the iterations. */
#include "pixel_sample.h"
#include "scene_view.h"
#include "shared/materials.h"
#include "shared/textures.h"

__kernel void auxiliaryPass(SCENE_PARAMETERS __global const Camera* camera, __global float4* albedoSum,
                            __global float4* normalDepthSum, AuxiliaryParameters parameters) {
    int pixel = (int)(parameters.firstPixel + get_global_id(0));
    if (pixel >= (int)parameters.pixelEnd) return;
    SceneView scene = SCENE_VIEW(parameters.lightCount);
    Rng pixelRng = pixelRotations(parameters.seed, pixel);
    float rasterX, rasterY, lensU, lensV;
    pixelSample(camera, pixel, parameters.iteration, &pixelRng, &rasterX, &rasterY, &lensU, &lensV);
    float3 origin, direction;
    cameraRay(camera, rasterX, rasterY, lensU, lensV, &origin, &direction);
    PathSampler sampler = randomPathSampler(rngCreate(parameters.seed ^ 0xA0F5UL, ((ulong)(parameters.iteration + 1) << 32) + pixel));
    float3 weight = (float3)(1.0f);
    float distance = 0.0f;
    for (int depth = 0; depth <= parameters.maxDepth; ++depth) {
        RayHit met;
        float t = traceSceneRay(&scene, origin, direction, NO_HIT, 0, &met);
        if (t == NO_HIT) return;
        SurfacePoint surface = surfacePoint(&scene, met, origin, direction, t);
        __global const Material* material = surface.material;
        float3 albedo = surface.albedo, facing = surface.facing, shadingFacing = surface.shadingFacing;
        SurfaceHit hit = surface.hit;
        distance += t;
        if (materialHoldsHitPoints(material)) {
            albedoSum[pixel] += (float4)(weight * materialReflectance(material, albedo), 0.0f);
            normalDepthSum[pixel] += (float4)(shadingFacing, distance);
            return;
        }
        MaterialSample next = sampleMaterial(material, -direction, shadingFacing, surface.entering, albedo, &sampler);
        keepToTheSurfaceSides(&next, facing);
        weight *= next.weight;
        if (fmax(weight.x, fmax(weight.y, weight.z)) <= 0.0f) return;
        origin = hit.point + (next.transmitted ? -facing : facing) * hit.offset;
        direction = next.direction;
    }
}
