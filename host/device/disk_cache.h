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

struct CachedProgram {
    std::optional<std::vector<unsigned char>> binary; // verified: safe to hand to the driver
    std::string path;
    std::string damage; // why an entry that exists was not usable ("" when absent or good); it is removed
};

// The entry for `key`, checked (format, its own key, size, checksum) before anything reads
// it as a program: drivers assert or crash on a truncated or foreign binary.
CachedProgram loadProgramBinary(const std::string& key);
// Atomic; a cache that cannot be written is only a lost optimisation, so failures are ignored.
void storeProgramBinary(const std::string& key, const std::vector<unsigned char>& binary);

} // namespace ppmcl
