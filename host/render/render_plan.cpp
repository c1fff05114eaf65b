#include "render/render_plan.h"

namespace ppmcl {

RenderPlan makeRenderPlan(const Scene& scene, const RenderSettings& settings, const DeviceDescription& device) {
    RenderPlan plan;
    plan.guide = guideEmission(scene, settings.skips, settings.causticBoost);
    plan.kernelOptions = kernelOptions(scene, settings, device, plan.guide);
    plan.eyeStackSize = eyeStackSize(settings);
    plan.accumulateInDouble = accumulatesInDouble(settings, device);
    plan.photonPassNeeded = !(settings.skips.photonPass && settings.direct == DirectLight::Rays && !scene.canInterreflect());
    return plan;
}

} // namespace ppmcl
