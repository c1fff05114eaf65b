// What `ppmcl tune` found best per device, kept in $XDG_CACHE_HOME/ppmcl/tuning.json
// (or ~/.cache/ppmcl/tuning.json); render uses it when no --batch is given.
#pragma once
#include <cstdint>
#include <optional>
#include <string>

#include "scene/scene.h"

namespace ppmcl {

struct Tuning {
    uint64_t batch = 0;
    int workGroupSize = 0;
    double photonsPerSecond = 0;
    std::string scene; // what it was measured on
};

std::string tuningCachePath();
std::optional<Tuning> loadTuning(const std::string& deviceName);
// What render does where neither --batch nor --work-group is given: the device's tuned
// work-group size and, for the fixed eye pass, its tuned batch. Returns the tuning applied.
std::optional<Tuning> applyTuning(RenderSettings& settings, const std::string& deviceName);
// Replaces the file whole or not at all, keeping other devices' entries; throws OutputError.
void saveTuning(const std::string& deviceName, const Tuning& tuning);

} // namespace ppmcl
