// The render settings that a scene's "render" block and the command line share, one entry
// each: its field, its flag, its type and range, its meaning and default. The scene loader,
// the flags of render, info, bench and tune, `bench --compare` and the table in
// docs/scene-format.md (checked by tests/test_errors.cpp) all read this one table, so a range
// is written once.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace ppmcl {

enum class SettingType {
    Count,    // an integer; on the command line with k/M/G suffixes
    Number,   // a finite real number
    Duration, // seconds; on the command line with s/m/h suffixes
    Choice,   // one of two words
};

struct SettingValue {
    uint64_t count = 0;
    double number = 0;
    int choice = 0; // index into Setting::choices
};

struct Setting {
    const char* key;  // field of the scene's "render" block; nullptr: a flag only
    const char* flag; // without the leading "--"
    const char* meaning;
    SettingType type;
    uint64_t countLo, countHi;          // Count: [countLo, countHi]
    double lo, hi;                      // Number, Duration: lo..hi, each end open or closed
    bool openLo, openHi;
    const char* choices[2];             // Choice
    const char* defaultText;            // as docs/scene-format.md states it
    bool comparable;                    // an axis of `bench --compare`
    void (*apply)(RenderSettings& settings, const SettingValue& value);
    const char* word = nullptr; // Number: a word it may be instead (its value then 0), e.g. "auto"
};

const std::vector<Setting>& renderSettingsTable();

// "albedo,normal,depth" (render --aov, the Python module's aov=): AUXILIARY_* bits (scene.h).
// Throws UsageError beginning with `name` for an empty list or an unknown item.
unsigned parseAuxiliaryImages(const std::string& name, const std::string& text);
const Setting* findSettingByKey(const std::string& key);
const Setting* findSettingByFlag(const std::string& flag);

// What a value must be: "an integer in [1, 2^50]", "a number in (0, 1)", "photon or batch"
// (quoted: "\"photon\" or \"batch\"", as in a scene file).
std::string expectedValue(const Setting& setting, bool quoted = false);

// The range checks both sources share; nullopt outside the range.
std::optional<SettingValue> checkCount(const Setting& setting, uint64_t value);
std::optional<SettingValue> checkNumber(const Setting& setting, double value);
std::optional<SettingValue> checkChoice(const Setting& setting, const std::string& word);
// A Choice's word, or a Number's own word (Setting::word).
std::optional<SettingValue> checkWord(const Setting& setting, const std::string& word);

// Command-line text, checked: nullopt if malformed or out of range.
std::optional<SettingValue> tryParseSettingText(const Setting& setting, const std::string& text);
// The same, or UsageError "--FLAG: expected ..., got "TEXT"".
SettingValue parseSettingText(const Setting& setting, const std::string& text);

// The rows of docs/scene-format.md's table for the "render" block, one per field.
std::string settingsMarkdownRows();

} // namespace ppmcl
