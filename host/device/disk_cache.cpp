#include "device/disk_cache.h"

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "util/atomic_file.h"

namespace ppmcl {

namespace fs = std::filesystem;

std::string cacheDirectory() {
    const char* xdg = std::getenv("XDG_CACHE_HOME");
    const char* home = std::getenv("HOME");
    fs::path base = xdg && *xdg ? fs::path(xdg) : fs::path(home ? home : "/tmp") / ".cache";
    return (base / "ppmcl").string();
}

std::string programCacheKey(const std::string& device, const std::string& driver, const std::string& options,
                            const std::string& source) {
    // Two independent 64-bit FNV-1a hashes: a collision would need both to agree.
    uint64_t a = 0xcbf29ce484222325ULL, b = 0x84222325cbf29ce4ULL;
    for (const std::string* part : {&device, &driver, &options, &source}) {
        for (unsigned char c : *part) {
            a = (a ^ c) * 0x100000001b3ULL;
            b = (b ^ c) * 0x100000001b3ULL + 0x9e37;
        }
        a = (a ^ 0xff) * 0x100000001b3ULL; // separator, so "ab"+"c" differs from "a"+"bc"
        b = (b ^ 0xff) * 0x100000001b3ULL;
    }
    char text[40];
    std::snprintf(text, sizeof text, "%016llx%016llx", (unsigned long long)a, (unsigned long long)b);
    return text;
}

static fs::path programPath(const std::string& key) { return fs::path(cacheDirectory()) / "programs" / (key + ".bin"); }

std::optional<std::vector<unsigned char>> loadProgramBinary(const std::string& key) {
    std::ifstream in(programPath(key), std::ios::binary);
    if (!in) return std::nullopt;
    std::vector<unsigned char> binary((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (binary.empty()) return std::nullopt;
    return binary;
}

void storeProgramBinary(const std::string& key, const std::vector<unsigned char>& binary) {
    std::error_code ec;
    fs::path path = programPath(key);
    fs::create_directories(path.parent_path(), ec);
    try {
        writeFileAtomically(path.string(), std::string_view(reinterpret_cast<const char*>(binary.data()), binary.size()));
    } catch (const OutputError&) {
        // A cache that cannot be written is only a lost optimisation; the program is built.
    }
}

} // namespace ppmcl
