// `ppmcl devices`: the OpenCL platforms and devices, numbered as --device takes them.
#include <iostream>

#include "cli/commands.h"
#include "device/opencl_context.h"
#include "device/tuning_cache.h"
#include "distributed/distributed.h"

#include <cmath>

namespace ppmcl {

void addDevicesCommand(CLI::App& app, std::function<int()>& run) {
    CLI::App* command = app.add_subcommand("devices", "List OpenCL devices with the index --device takes");
    command->callback([&run] {
        run = [] {
            for (const DeviceDescription& d : listDevices()) {
                std::cout << d.index << ": " << d.name << "\n"
                          << "   platform: " << d.platform << ", " << d.version << ", " << d.type << "\n"
                          << "   compute units: " << d.computeUnits << ", memory: " << (d.globalMemory >> 20)
                          << " MiB, fp64: " << (d.fp64 ? "yes" : "no")
                          << ", 64-bit atomics: " << (d.int64Atomics ? "yes" : "no") << "\n";
                if (auto tuned = loadTuning(d.name))
                    std::cout << "   tuned: batch " << tuned->batch << ", work-group "
                              << (tuned->workGroupSize ? std::to_string(tuned->workGroupSize) : "driver") << ", "
                              << std::lround(tuned->photonsPerSecond) << " photons/s on " << tuned->scene << "\n";
            }
            std::cout << "several devices: render --device 0,1 or --device all; several processes (mpirun, srun): "
                      << (builtWithMpi() ? "built with MPI" : "not built (no MPI; -DPPMCL_MPI=ON with libopenmpi-dev)") << "\n";
            return int(ExitOk);
        };
    });
}

} // namespace ppmcl
