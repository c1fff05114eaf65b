// libFuzzer harness over the scene loader: the JSON text, and an OBJ mesh it refers to.
// The input is split at the first NUL byte: before it the scene, after it the mesh file.
// Anything may be refused with SceneError; nothing may crash, hang or throw anything else.
#include <unistd.h>

#include <cstdint>
#include <fstream>
#include <string>

#include "scene/scene_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const std::string directory = [] {
        char pattern[] = "/tmp/ppmcl-fuzz-XXXXXX";
        return std::string(mkdtemp(pattern));
    }();
    std::string input(reinterpret_cast<const char*>(data), size);
    size_t split = input.find('\0');
    std::string scene = input.substr(0, split);
    std::string mesh = split == std::string::npos ? "" : input.substr(split + 1);
    std::ofstream(directory + "/mesh.obj", std::ios::binary) << mesh;
    try {
        ppmcl::Scene loaded = ppmcl::parseScene(scene, directory + "/scene.json");
        // What the loader accepts must be safe downstream: lights have probabilities,
        // primitives reference materials that exist.
        for (const Primitive& p : loaded.primitives)
            if (p.material < 0 || size_t(p.material) >= loaded.materials.size()) __builtin_trap();
        if (loaded.lights.empty()) __builtin_trap();
    } catch (const ppmcl::SceneError&) {
    }
    return 0;
}
