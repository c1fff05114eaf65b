// OpenCL platform and device choice, program build (with the build log on failure), queues.
#pragma once
#include <CL/opencl.hpp>

#include <stdexcept>
#include <string>
#include <vector>

#include "device/kernel_sources.h"
#include "util/errors.h"

namespace ppmcl {

// Any OpenCL failure (exit code 3); the message names the call.
using OpenClError = DeviceError;

struct DeviceDescription {
    int index = 0; // what --device takes
    std::string platform, name, version, driver, type;
    cl_ulong globalMemory = 0;
    cl_uint computeUnits = 0;
    cl_ulong maxAllocation = 0;
    bool fp64 = false, int64Atomics = false;
    cl::Device device;
};

// Every device of every platform, numbered in enumeration order.
std::vector<DeviceDescription> listDevices();

class OpenClContext {
public:
    // selector: "" (the first device; $PPMCL_DEVICE if set), an index, or part of a name.
    explicit OpenClContext(const std::string& selector = "");

    // Builds kernels/<mainFile> with its includes expanded; throws OpenClError with the log.
    cl::Program buildProgram(const std::string& mainFile, const std::string& options,
                             const std::vector<EmbeddedSource>& extraSources = {}) const;

    // A buffer of `bytes`, or OpenClError naming `what`, the size and what the device allows.
    // PPMCL_MAX_ALLOCATION_MB lowers the device's limit (to test this path, or to share a GPU).
    cl::Buffer createBuffer(const char* what, size_t bytes, cl_mem_flags flags, void* hostData = nullptr);

    const DeviceDescription& description() const { return description_; }
    // Whether the last buildProgram came from the on-disk binary cache ($PPMCL_PROGRAM_CACHE=0: never).
    bool lastBuildWasCached() const { return lastBuildWasCached_; }
    void setProgramCache(bool enabled) { programCache_ = enabled; }
    cl::Context& context() { return context_; }
    cl::CommandQueue& queue() { return queue_; }

private:
    DeviceDescription description_;
    cl::Context context_;
    cl::CommandQueue queue_;
    mutable bool lastBuildWasCached_ = false;
    bool programCache_ = true;
};

// "clEnqueueNDRangeKernel(tracePhotons): CL_OUT_OF_RESOURCES (-5)"
std::string describeClError(const cl::Error& error);

} // namespace ppmcl
