// The -D options that specialise the kernels to a scene and a set of render settings:
// derived in this one place, printed by `ppmcl info`.
#pragma once
#include <string>
#include <vector>

#include "device/opencl_context.h"
#include "scene/scene.h"

namespace ppmcl {

struct KernelOption {
    std::string define; // e.g. "HAS_GLASS" or "MAX_DEPTH=10"
    std::string why;
};

struct EmissionGuide;

// The options; the guide says which caustic guiding the lights get (render/render_plan.cpp
// computes both, once).
std::vector<KernelOption> kernelOptions(const Scene& scene, const RenderSettings& settings,
                                        const DeviceDescription& device, const EmissionGuide& guide);

// EYE_STACK_SIZE: rays the eye pass keeps per work-item (kernels/eye.cl), each an EyeRay of
// EyeRayBytes (three float3, 16 bytes each in OpenCL C, and an int, padded to 16).
int eyeStackSize(const RenderSettings& settings);
constexpr size_t EyeRayBytes = 64;

// Whether the device updates HitPoints under their lock word (UPDATE_LOCKED,
// kernels/hitpoint_update.h): PoCL's CPU device on an x86 host only. The lock's ordering rests
// on volatile accesses and x86's ordered stores and locked compare-exchange (PoCL's mem_fence
// is empty and its atomics relaxed), and its freedom from deadlock on PoCL not vectorising
// work-items across a loop (a runtime that masks SIMD lanes through it could spin a waiting
// lane while the holder's sits before its unlock).
bool takesUpdateLocks(const DeviceDescription& device);

// Whether HitPoint batch sums are doubles (device has cl_khr_fp64 and 64-bit atomics).
bool accumulatesInDouble(const RenderSettings& settings, const DeviceDescription& device);
std::string joinKernelOptions(const std::vector<KernelOption>& options); // "-D A -D B=1 ..."

} // namespace ppmcl
