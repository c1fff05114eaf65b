// What one render does, decided once from the scene, its settings and the device: the
// emission guide, the kernels' -D options, the eye pass's stack, how batch sums accumulate and
// whether photons are traced at all. The Renderer follows it and `ppmcl info` prints it; no
// other part derives any of it again.
#pragma once
#include <vector>

#include "device/kernel_options.h"
#include "device/opencl_context.h"
#include "scene/emission_guide.h"
#include "scene/scene.h"

namespace ppmcl {

struct RenderPlan {
    EmissionGuide guide;                     // the lights as uploaded: selection, guiding cones, specular spheres
    std::vector<KernelOption> kernelOptions; // what the program is specialised for
    int eyeStackSize = 0;                    // EyeRays an eye-pass work-item holds (EYE_STACK_SIZE)
    bool accumulateInDouble = false;         // batch sums in double (ACCUMULATE_DOUBLE)
    // False when photons could carry nothing that shadow rays do not already (Skips::photonPass):
    // direct light by rays, and no surface that light leaving one could reach another from.
    bool photonPassNeeded = true;
};

RenderPlan makeRenderPlan(const Scene& scene, const RenderSettings& settings, const DeviceDescription& device);

} // namespace ppmcl
