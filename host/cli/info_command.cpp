// `ppmcl info`: what a scene contains, the kernel options it gets, and its HitPoint count.
#include <algorithm>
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
    sub->add_option("scene", options->scenePath, "scene file (JSON, or Mitsuba 3 XML)")->required();
    addDeviceOption(sub, options->device);
    options->flags.add(sub);
    sub->callback([options, &run] {
        run = [options]() -> int {
            Scene scene = loadScene(options->scenePath, options->flags.sceneOptions());
            options->flags.apply(scene.render);
            const RenderSettings& s = scene.render;
            std::cout << "scene:      " << scene.path << "\n"
                      << "camera:     " << scene.camera.width << "x" << scene.camera.height << ", fov " << scene.camera.fovY << "\n"
                      << "primitives: " << scene.primitives.size() << " (" << scene.triangleCount() << " triangles)\n"
                      << "instances:  " << scene.instances.size() << " of " << scene.instancedMeshes.size() << " mesh(es); "
                      << scene.storedTriangleCount() << " triangles stored\n"
                      << "materials:  " << scene.materials.size() << "\n"
                      << "lights:     " << scene.lights.size() << "\n"
                      << "extent:     " << scene.extent() << "\n"
                      << "render:     " << s.photons << " photons, eye " << toString(s.eye) << ", alpha " << s.alpha << ", R0 "
                      << describeInitialRadius(s) << ", batch " << resolvedBatch(s, scene.camera.width, scene.camera.height) << ", update " << toString(s.update) << ", counting "
                      << toString(s.counting) << ", direct " << toString(s.direct) << "\n"
                      << "kernel options:\n";
            int status = withOpenCl([&]() -> int {
                OpenClContext opencl(options->device);
                Renderer renderer(scene, s, opencl);
                const RenderPlan& plan = renderer.plan();
                for (const KernelOption& o : plan.kernelOptions) std::cout << "  -D " << o.define << "   (" << o.why << ")\n";
                renderer.begin();
                std::cout << "device:     " << opencl.description().name << "\n"
                          << "BVH:        " << renderer.bvh().nodes.size() << " nodes, depth " << renderer.bvh().depth << ", built in "
                          << renderer.stats().bvhSeconds << " s\n"
                          << "ray offsets: per hit, from the float error of the hit point (kernels/shared/geometry.h); no scene-wide epsilon\n"
                          << "HitPoints:  " << renderer.stats().hitPoints << "\n"
                          << "skipped:\n";
                auto line = [](bool on, const char* what) { std::cout << "  " << (on ? "yes  " : "no   ") << what << "\n"; };
                line(true, "kernel code for absent shapes, materials and lights (the -D options above)");
                line(s.skips.programCache && opencl.lastBuildWasCached(), "kernel compilation: the program binary came from the disk cache");
                line(s.skips.refit, "kd-tree subtrees whose current radii cannot reach a photon (refit between batches)");
                line(s.direct == DirectLight::Rays, "HitPoint queries at photons' first diffuse hits (direct light is by rays)");
                line(!renderer.photonPassNeeded(), "the photon pass: direct light by rays and nothing that can bounce light");
                bool black = std::any_of(scene.primitives.begin(), scene.primitives.end(),
                                         [&](const Primitive& p) { return isBlackDiffuse(scene.materials[p.material]); });
                line(s.skips.zeroWeight && black, "HitPoints on black surfaces");
                std::cout << "  " << (renderer.stats().hitPointsFacingAway > 0 ? "yes  " : "no   ")
                          << "HitPoints on sides that no light or surface faces (" << renderer.stats().hitPointsFacingAway
                          << (s.skips.facingAway ? " not stored)\n" : ": --no-skip=facing-away)\n");
                const EmissionGuide& guide = plan.guide;
                double wasted = 0;
                for (const Light& l : guide.lights) wasted += l.selectProbability * guide.skippedDirections(l);
                std::cout << "  " << (wasted > 0 ? "yes  " : "no   ") << "photons into directions that miss all geometry ("
                          << int(100 * wasted + 0.5) << "% of emission"
                          << (guide.sceneConeLights > 0 ? "; far lights emit only into the scene's cone" : "") << ")\n";
                line(guide.causticLights > 0, "uniform emission: point lights aim extra photons at mirrors and glass (caustic guiding)");
                for (const Light& l : guide.lights)
                    if (l.coneCount > 0)
                        std::cout << "       light " << (&l - guide.lights.data()) << ": " << l.coneCount << " cone(s), "
                                  << 100 * (1 - l.uniformProbability) << "% of its photons, " << s.causticBoost
                                  << "x as dense as elsewhere\n";
                line(guide.guidesBounces(), "cosine directions: diffuse bounces and sphere lights aim extra photons at mirrors and glass (caustic guiding)");
                // What caustic guiding does not cover: spot and directional lights emit by their own distribution.
                for (const Light& l : guide.lights)
                    if (l.type == LIGHT_SPOT || isDistantLight(l))
                        std::cout << "       light " << (&l - guide.lights.data()) << " ("
                                  << (l.type == LIGHT_SPOT ? "spot" : l.type == LIGHT_DIRECTIONAL ? "directional" : "environment")
                                  << "): no caustic guiding, photons "
                                  << (l.type == LIGHT_SPOT ? "uniform in its cutoff cone" : "uniform over a disc covering the scene") << "\n";
                return ExitOk;
            });
            return status;
        };
    });
}

} // namespace ppmcl
