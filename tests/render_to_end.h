// Rendering a scene's whole photon budget with its own settings, for tests that compare the
// final image with a closed form.
#pragma once
#include "opencl_fixture.h"
#include "render/renderer.h"

namespace ppmcl::testing {

inline Image renderToEnd(Renderer& renderer) {
    renderer.begin();
    while (renderer.step(0) > 0) {
    }
    return renderer.snapshot();
}

inline Image renderToEnd(const Scene& scene) {
    Renderer renderer(scene, scene.render, context());
    return renderToEnd(renderer);
}

} // namespace ppmcl::testing
