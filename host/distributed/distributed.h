// Joining the other processes of a distributed render: `mpirun -n K ppmcl render ...` or
// Slurm's `srun`, in a build with MPI (-DPPMCL_MPI=ON, Debian's Open MPI).
#pragma once
#include <memory>

#include "render/batch_exchange.h"

namespace ppmcl {

// The processes this one was launched with, where ppmcl was built with MPI and started by
// mpirun or srun; nullptr for a process on its own (then everything is as without MPI).
// A build without MPI that mpirun starts several times refuses (UsageError) rather than
// render the same image K times.
std::unique_ptr<BatchExchange> joinDistributedRun();

// Whether this build can join a distributed render.
bool builtWithMpi();

} // namespace ppmcl
