// ppmcl's files under $XDG_CACHE_HOME/ppmcl (or ~/.cache/ppmcl): tuned settings, and built
// OpenCL program binaries keyed by device, driver, options and source, so a second render of
// a scene of the same kind does not recompile.
#pragma once
#include <optional>
#include <string>
#include <vector>

namespace ppmcl {

std::string cacheDirectory();

// A stable key (hex) for everything a built program depends on.
std::string programCacheKey(const std::string& device, const std::string& driver, const std::string& options,
                            const std::string& source);
std::optional<std::vector<unsigned char>> loadProgramBinary(const std::string& key);
// Atomic; a cache that cannot be written is only a lost optimisation, so failures are ignored.
void storeProgramBinary(const std::string& key, const std::vector<unsigned char>& binary);

} // namespace ppmcl
