// The flags that override a scene's render block, shared by render, info, bench and tune:
// one per entry of the settings table (scene/settings_table.h), and the switches below.
#pragma once
#include <CLI/CLI.hpp>

#include <map>
#include <string>

#include "scene/scene.h"
#include "scene/scene_loader.h"
#include "scene/settings_table.h"

namespace ppmcl {

struct RenderFlags {
    std::map<std::string, std::string> given; // flag (without "--") -> its text, as given
    bool noDeposits = false;
    bool floatSums = false; // the fallback of devices without fp64 or 64-bit atomics, on any device
    bool exchangeUpdates = false; // the GPUs' compare-exchange updates, on PoCL's x86 CPU device too
    std::string kdSplit = "auto";  // the HitPoint tree's split: auto, median or morton
    std::vector<std::string> noSkip; // "all" or item names
    bool approximate = false; // Mitsuba XML: substitute what ppmcl cannot render, listing each on stderr

    // Keeps a pointer to this object for the options: call it on an object that stays put.
    void add(CLI::App* command);
    bool has(const std::string& flag) const { return given.count(flag) > 0; }
    // Checks and applies the given flags; throws UsageError naming the flag, the value and the range.
    void apply(RenderSettings& settings) const;
    // How to load the scene: --approximate, and notes on stderr.
    SceneLoadOptions sceneOptions() const;
};

// A comma-separated list given to `listFlag`, each item a value of the table's setting
// `settingFlag` (tune --batches: batch). Throws UsageError naming the flag, the item and the
// range; an empty list or item is refused, not skipped.
std::vector<SettingValue> parseSettingList(const std::string& listFlag, const std::string& settingFlag,
                                           const std::string& text);

} // namespace ppmcl
