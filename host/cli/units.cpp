#include "cli/units.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <regex>

namespace ppmcl {

// A decimal number, then at most one suffix letter, which `scale` turns into a factor (<= 0: not allowed).
static std::optional<double> parseScaled(const std::string& text, double (*scale)(char)) {
    static const std::regex form(R"(([0-9]+(\.[0-9]+)?([eE][+-]?[0-9]+)?)([A-Za-z]?))");
    std::smatch parts;
    if (!std::regex_match(text, parts, form)) return std::nullopt;
    double factor = 1;
    if (parts[4].length() > 0) {
        factor = scale(parts[4].str()[0]);
        if (factor <= 0) return std::nullopt;
    }
    double value = std::strtod(parts[1].str().c_str(), nullptr) * factor;
    if (!std::isfinite(value)) return std::nullopt;
    return value;
}

std::optional<uint64_t> parseCount(const std::string& text) {
    if (!text.empty() && text.find_first_not_of("0123456789") == std::string::npos) {
        errno = 0;
        unsigned long long value = std::strtoull(text.c_str(), nullptr, 10);
        if (errno == ERANGE) return std::nullopt;
        return uint64_t(value);
    }
    auto value = parseScaled(text, [](char c) -> double {
        switch (c) { case 'k': case 'K': return 1e3; case 'M': case 'm': return 1e6; case 'G': case 'g': return 1e9; default: return -1; }
    });
    // 2^64 is exact in double: anything below it converts without overflow.
    if (!value || *value != std::floor(*value) || *value >= 18446744073709551616.0) return std::nullopt;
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
