#include "cli/render_flags.h"

#include <iostream>

#include "scene/settings_table.h"

namespace ppmcl {

static const char* const kSkipNames =
    "all, refit, photon-pass, zero-weight, program-cache, guiding, caustic-guiding or facing-away";

void RenderFlags::add(CLI::App* command) {
    for (const Setting& setting : renderSettingsTable()) {
        std::string flag = setting.flag;
        std::string help = std::string(setting.meaning) + ": " + expectedValue(setting) +
                           (setting.type == SettingType::Count ? " (k/M/G suffixes: 10M)" : "");
        // Stored as text, so an empty value is seen (and refused by apply), not taken for "not given".
        command->add_option_function<std::string>(
            "--" + flag, [this, flag](const std::string& text) { given[flag] = text; }, help);
    }
    command->add_flag("--no-deposits", noDeposits, "trace photons without updating HitPoints (throughput runs)");
    command->add_flag("--float-sums", floatSums,
                      "sum photons in float as devices without fp64 or 64-bit atomics do (to test that fallback)");
    command->add_flag("--exchange-updates", exchangeUpdates,
                      "update HitPoints by compare-exchange on every field, as on GPUs, not under a lock as on PoCL's x86 CPU device");
    command->add_option("--kd-split", kdSplit,
                        "how the HitPoint tree is split: median (compact boxes), morton (a linear-time build) or auto (median "
                        "for the fixed eye pass; each stochastic one by the last iteration's timings)")
        ->check(CLI::IsMember({"auto", "median", "morton"}));
    command->add_flag("--no-skip{all}", noSkip,
                      "do the work skipping saves: all, or =refit, =photon-pass, =zero-weight, =program-cache, =guiding, "
                      "=caustic-guiding, =facing-away");
    command->add_flag("--approximate", approximate,
                      "Mitsuba XML scenes: render what ppmcl cannot by the nearest thing it can, listing each substitution on stderr");
}

SceneLoadOptions RenderFlags::sceneOptions() const { return {approximate, &std::cerr}; }

void RenderFlags::apply(RenderSettings& s) const {
    for (const auto& [flag, text] : given) {
        const Setting* setting = findSettingByFlag(flag);
        if (!setting) throw UsageError("--" + flag + ": not a render setting");
        setting->apply(s, parseSettingText(*setting, text));
    }
    if (noDeposits) s.deposits = false;
    if (floatSums) s.doubleSums = false;
    if (exchangeUpdates) s.updateLocks = false;
    if (kdSplit == "median") s.treeSplit = HitPointTreeSplit::Median;
    if (kdSplit == "morton") s.treeSplit = HitPointTreeSplit::Morton;
    for (const std::string& item : noSkip) {
        Skips& k = s.skips;
        if (item.empty()) throw UsageError("--no-skip=: expected " + std::string(kSkipNames) + ", got an empty value");
        if (item == "all") k = Skips::none();
        else if (item == "guiding") k.guiding = false;
        else if (item == "caustic-guiding") k.causticGuiding = false;
        else if (item == "facing-away") k.facingAway = false;
        else if (item == "refit") k.refit = false;
        else if (item == "photon-pass") k.photonPass = false;
        else if (item == "zero-weight") k.zeroWeight = false;
        else if (item == "program-cache") k.programCache = false;
        else throw UsageError("--no-skip: expected " + std::string(kSkipNames) + ", got \"" + item + "\"");
    }
}

std::vector<SettingValue> parseSettingList(const std::string& listFlag, const std::string& settingFlag,
                                           const std::string& text) {
    const Setting& setting = *findSettingByFlag(settingFlag);
    std::vector<SettingValue> values;
    size_t start = 0;
    for (;;) {
        size_t comma = text.find(',', start);
        std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        auto value = tryParseSettingText(setting, item);
        if (!value)
            throw UsageError("--" + listFlag + ": expected a comma-separated list, each " + expectedValue(setting) +
                             " as --" + settingFlag + " takes, got \"" + item + "\" in \"" + text + "\"");
        values.push_back(*value);
        if (comma == std::string::npos) return values;
        start = comma + 1;
    }
}

} // namespace ppmcl
