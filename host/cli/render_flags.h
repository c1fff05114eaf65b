// The flags that override a scene's render block, shared by render, info (and bench, tune).
#pragma once
#include <CLI/CLI.hpp>

#include <string>

#include "scene/scene.h"

namespace ppmcl {

struct RenderFlags {
    std::string photons, time, batch, alpha, radius, seed, update, counting, direct, maxDepth, workGroup, causticBoost;
    bool noDeposits = false;
    bool floatSums = false; // the fallback of devices without fp64 or 64-bit atomics, on any device
    std::vector<std::string> noSkip; // "all" or item names

    void add(CLI::App* command);
    // Checks and applies the given flags; throws SceneError naming the flag.
    void apply(RenderSettings& settings) const;
};

} // namespace ppmcl
