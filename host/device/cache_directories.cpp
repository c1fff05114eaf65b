#include "device/cache_directories.h"

#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>

#include "device/disk_cache.h"
#include "util/errors.h"

namespace ppmcl {

namespace fs = std::filesystem;

std::string directoryProblem(const std::string& directory) {
    fs::path path = directory.empty() ? fs::path(".") : fs::path(directory);
    std::error_code ec;
    while (!fs::exists(path, ec)) {
        fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
        if (parent == path) break;
        path = parent;
    }
    if (!fs::is_directory(path, ec)) return path.string() + " is not a directory";
    if (access(path.c_str(), W_OK | X_OK) != 0) return path.string() + ": " + std::strerror(errno);
    return "";
}

static std::string temporaryPoclCache;

static void removeTemporaryPoclCache() {
    std::error_code ec;
    fs::remove_all(temporaryPoclCache, ec);
}

static void preparePoclCache() {
    const char* explicitDirectory = std::getenv("POCL_CACHE_DIR");
    const char* xdg = std::getenv("XDG_CACHE_HOME");
    const char* home = std::getenv("HOME");
    std::string variable, directory;
    // The XDG base directory spec ignores a relative XDG_CACHE_HOME; so does ppmcl.
    if (xdg && !fs::path(xdg).is_absolute()) xdg = nullptr;
    // Set but empty or blank, POCL_CACHE_DIR makes PoCL assert at start: it is unusable too.
    bool blank = explicitDirectory && std::string(explicitDirectory).find_first_not_of(" \t") == std::string::npos;
    if (explicitDirectory) {
        variable = "POCL_CACHE_DIR";
        directory = explicitDirectory;
    } else if (xdg && *xdg) {
        variable = "XDG_CACHE_HOME";
        directory = (fs::path(xdg) / "pocl" / "kcache").string();
    } else {
        variable = "HOME";
        directory = (fs::path(home ? home : "/tmp") / ".cache" / "pocl" / "kcache").string();
    }
    std::string problem = blank ? "it is empty" : directoryProblem(directory);
    if (blank) directory = "\"" + directory + "\"";
    if (problem.empty() && !explicitDirectory && xdg == nullptr && std::getenv("XDG_CACHE_HOME")) {
        setenv("POCL_CACHE_DIR", directory.c_str(), 1); // PoCL would take the relative one
        return;
    }
    if (problem.empty()) return;
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = (fs::path(tmp && *tmp ? tmp : "/tmp") / "ppmcl-pocl-XXXXXX").string();
    if (!mkdtemp(pattern.data()))
        throw UsageError("PoCL's kernel cache " + directory + " (from $" + variable + ") is unusable (" + problem +
                         ") and no temporary directory could be made in " + pattern + ": set POCL_CACHE_DIR to a writable directory");
    temporaryPoclCache = pattern;
    std::atexit(removeTemporaryPoclCache);
    setenv("POCL_CACHE_DIR", pattern.c_str(), 1);
    std::cerr << "ppmcl: warning: PoCL's kernel cache " << directory << " (from $" << variable << ") is unusable ("
              << problem << "); using " << pattern << " for this run. Set " << variable
              << " to a writable directory to keep compiled kernels between runs.\n";
}

void prepareCacheDirectories() {
    static bool done = false;
    if (done) return;
    done = true;
    preparePoclCache();
    // The disk cache's readers and writers already treat a failure as a miss.
    std::string problem = directoryProblem(cacheDirectory());
    if (!problem.empty())
        std::cerr << "ppmcl: warning: the cache directory " << cacheDirectory() << " is unusable (" << problem
                  << "); running without it: no stored tuning, kernels compiled on every run.\n";
}

} // namespace ppmcl
