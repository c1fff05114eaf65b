// OpenCL platform and device choice, program build (with the build log on failure), queues.
#pragma once
#include <CL/opencl.hpp>

#include <atomic>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "device/kernel_sources.h"
#include "util/errors.h"

namespace ppmcl {

// Any OpenCL failure (exit code 3); the message names the call.
using OpenClError = DeviceError;

// A setting that this device cannot run safely, e.g. a work-group too large for a kernel's
// private memory (exit code 2, as for a bad flag): names the setting, the limit and why.
class UnsupportedSettingError : public UsageError {
public:
    using UsageError::UsageError;
};

// How many work-items one group of a kernel may hold.
struct WorkGroupLimit {
    size_t kernelMaximum = 0; // CL_KERNEL_WORK_GROUP_SIZE: the most the driver may choose itself
    size_t safeMaximum = 0;   // at most kernelMaximum; less where private memory bounds it
    std::string reason;       // what bounds safeMaximum, for messages
};

struct DeviceDescription {
    int index = 0; // what --device takes
    std::string platform, name, version, driver, type;
    cl_ulong globalMemory = 0;
    cl_uint computeUnits = 0;
    cl_ulong maxAllocation = 0;
    bool fp64 = false, int64Atomics = false;
    cl::Device device;
    // A CPU device's buffers and work-group stacks are the host's memory and threads.
    bool usesHostMemory() const { return type == "CPU"; }
};

// Every device of every platform, numbered in enumeration order.
std::vector<DeviceDescription> listDevices();

// The devices that a --device value (else $PPMCL_DEVICE) names, as indices for OpenClContext:
// one as OpenClContext takes it, "all", or a comma-separated list such as "0,2".
std::vector<std::string> resolveDeviceList(const std::string& requested);

class OpenClContext {
public:
    // selector: "" (the first device; $PPMCL_DEVICE if set), an index, or part of a name;
    // a list or "all" is refused (resolveDeviceList takes those).
    explicit OpenClContext(const std::string& selector = "");

    // Builds kernels/<mainFile> with its includes expanded; throws OpenClError with the log.
    cl::Program buildProgram(const std::string& mainFile, const std::string& options,
                             const std::vector<EmbeddedSource>& extraSources = {}) const;

    // A buffer of `bytes`, or OpenClError naming `what`, the size and what the device allows.
    // PPMCL_MAX_ALLOCATION_MB lowers the device's limit (to test this path, or to share a GPU).
    // On a CPU device the host's free memory (and `ulimit -v`) bounds it too, checked before
    // the driver is asked: PoCL allocates lazily and asserts when that allocation fails.
    cl::Buffer createBuffer(const char* what, size_t bytes, cl_mem_flags flags, void* hostData = nullptr);
    // The largest buffer createBuffer would grant now; `why` gets what bounds it.
    cl_ulong allocationLimit(std::string* why = nullptr) const;

    // `privateArrayBytes`: what the kernel's private arrays take per work-item, which drivers
    // may not report (PoCL 3.1 says 1024 bytes for every kernel).
    WorkGroupLimit workGroupLimit(const cl::Kernel& kernel, size_t privateArrayBytes) const;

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
    // Bytes in live buffers from createBuffer (shared with the drivers' release callbacks).
    std::shared_ptr<std::atomic<cl_ulong>> liveBytes_ = std::make_shared<std::atomic<cl_ulong>>(0);
};

// "clEnqueueNDRangeKernel(tracePhotons): CL_OUT_OF_RESOURCES (-5)"
std::string describeClError(const cl::Error& error);

} // namespace ppmcl
