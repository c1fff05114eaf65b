// What mpirun and srun tell the processes they start, read before MPI is (or cannot be) started.
#pragma once
#include <cstdlib>
#include <string>

namespace ppmcl {

// The number of processes a launcher says it started (0: none did): Open MPI's mpirun sets
// OMPI_COMM_WORLD_SIZE, PMIx launchers (srun --mpi=pmix) PMIX_RANK with the size unknown
// here, PMI-2 launchers PMI_SIZE.
inline int launchedProcessCount() {
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
        if (const char* value = std::getenv(name); value && *value) return std::atoi(value);
    if (std::getenv("PMIX_RANK")) return 2; // some launcher with PMIx: let MPI say how many
    return 0;
}

} // namespace ppmcl
