#include "scene/settings_table.h"

#include <cmath>
#include <cstdio>

#include "cli/units.h"

namespace ppmcl {

const std::vector<Setting>& renderSettingsTable() {
    constexpr uint64_t noCount = 0;
    static const std::vector<Setting> table = {
        {"photons", "photons", "photons to emit", SettingType::Count, 1, uint64_t(1) << 50, 0, 0, false, false, {},
         "10M", false, [](RenderSettings& s, const SettingValue& v) { s.photons = v.count; }},
        {nullptr, "time", "stop after this long", SettingType::Duration, noCount, noCount, 0, INFINITY, true, true, {},
         "none", false, [](RenderSettings& s, const SettingValue& v) { s.timeLimitSeconds = v.number; }},
        {nullptr, "halt-noise", "stop once the image's estimated relMSE (without a reference) is below this",
         SettingType::Number, noCount, noCount, 0, 1, true, false, {}, "none", false,
         [](RenderSettings& s, const SettingValue& v) { s.haltNoise = v.number; }},
        {"alpha", "alpha", "radius reduction", SettingType::Number, noCount, noCount, 0, 1, true, true, {}, "0.5", true,
         [](RenderSettings& s, const SettingValue& v) { s.alpha = v.number; }},
        // R0^2 must be a normal float, and stay finite: the same length range as the loader's.
        {"initial_radius", "radius", "R0, the initial radius (scene units); auto: radius_footprints pixel footprints",
         SettingType::Number, noCount, noCount, 1e-18, 1e15, false, false, {}, "auto", true,
         [](RenderSettings& s, const SettingValue& v) { s.initialRadius = v.number; }, "auto"},
        {"radius_footprints", "radius-footprints", "auto R0: pixel widths at the pixel's first HitPoint",
         SettingType::Number, noCount, noCount, 0.01, 1000, false, false, {}, "4", true,
         [](RenderSettings& s, const SettingValue& v) { s.radiusFootprints = v.number; }},
        {"eye", "eye", "stochastic (SPPM: a new eye pass per iteration) or fixed (the thesis: one, through pixel centres)",
         SettingType::Choice, noCount, noCount, 0, 0, false, false, {"stochastic", "fixed"}, "stochastic", true,
         [](RenderSettings& s, const SettingValue& v) { s.eye = v.choice == 0 ? EyeMode::Stochastic : EyeMode::Fixed; }},
        {"max_depth", "max-depth", "specular depth of eye paths, bounces of photon paths", SettingType::Count, 1, 32, 0,
         0, false, false, {}, "10", true, [](RenderSettings& s, const SettingValue& v) { s.maxDepth = int(v.count); }},
        {"batch", "batch", "photons per batch (stochastic eye: per iteration); auto: 1M, stochastic 1 per pixel",
         SettingType::Count, 1, uint64_t(1) << 28, 0, 0, false, false, {}, "auto", true,
         [](RenderSettings& s, const SettingValue& v) { s.batch = v.count; }, "auto"},
        {"seed", "seed", "random seed", SettingType::Count, 0, UINT64_MAX, 0, 0, false, false, {}, "1", true,
         [](RenderSettings& s, const SettingValue& v) { s.seed = v.count; }},
        {nullptr, "work-group", "OpenCL work-group size (0: the driver's choice)", SettingType::Count, 0, 4096, 0, 0,
         false, false, {}, "64", true, [](RenderSettings& s, const SettingValue& v) { s.workGroupSize = int(v.count); }},
        {"update", "update", "photon (shrink with every photon) or batch (shrink per batch)", SettingType::Choice,
         noCount, noCount, 0, 0, false, false, {"photon", "batch"}, "photon", true,
         [](RenderSettings& s, const SettingValue& v) { s.update = v.choice == 0 ? UpdateRule::PerPhoton : UpdateRule::Batch; }},
        {"counting", "counting", "alpha (N += alpha M) or unit (N += 1 per photon)", SettingType::Choice, noCount,
         noCount, 0, 0, false, false, {"alpha", "unit"}, "unit", true,
         [](RenderSettings& s, const SettingValue& v) { s.counting = v.choice == 0 ? CountingRule::Alpha : CountingRule::Unit; }},
        {"direct", "direct", "photons (pure photon mapping) or rays (shadow rays at HitPoints)", SettingType::Choice,
         noCount, noCount, 0, 0, false, false, {"photons", "rays"}, "rays", true,
         [](RenderSettings& s, const SettingValue& v) { s.direct = v.choice == 0 ? DirectLight::Photons : DirectLight::Rays; }},
        {"caustic_boost", "caustic-boost",
         "caustic guiding: photons per steradian toward mirrors and glass over those elsewhere (1: none)",
         SettingType::Number, noCount, noCount, 1, 1e6, false, false, {}, "4", true,
         [](RenderSettings& s, const SettingValue& v) { s.causticBoost = v.number; }},
    };
    return table;
}

const Setting* findSettingByKey(const std::string& key) {
    for (const Setting& s : renderSettingsTable())
        if (s.key && key == s.key) return &s;
    return nullptr;
}

const Setting* findSettingByFlag(const std::string& flag) {
    for (const Setting& s : renderSettingsTable())
        if (flag == s.flag) return &s;
    return nullptr;
}

// Bounds as people write them: 2^50 rather than 1125899906842624.
static std::string formatBound(uint64_t value) {
    if (value == UINT64_MAX) return "2^64 - 1";
    if (value >= 65536 && (value & (value - 1)) == 0) {
        int exponent = 0;
        while ((uint64_t(1) << exponent) != value) ++exponent;
        return "2^" + std::to_string(exponent);
    }
    return std::to_string(value);
}

static std::string formatBound(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", value);
    std::string result = text; // "1e+06" -> "1e6"
    size_t exponent = result.find("e+");
    if (exponent != std::string::npos) result.erase(exponent + 1, result[exponent + 2] == '0' ? 2 : 1);
    return result;
}

// "[1, 2^50]", "(0, 1)", "> 0"
static std::string interval(const Setting& s) {
    if (s.type == SettingType::Count) return "[" + formatBound(s.countLo) + ", " + formatBound(s.countHi) + "]";
    if (std::isinf(s.hi)) return (s.openLo ? "> " : ">= ") + formatBound(s.lo);
    return (s.openLo ? "(" : "[") + formatBound(s.lo) + ", " + formatBound(s.hi) + (s.openHi ? ")" : "]");
}

std::string expectedValue(const Setting& s, bool quoted) {
    switch (s.type) {
    case SettingType::Count:
        return "an integer in " + interval(s) + (s.word ? std::string(" or ") + (quoted ? "\"" : "") + s.word + (quoted ? "\"" : "") : "");
    case SettingType::Number: {
        std::string word = s.word ? std::string(" or ") + (quoted ? "\"" : "") + s.word + (quoted ? "\"" : "") : "";
        return (std::isinf(s.hi) ? "a number " + interval(s) : "a number in " + interval(s)) + word;
    }
    case SettingType::Duration: return "a duration " + interval(s) + " such as 30s or 2m";
    case SettingType::Choice: {
        std::string q = quoted ? "\"" : "";
        return q + s.choices[0] + q + " or " + q + s.choices[1] + q;
    }
    }
    return "";
}

std::optional<SettingValue> checkCount(const Setting& s, uint64_t value) {
    if (s.type != SettingType::Count || value < s.countLo || value > s.countHi) return std::nullopt;
    SettingValue v;
    v.count = value;
    return v;
}

std::optional<SettingValue> checkNumber(const Setting& s, double value) {
    if (s.type != SettingType::Number && s.type != SettingType::Duration) return std::nullopt;
    bool below = s.openLo ? !(value > s.lo) : !(value >= s.lo);
    bool above = s.openHi ? !(value < s.hi) : !(value <= s.hi);
    if (!std::isfinite(value) || below || above) return std::nullopt;
    SettingValue v;
    v.number = value;
    return v;
}

std::optional<SettingValue> checkChoice(const Setting& s, const std::string& word) {
    if (s.type != SettingType::Choice) return std::nullopt;
    for (int i = 0; i < 2; ++i)
        if (word == s.choices[i]) {
            SettingValue v;
            v.choice = i;
            return v;
        }
    return std::nullopt;
}

std::optional<SettingValue> checkWord(const Setting& s, const std::string& word) {
    if (s.type == SettingType::Choice) return checkChoice(s, word);
    if ((s.type == SettingType::Number || s.type == SettingType::Count) && s.word && word == s.word) return SettingValue{};
    return std::nullopt;
}

static std::optional<double> parseNumber(const std::string& text) {
    if (text.empty() || text.find_first_of(" \t\nxXpP") != std::string::npos) return std::nullopt; // no hex floats
    char* end = nullptr;
    double value = std::strtod(text.c_str(), &end);
    if (end != text.c_str() + text.size()) return std::nullopt;
    return value;
}

std::optional<SettingValue> tryParseSettingText(const Setting& s, const std::string& text) {
    std::optional<SettingValue> value;
    switch (s.type) {
    case SettingType::Count:
        if (auto n = parseCount(text)) value = checkCount(s, *n);
        else value = checkWord(s, text);
        break;
    case SettingType::Number:
        if (auto x = parseNumber(text)) value = checkNumber(s, *x);
        else value = checkWord(s, text);
        break;
    case SettingType::Duration:
        if (auto t = parseDuration(text)) value = checkNumber(s, *t);
        break;
    case SettingType::Choice: value = checkChoice(s, text); break;
    }
    return value;
}

SettingValue parseSettingText(const Setting& s, const std::string& text) {
    std::optional<SettingValue> value = tryParseSettingText(s, text);
    if (!value)
        throw UsageError(std::string("--") + s.flag + ": expected " + expectedValue(s) +
                         (s.type == SettingType::Count ? " (k/M/G suffixes allowed)" : "") + ", got \"" + text + "\"");
    return *value;
}

std::string settingsMarkdownRows() {
    std::string rows;
    for (const Setting& s : renderSettingsTable()) {
        if (!s.key) continue;
        std::string range;
        if (s.type == SettingType::Choice) range = std::string("`") + s.choices[0] + "` or `" + s.choices[1] + "`";
        else if (s.type == SettingType::Count || (!s.openLo && !s.openHi && !std::isinf(s.hi)))
            range = s.type == SettingType::Count ? formatBound(s.countLo) + ".." + formatBound(s.countHi)
                                                 : formatBound(s.lo) + ".." + formatBound(s.hi);
        else range = interval(s);
        if (s.word) range += std::string(" or `") + s.word + "`";
        rows += std::string("| render.") + s.key + " (`--" + s.flag + "`) | " + s.meaning + " | " + range + ", default " +
                s.defaultText + " |\n";
    }
    return rows;
}

unsigned parseAuxiliaryImages(const std::string& name, const std::string& text) {
    unsigned bits = 0;
    size_t start = 0;
    for (;;) {
        size_t comma = text.find(',', start);
        std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        if (item == "albedo") bits |= AUXILIARY_ALBEDO;
        else if (item == "normal") bits |= AUXILIARY_NORMAL;
        else if (item == "depth") bits |= AUXILIARY_DEPTH;
        else throw UsageError(name + ": expected albedo, normal or depth, or a comma-separated list of them, got \"" + item + "\"");
        if (comma == std::string::npos) return bits;
        start = comma + 1;
    }
}

} // namespace ppmcl
