// The cache directories an OpenCL run depends on, checked once before the first OpenCL call:
// an unusable one must cost only speed, never the run.
#pragma once
#include <string>

namespace ppmcl {

// "" if `directory` can be used (it exists as a writable directory, or its nearest existing
// ancestor is one, so it can be made); else why not, naming the path at fault.
std::string directoryProblem(const std::string& directory);

// PoCL keeps compiled kernels in $POCL_CACHE_DIR, else $XDG_CACHE_HOME/pocl/kcache (else
// ~/.cache/pocl/kcache), and where it cannot use that directory it reports no device at all.
// If it is unusable, points POCL_CACHE_DIR at a fresh temporary directory (removed at exit)
// and says so on stderr; ppmcl's own cache (tuning, program binaries), if unusable, gets a
// warning and the run goes on uncached. Does its work once per process; a no-op after that.
void prepareCacheDirectories();

} // namespace ppmcl
