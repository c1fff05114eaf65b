#include "device/kernel_options.h"

#include <algorithm>

#include "scene/emission_guide.h"


namespace ppmcl {

bool accumulatesInDouble(const RenderSettings& settings, const DeviceDescription& device) {
    return settings.doubleSums && device.fp64 && device.int64Atomics;
}

bool takesUpdateLocks(const DeviceDescription& device) {
#if defined(__x86_64__) || defined(_M_X64)
    return device.type == "CPU" && device.platform.find("Portable Computing Language") != std::string::npos;
#else
    (void)device;
    return false;
#endif
}

int eyeStackSize(const RenderSettings& settings) {
    // A stochastic eye path never branches: it pops its ray and pushes at most one.
    if (settings.eye == EyeMode::Stochastic) return 2;
    int stack = 4;
    while (stack < settings.maxDepth + 2) stack *= 2;
    return stack;
}

std::vector<KernelOption> kernelOptions(const Scene& scene, const RenderSettings& settings,
                                        const DeviceDescription& device, const EmissionGuide& guide) {
    std::vector<KernelOption> options;
    auto add = [&](bool condition, const std::string& define, const std::string& why) {
        if (condition) options.push_back({define, why});
    };
    add(scene.hasPrimitive(PRIMITIVE_SPHERE), "HAS_SPHERES", "the scene has spheres");
    add(scene.hasPrimitive(PRIMITIVE_QUAD) || scene.hasPrimitive(PRIMITIVE_TRIANGLE) || scene.hasPrimitive(PRIMITIVE_INSTANCE),
        "HAS_PARALLELOGRAMS", "the scene has quads or triangles");
    add(scene.hasPrimitive(PRIMITIVE_INSTANCE), "HAS_INSTANCES", "meshes are instanced (a two-level BVH)");
    add(scene.hasMaterial(MATERIAL_MIRROR), "HAS_MIRROR", "a shape is a mirror");
    add(scene.hasMaterial(MATERIAL_DIELECTRIC), "HAS_GLASS", "a shape is a dielectric (glass)");
    add(scene.hasMaterial(MATERIAL_CONDUCTOR), "HAS_CONDUCTOR", "a shape is a rough conductor");
    add(scene.hasMaterial(MATERIAL_PLASTIC), "HAS_PLASTIC", "a shape is plastic (a diffuse base under a coat)");
    add(scene.hasTexture(), "HAS_TEXTURES", "an albedo is a checkerboard or an image (texture coordinates at every hit)");
    add(!scene.triangleUvs.empty(), "HAS_MESH_UVS", "a textured mesh has texture coordinates");
    add(scene.hasLight(LIGHT_SPHERE), "HAS_SPHERE_LIGHTS", "the scene has sphere lights");
    add(scene.hasLight(LIGHT_QUAD), "HAS_QUAD_LIGHTS", "a quad emits light");
    add(scene.hasLight(LIGHT_MESH), "HAS_MESH_LIGHTS", "a mesh emits light");
    add(scene.hasSmoothShading(), "HAS_SHADING_NORMALS", "a mesh has vertex normals (smooth shading)");
    add(scene.hasLight(LIGHT_SPOT), "HAS_SPOT_LIGHTS", "the scene has spot lights");
    add(scene.hasLight(LIGHT_DIRECTIONAL), "HAS_DIRECTIONAL_LIGHTS", "the scene has directional lights");
    add(std::any_of(scene.lights.begin(), scene.lights.end(), [](const Light& l) { return l.type == LIGHT_DIRECTIONAL && l.edge2.x > 0; }),
        "HAS_SUN_DISCS", "a directional light has an angular diameter (eye rays that leave the scene see its disc)");
    add(scene.hasLight(LIGHT_ENVIRONMENT), "HAS_ENVIRONMENT", "the scene has an environment light (eye rays that leave the scene see it)");
    add(scene.hasEmittingShape(), "HAS_EMITTING_SHAPES", "a shape emits light (eye rays see it where they meet it)");
    add(guide.causticLights > 0, "HAS_EMISSION_CONES", "caustic guiding: point lights aim a share of their photons at mirrors and glass");
    add(guide.guidesBounces(), "HAS_BOUNCE_GUIDING", "caustic guiding: diffuse bounces aim a share of photons at mirrors and glass");
    add(settings.eye == EyeMode::Stochastic, "EYE_STOCHASTIC", "--eye stochastic: a new eye pass per iteration, statistics per pixel");
    add(settings.direct == DirectLight::Rays, "DIRECT_BY_RAYS", "--direct rays: photons skip their first diffuse hit");
    add(settings.update == UpdateRule::PerPhoton, "UPDATE_PER_PHOTON", "--update photon: the radius shrinks with every photon");
    add(settings.update == UpdateRule::Batch, "UPDATE_BATCH", "--update batch: sums per batch, shrink between");
    add(settings.updateLocks && takesUpdateLocks(device), "UPDATE_LOCKED",
        "PoCL on an x86 CPU: each update holds its HitPoint's lock word instead of four compare-exchanges (--exchange-updates: not)");
    add(settings.counting == CountingRule::Unit, "COUNTING_UNIT", "--counting unit: N += 1 per photon");
    add(accumulatesInDouble(settings, device), "ACCUMULATE_DOUBLE",
        "the device has cl_khr_fp64 and cl_khr_int64_base_atomics: batch sums in double");
    add(!settings.deposits, "NO_DEPOSITS", "--no-deposits: photons are traced but deposit nothing");
    add(true, "EYE_STACK_SIZE=" + std::to_string(eyeStackSize(settings)), settings.eye == EyeMode::Stochastic ? "a stochastic eye path holds one ray" : "render.max_depth + 2, rounded up to a power of two");
    add(!settings.skips.zeroWeight, "STORE_ZERO_WEIGHT", "--no-skip=zero-weight: HitPoints of black surfaces are stored too");
    add(true, "MIN_PATH_WEIGHT=1e-4f", "eye branches that carry less are not followed");
    return options;
}

std::string joinKernelOptions(const std::vector<KernelOption>& options) {
    std::string text;
    for (const auto& o : options) text += (text.empty() ? "-D " : " -D ") + o.define;
    return text;
}

} // namespace ppmcl
