// Command-line quantities: counts with k/M/G suffixes ("10M"), durations ("30s", "2m", "1h").
#pragma once
#include <cstdint>
#include <optional>
#include <string>

namespace ppmcl {

// Plain digits are read exactly (all of 0..2^64-1); with a fraction, an exponent or a suffix
// the value must still be a whole number below 2^64. No sign, no spaces, no hexadecimal.
std::optional<uint64_t> parseCount(const std::string& text);    // "10M" -> 10000000
std::optional<double> parseDuration(const std::string& text);   // seconds; "90" = "90s"
std::string formatCount(double count);                          // 12345678 -> "12.3M"

} // namespace ppmcl
