// Scene and scratch files for tests that run the ppmcl binary (ppmcl_process.h runs it).
#pragma once
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "ppmcl_process.h"

namespace ppmcl::testing {

using CliResult = Finished;

// A file of this test's own (tests run in parallel processes), written whole then renamed.
inline std::string writeTestFile(const std::string& name, const std::string& content) {
    std::filesystem::path directory = std::filesystem::path(::testing::TempDir()) / "ppmcl-errors";
    std::filesystem::create_directories(directory);
    std::filesystem::path path = directory / name;
    std::filesystem::path temporary = path.string() + ".writing-" + std::to_string(getpid());
    std::ofstream(temporary) << content;
    std::filesystem::rename(temporary, path);
    return path.string();
}

// A 40x30 glass sphere on a floor under a point light: renders in well under a second.
inline const char* tinySceneText() {
    return R"({
      "camera": {"eye": [0,2.2,6.5], "look_at": [0,0.8,0], "fov_y": 40, "width": 40, "height": 30},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.75,0.75,0.75]}, "glass": {"type": "glass"}},
      "shapes": [{"type": "sphere", "center": [0,1,0], "radius": 1, "material": "glass"},
                 {"type": "quad", "corner": [-8,0,-8], "edge1": [0,0,16], "edge2": [16,0,0], "material": "floor"}],
      "lights": [{"type": "point", "position": [4,6,3], "intensity": [100,100,100]}],
      "render": {"photons": 20000, "batch": 10000}
    })";
}

} // namespace ppmcl::testing
