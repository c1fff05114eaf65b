#include "device/tuning_cache.h"

#include "device/disk_cache.h"
#include "util/atomic_file.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace ppmcl {

namespace fs = std::filesystem;

std::string tuningCachePath() { return (fs::path(cacheDirectory()) / "tuning.json").string(); }

static nlohmann::json readAll() {
    std::ifstream in(tuningCachePath());
    if (!in) return nlohmann::json::object();
    try {
        nlohmann::json all = nlohmann::json::parse(in);
        return all.is_object() ? all : nlohmann::json::object();
    } catch (const nlohmann::json::exception&) {
        return nlohmann::json::object(); // a damaged cache is only a lost optimisation
    }
}

std::optional<Tuning> loadTuning(const std::string& deviceName) {
    nlohmann::json all = readAll();
    if (!all.contains(deviceName)) return std::nullopt;
    const nlohmann::json& entry = all[deviceName];
    try {
        Tuning t;
        t.batch = entry.at("batch").get<uint64_t>();
        t.workGroupSize = entry.at("work_group").get<int>();
        t.photonsPerSecond = entry.value("photons_per_second", 0.0);
        t.scene = entry.value("scene", "");
        if (t.batch == 0 || t.batch > (uint64_t(1) << 28) || t.workGroupSize < 0 || t.workGroupSize > 4096) return std::nullopt;
        return t;
    } catch (const nlohmann::json::exception&) {
        return std::nullopt;
    }
}

void saveTuning(const std::string& deviceName, const Tuning& t) {
    nlohmann::json all = readAll();
    all[deviceName] = {{"batch", t.batch}, {"work_group", t.workGroupSize}, {"photons_per_second", t.photonsPerSecond},
                       {"scene", t.scene}};
    fs::path path = tuningCachePath();
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec); // if it failed, writing says why
    writeFileAtomically(path.string(), all.dump(2) + "\n");
}

std::optional<Tuning> applyTuning(RenderSettings& settings, const std::string& deviceName) {
    std::optional<Tuning> tuned = loadTuning(deviceName);
    if (!tuned) return tuned;
    // A stochastic eye pass keeps its batch: an iteration's photons balance its eye pass,
    // which the tuner's photon throughput does not see.
    if (settings.eye == EyeMode::Fixed) settings.batch = tuned->batch;
    settings.workGroupSize = tuned->workGroupSize;
    return tuned;
}

} // namespace ppmcl
