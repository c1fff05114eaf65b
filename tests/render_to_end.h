// Rendering a scene's whole photon budget with its own settings, and the pinhole rays of its
// pixels, for tests that compare the final image with a closed form.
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

// The direction (not normalised) of the pinhole ray through pixel (x, y)'s centre, in double.
inline void pixelCentreDirection(const Camera& camera, int width, int height, int x, int y, double d[3]) {
    double ndcX = 2.0 * (x + 0.5) / width - 1, ndcY = 1 - 2.0 * (y + 0.5) / height;
    d[0] = camera.forward.x + camera.right.x * ndcX + camera.up.x * ndcY;
    d[1] = camera.forward.y + camera.right.y * ndcX + camera.up.y * ndcY;
    d[2] = camera.forward.z + camera.right.z * ndcX + camera.up.z * ndcY;
}

} // namespace ppmcl::testing
