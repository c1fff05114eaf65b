#include "cli/units.h"

#include <cmath>
#include <cstdio>

namespace ppmcl {

static std::optional<double> parseScaled(const std::string& text, double (*scale)(char)) {
    if (text.empty()) return std::nullopt;
    size_t used = 0;
    double value;
    try {
        value = std::stod(text, &used);
    } catch (...) {
        return std::nullopt;
    }
    double factor = 1;
    if (used < text.size()) {
        if (used + 1 != text.size()) return std::nullopt;
        factor = scale(text.back());
        if (factor <= 0) return std::nullopt;
    }
    value *= factor;
    if (!std::isfinite(value) || value < 0) return std::nullopt;
    return value;
}

std::optional<uint64_t> parseCount(const std::string& text) {
    auto value = parseScaled(text, [](char c) -> double {
        switch (c) { case 'k': case 'K': return 1e3; case 'M': case 'm': return 1e6; case 'G': case 'g': return 1e9; default: return -1; }
    });
    if (!value || *value != std::floor(*value) || *value > 1.8e19) return std::nullopt;
    return uint64_t(*value);
}

std::optional<double> parseDuration(const std::string& text) {
    return parseScaled(text, [](char c) -> double {
        switch (c) { case 's': return 1; case 'm': return 60; case 'h': return 3600; default: return -1; }
    });
}

std::string formatCount(double count) {
    char buffer[32];
    if (count >= 1e9) std::snprintf(buffer, sizeof buffer, "%.2fG", count / 1e9);
    else if (count >= 1e6) std::snprintf(buffer, sizeof buffer, "%.2fM", count / 1e6);
    else if (count >= 1e3) std::snprintf(buffer, sizeof buffer, "%.1fk", count / 1e3);
    else std::snprintf(buffer, sizeof buffer, "%.0f", count);
    return buffer;
}

} // namespace ppmcl
