// Runs the ppmcl binary as a user does, for tests of its exit codes and messages.
#pragma once
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace ppmcl::testing {

struct CliResult {
    int exitCode; // -1 if ppmcl died of a signal (a crash)
    std::string output; // stdout and stderr
};

// `environment` is what env(1) takes before the command ("-u NAME" first, then NAME=VALUE ...); ppmcl gets
// its own cache directory (no tuning from the user's) unless the environment names one.
inline CliResult runPpmcl(const std::string& arguments, const std::string& environment = "") {
    std::string isolated = environment.find("XDG_CACHE_HOME") == std::string::npos
                               ? "XDG_CACHE_HOME=" + ::testing::TempDir() + "/ppmcl-cli-cache "
                               : "";
    std::string command = "env " + environment + " " + isolated + std::string(PPMCL_BINARY) + " " + arguments + " 2>&1";
    FILE* pipe = popen(command.c_str(), "r");
    std::string output;
    std::array<char, 4096> buffer;
    while (size_t n = fread(buffer.data(), 1, buffer.size(), pipe)) output.append(buffer.data(), n);
    int status = pclose(pipe);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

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
