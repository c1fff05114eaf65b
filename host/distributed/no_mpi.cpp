// A build without MPI: every render is one process.
#include <string>

#include "distributed/distributed.h"
#include "distributed/launch_environment.h"
#include "util/errors.h"

namespace ppmcl {

std::unique_ptr<BatchExchange> joinDistributedRun() {
    int processes = launchedProcessCount();
    if (processes > 1)
        throw UsageError("started as one of " + std::to_string(processes) +
                         " processes (mpirun or srun), but this ppmcl was built without MPI: each would render the whole "
                         "image alone; rebuild with -DPPMCL_MPI=ON (Debian: libopenmpi-dev) or start one process");
    return nullptr;
}

bool builtWithMpi() { return false; }

} // namespace ppmcl
