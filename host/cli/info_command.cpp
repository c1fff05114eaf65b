// `ppmcl info`: what a scene contains, the kernel options it gets, and its HitPoint count.
#include <iostream>

#include "cli/commands.h"
#include "cli/render_flags.h"
#include "device/kernel_options.h"
#include "render/renderer.h"
#include "scene/emission_guide.h"
#include "scene/scene_loader.h"

namespace ppmcl {

void addInfoCommand(CLI::App& app, std::function<int()>& run) {
    struct Options {
        std::string scenePath, device;
        RenderFlags flags;
    };
    auto options = std::make_shared<Options>();
    CLI::App* sub = app.add_subcommand("info", "Describe a scene and the kernels it will get");
    sub->add_option("scene", options->scenePath, "scene file (JSON)")->required();
    sub->add_option("--device", options->device, "OpenCL device");
    options->flags.add(sub);
    sub->callback([options, &run] {
        run = [options]() -> int {
            Scene scene;
            try {
                scene = loadScene(options->scenePath);
                options->flags.apply(scene.render);
            } catch (const std::exception& e) {
                std::cerr << "ppmcl: " << e.what() << "\n";
                return ExitBadInput;
            }
            const RenderSettings& s = scene.render;
            std::cout << "scene:      " << scene.path << "\n"
                      << "camera:     " << scene.camera.width << "x" << scene.camera.height << ", fov " << scene.camera.fovY << "\n"
                      << "primitives: " << scene.primitives.size() << " (" << scene.triangleCount() << " triangles)\n"
                      << "materials:  " << scene.materials.size() << "\n"
                      << "lights:     " << scene.lights.size() << "\n"
                      << "extent:     " << scene.extent() << "\n"
                      << "render:     " << s.photons << " photons, alpha " << s.alpha << ", R0 " << s.initialRadius
                      << ", batch " << s.batch << ", update " << toString(s.update) << ", counting "
                      << toString(s.counting) << ", direct " << toString(s.direct) << "\n"
                      << "kernel options:\n";
            int status = withOpenCl([&]() -> int {
                OpenClContext opencl(options->device);
                for (const KernelOption& o : kernelOptions(scene, s, opencl.description()))
                    std::cout << "  -D " << o.define << "   (" << o.why << ")\n";
                Renderer renderer(scene, s, opencl);
                renderer.begin();
                std::cout << "device:     " << opencl.description().name << "\n"
                          << "HitPoints:  " << renderer.stats().hitPoints << "\n"
                          << "skipped:\n";
                auto line = [](bool on, const char* what) { std::cout << "  " << (on ? "yes  " : "no   ") << what << "\n"; };
                line(true, "kernel code for absent shapes, materials and lights (the -D options above)");
                line(s.skips.programCache && opencl.lastBuildWasCached(), "kernel compilation: the program binary came from the disk cache");
                line(s.skips.refit, "kd-tree subtrees whose current radii cannot reach a photon (refit between batches)");
                line(s.direct == DirectLight::Rays, "HitPoint queries at photons' first diffuse hits (direct light is by rays)");
                line(!renderer.photonPassNeeded(), "the photon pass: direct light by rays and nothing that can bounce light");
                line(s.skips.zeroWeight, "HitPoints on black surfaces");
                std::cout << "  " << (renderer.stats().hitPointsFacingAway > 0 ? "yes  " : "no   ")
                          << "HitPoints on sides that no light or surface faces (" << renderer.stats().hitPointsFacingAway
                          << (s.skips.facingAway ? " not stored)\n" : ": --no-skip=facing-away)\n");
                EmissionGuide guide = guideEmission(scene, s.skips, s.causticBoost);
                float wasted = 0;
                for (const Light& l : guide.lights) wasted += l.selectProbability * (1 - l.emissionSigns.w);
                std::cout << "  " << (wasted > 0 ? "yes  " : "no   ") << "photons into directions that miss all geometry ("
                          << int(100 * wasted + 0.5f) << "% of emission)\n";
                line(guide.causticLights > 0, "uniform emission toward mirrors and glass: a share of photons is aimed at them");
                for (const Light& l : guide.lights)
                    if (l.coneCount > 0)
                        std::cout << "       light " << (&l - guide.lights.data()) << ": " << l.coneCount << " cone(s), "
                                  << int(100 * (1 - l.uniformProbability) + 0.5f) << "% of its photons\n";
                return ExitOk;
            });
            return status;
        };
    });
}

} // namespace ppmcl
