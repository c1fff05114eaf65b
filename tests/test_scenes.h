// Scenes that several test files render.
#pragma once
#include <string>

#include "scene/scene_loader.h"

namespace ppmcl::testing {

// The sphere scene at 160x120 with 4M photons from radius 0.1: a few seconds on PoCL.
inline Scene smallSphere() {
    Scene scene = loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/sphere.json");
    scene.camera.width = 160;
    scene.camera.height = 120;
    scene.render.photons = 4'000'000;
    scene.render.batch = 1'000'000;
    scene.render.initialRadius = 0.1;
    return scene;
}

} // namespace ppmcl::testing
