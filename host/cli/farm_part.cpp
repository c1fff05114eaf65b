#include "cli/farm_part.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>

#include "util/errors.h"

namespace ppmcl {

namespace {

// Whole digits only: no sign, no spaces, no suffix; false beyond `limit`.
bool parseWholeNumber(const std::string& text, uint32_t limit, uint32_t& value) {
    if (text.empty() || text.size() > 10) return false;
    uint64_t v = 0;
    for (char c : text) {
        if (c < '0' || c > '9') return false;
        v = v * 10 + uint64_t(c - '0');
    }
    if (v > limit) return false;
    value = uint32_t(v);
    return true;
}

// The shortest text that reads back as `value`: "0.7", not 0.69999999999999996.
std::string exactNumber(double value) {
    char text[32];
    for (int digits = 1; digits <= 17; ++digits) {
        std::snprintf(text, sizeof text, "%.*g", digits, value);
        if (std::strtod(text, nullptr) == value) break;
    }
    return text;
}

} // namespace

FarmPart parseFarmPart(const std::string& text) {
    size_t slash = text.find('/');
    FarmPart part;
    bool ok = slash != std::string::npos && parseWholeNumber(text.substr(0, slash), kMaxFarmParts, part.index) &&
              parseWholeNumber(text.substr(slash + 1), kMaxFarmParts, part.count) && part.index >= 1 &&
              part.index <= part.count;
    if (!ok)
        throw UsageError("--part: expected i/K, this machine's part i of K (whole numbers, 1 <= i <= K <= " +
                         std::to_string(kMaxFarmParts) + "), got \"" + text + "\"");
    return part;
}

void applyFarmPart(const FarmPart& part, RenderSettings& settings) {
    uint64_t total = settings.photons, share = total / part.count, remainder = total % part.count;
    uint64_t before = uint64_t(part.index - 1);
    if (share == 0)
        throw UsageError("--part " + std::to_string(part.index) + "/" + std::to_string(part.count) + ": the render's " +
                         std::to_string(total) + " photons (--photons, or the scene's render.photons: the total over all parts) " +
                         "leave some part none; expected at least " + std::to_string(part.count));
    settings.photons = share + (before < remainder ? 1 : 0);
    settings.firstPhoton = before * share + std::min(before, remainder);
    settings.firstSample = uint32_t(before * ((uint64_t(1) << 32) / part.count));
}

std::string estimatorSettingsText(const RenderSettings& s) {
    std::string radius = s.initialRadius > 0 ? exactNumber(s.initialRadius)
                                             : "auto (" + exactNumber(s.radiusFootprints) + " pixel footprints)";
    return "alpha " + exactNumber(s.alpha) + ", radius " + radius + ", eye " + toString(s.eye) + ", max_depth " +
           std::to_string(s.maxDepth) + ", update " + toString(s.update) + ", counting " + toString(s.counting) +
           ", direct " + toString(s.direct) + ", caustic_boost " + exactNumber(s.causticBoost);
}

std::string sceneFileHash(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    uint64_t hash = 0xcbf29ce484222325ULL;
    for (std::istreambuf_iterator<char> it(in), end; it != end; ++it) hash = (hash ^ (unsigned char)*it) * 0x100000001b3ULL;
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", (unsigned long long)hash);
    return text;
}

std::string formatPartList(const std::set<uint32_t>& indices, uint32_t count) {
    std::string text;
    for (uint32_t index : indices) text += (text.empty() ? "" : ",") + std::to_string(index);
    return text + "/" + std::to_string(count);
}

bool parsePartList(const std::string& text, std::set<uint32_t>& indices, uint32_t& count) {
    size_t slash = text.find('/');
    if (slash == std::string::npos || !parseWholeNumber(text.substr(slash + 1), kMaxFarmParts, count) || count == 0) return false;
    indices.clear();
    size_t start = 0;
    for (;;) {
        size_t comma = std::min(text.find(',', start), slash);
        uint32_t index = 0;
        if (!parseWholeNumber(text.substr(start, comma - start), count, index) || index == 0 || !indices.insert(index).second)
            return false;
        if (comma == slash) return true;
        start = comma + 1;
    }
}

} // namespace ppmcl
