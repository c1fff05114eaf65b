#include "device/opencl_context.h"

#include "device/cache_directories.h"
#include "device/disk_cache.h"

#include <pthread.h>
#include <sys/resource.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

namespace ppmcl {

static const char* errorName(cl_int code) {
    switch (code) {
    case CL_DEVICE_NOT_FOUND: return "CL_DEVICE_NOT_FOUND";
    case CL_DEVICE_NOT_AVAILABLE: return "CL_DEVICE_NOT_AVAILABLE";
    case CL_COMPILER_NOT_AVAILABLE: return "CL_COMPILER_NOT_AVAILABLE";
    case CL_MEM_OBJECT_ALLOCATION_FAILURE: return "CL_MEM_OBJECT_ALLOCATION_FAILURE";
    case CL_OUT_OF_RESOURCES: return "CL_OUT_OF_RESOURCES";
    case CL_OUT_OF_HOST_MEMORY: return "CL_OUT_OF_HOST_MEMORY";
    case CL_BUILD_PROGRAM_FAILURE: return "CL_BUILD_PROGRAM_FAILURE";
    case CL_INVALID_VALUE: return "CL_INVALID_VALUE";
    case CL_INVALID_BUFFER_SIZE: return "CL_INVALID_BUFFER_SIZE";
    case CL_INVALID_KERNEL_ARGS: return "CL_INVALID_KERNEL_ARGS";
    case CL_INVALID_WORK_GROUP_SIZE: return "CL_INVALID_WORK_GROUP_SIZE";
    case CL_INVALID_ARG_SIZE: return "CL_INVALID_ARG_SIZE";
    case CL_PLATFORM_NOT_FOUND_KHR: return "CL_PLATFORM_NOT_FOUND_KHR (no OpenCL platform)";
    default: return "OpenCL error";
    }
}

std::string describeClError(const cl::Error& error) {
    std::ostringstream out;
    out << error.what() << ": " << errorName(error.err()) << " (" << error.err() << ")";
    return out.str();
}

std::vector<DeviceDescription> listDevices() {
    prepareCacheDirectories(); // before the first OpenCL call: PoCL reads POCL_CACHE_DIR once
    std::vector<cl::Platform> platforms;
    try {
        cl::Platform::get(&platforms);
    } catch (const cl::Error& e) {
        throw OpenClError("no OpenCL platform found (" + describeClError(e) +
                          "): install an OpenCL driver, e.g. `apt-get install pocl-opencl-icd` for the CPU");
    }
    if (platforms.empty())
        throw OpenClError("no OpenCL platform found: install an OpenCL driver, e.g. "
                          "`apt-get install pocl-opencl-icd` for the CPU");
    std::vector<DeviceDescription> devices;
    for (cl::Platform& platform : platforms) {
        std::vector<cl::Device> found;
        try {
            platform.getDevices(CL_DEVICE_TYPE_ALL, &found);
        } catch (const cl::Error&) {
            continue; // a platform without devices
        }
        for (cl::Device& device : found) {
            DeviceDescription d;
            d.index = int(devices.size());
            d.platform = platform.getInfo<CL_PLATFORM_NAME>();
            d.name = device.getInfo<CL_DEVICE_NAME>();
            d.version = device.getInfo<CL_DEVICE_VERSION>();
            d.driver = device.getInfo<CL_DRIVER_VERSION>();
            cl_device_type type = device.getInfo<CL_DEVICE_TYPE>();
            d.type = type & CL_DEVICE_TYPE_GPU ? "GPU" : type & CL_DEVICE_TYPE_CPU ? "CPU" : "other";
            d.globalMemory = device.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
            d.computeUnits = device.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>();
            d.maxAllocation = device.getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
            std::string extensions = device.getInfo<CL_DEVICE_EXTENSIONS>();
            d.fp64 = extensions.find("cl_khr_fp64") != std::string::npos;
            d.int64Atomics = extensions.find("cl_khr_int64_base_atomics") != std::string::npos;
            d.device = device;
            devices.push_back(d);
        }
    }
    if (devices.empty()) {
        std::string names;
        for (cl::Platform& platform : platforms) names += (names.empty() ? "" : ", ") + platform.getInfo<CL_PLATFORM_NAME>();
        throw OpenClError("OpenCL platforms exist (" + names + ") but none has a device");
    }
    return devices;
}

static std::string listForMessage(const std::vector<DeviceDescription>& devices) {
    std::string text;
    for (const auto& d : devices) text += "\n  " + std::to_string(d.index) + ": " + d.name + " (" + d.platform + ")";
    return text;
}

// `selector` names a device as --device takes it; `source` says where it came from, for the message.
static const DeviceDescription& selectDevice(const std::vector<DeviceDescription>& devices, const std::string& selector,
                                             const std::string& source) {
    if (selector.empty()) return devices[0];
    // A blank name would match every device's name: refused, as an empty one is.
    if (selector.find_first_not_of(" \t") == std::string::npos)
        throw UsageError(source + ": expected an index or part of a device name, got a blank value; the devices are:" +
                         listForMessage(devices));
    if (selector.find_first_not_of("0123456789") == std::string::npos) {
        errno = 0;
        unsigned long long index = std::strtoull(selector.c_str(), nullptr, 10);
        if (errno != ERANGE && index < devices.size()) return devices[size_t(index)];
    } else {
        for (const auto& d : devices)
            if (d.name.find(selector) != std::string::npos || d.platform.find(selector) != std::string::npos) return d;
    }
    throw UsageError(source + ": expected an index from 0 to " + std::to_string(devices.size() - 1) +
                     " or part of a device or platform name; the devices are:" + listForMessage(devices));
}

// The selector in force (--device, else $PPMCL_DEVICE) and how a message names it.
static std::pair<std::string, std::string> effectiveSelector(const std::string& requested) {
    const char* environment = std::getenv("PPMCL_DEVICE");
    if (requested.empty() && environment && !*environment)
        throw UsageError("PPMCL_DEVICE: set but empty; expected an index from `ppmcl devices` or part of a device name "
                         "(unset it for the first device)");
    if (requested.empty() && environment) return {environment, std::string("PPMCL_DEVICE=") + environment};
    return {requested, "--device " + requested};
}

static bool namesSeveral(const std::string& selector) { return selector == "all" || selector.find(',') != std::string::npos; }

std::vector<std::string> resolveDeviceList(const std::string& requested) {
    std::vector<DeviceDescription> devices = listDevices();
    auto [selector, source] = effectiveSelector(requested);
    std::vector<int> indices;
    if (selector.empty()) {
        indices.push_back(devices.front().index);
    } else if (selector == "all") {
        for (const auto& d : devices) indices.push_back(d.index);
    } else {
        size_t begin = 0;
        for (;;) {
            size_t end = selector.find(',', begin);
            std::string one = selector.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
            if (one.empty())
                throw UsageError(source + ": expected a comma-separated list of indices or names, got an empty entry");
            int index = selectDevice(devices, one, source).index;
            if (std::find(indices.begin(), indices.end(), index) != indices.end())
                throw UsageError(source + ": device " + std::to_string(index) + " (" + devices[size_t(index)].name +
                                 ") is named twice; each device takes part once");
            indices.push_back(index);
            if (end == std::string::npos) break;
            begin = end + 1;
        }
    }
    std::vector<std::string> list;
    for (int index : indices) list.push_back(std::to_string(index));
    return list;
}

OpenClContext::OpenClContext(const std::string& requested) {
    std::vector<DeviceDescription> devices = listDevices();
    auto [selector, source] = effectiveSelector(requested);
    if (namesSeveral(selector))
        throw UsageError(source + ": this command runs on one device; several (a list, or all) are for `ppmcl render`");
    description_ = selectDevice(devices, selector, source);
    try {
        context_ = cl::Context(description_.device);
        queue_ = cl::CommandQueue(context_, description_.device);
    } catch (const cl::Error& e) {
        throw OpenClError("cannot open OpenCL device " + description_.name + ": " + describeClError(e));
    }
}

static std::string mebibytes(cl_ulong bytes) { return std::to_string((bytes + (1 << 20) - 1) >> 20) + " MiB"; }

// A "Name:   123 kB" line of a /proc file, in bytes; nullopt where there is none (not Linux).
static std::optional<cl_ulong> procKilobytes(const char* file, const char* name) {
    std::ifstream in(file);
    for (std::string line; std::getline(in, line);)
        if (line.compare(0, std::strlen(name), name) == 0 && line.size() > std::strlen(name) && line[std::strlen(name)] == ':')
            return cl_ulong(std::strtoull(line.c_str() + std::strlen(name) + 1, nullptr, 10)) << 10;
    return std::nullopt;
}

// What the host can still give this process: the kernel's MemAvailable and, under
// `ulimit -v`, what the address-space limit leaves. Malloc ignores the first (the kernel
// overcommits, then kills) and fails past the second.
static cl_ulong hostMemoryAvailable(std::string& why) {
    cl_ulong available = ~cl_ulong(0);
    if (auto free = procKilobytes("/proc/meminfo", "MemAvailable")) {
        available = *free;
        why = "the host has " + mebibytes(*free) + " available";
    }
    rlimit limit{};
    auto used = procKilobytes("/proc/self/status", "VmSize");
    if (getrlimit(RLIMIT_AS, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY && used) {
        cl_ulong left = limit.rlim_cur > *used ? limit.rlim_cur - *used : 0;
        if (left < available) {
            available = left;
            why = "the address-space limit (ulimit -v) of " + mebibytes(limit.rlim_cur) + " leaves " + mebibytes(left) +
                  " with " + mebibytes(*used) + " in use";
        }
    }
    return available;
}

cl_ulong OpenClContext::allocationLimit(std::string* why) const {
    cl_ulong limit = description_.maxAllocation;
    std::string reason = "its largest allocation (CL_DEVICE_MAX_MEM_ALLOC_SIZE) is " + mebibytes(limit);
    auto lower = [&](cl_ulong value, const std::string& because) {
        if (value < limit) limit = value, reason = because;
    };
    if (const char* cap = std::getenv("PPMCL_MAX_ALLOCATION_MB")) {
        // Whole MiB only: strtoull read "garbage" and "" as 0 and "-1" as no limit at all.
        std::string text = cap;
        errno = 0;
        unsigned long long mib = text.empty() || text.find_first_not_of("0123456789") != std::string::npos
                                     ? ~0ull
                                     : std::strtoull(cap, nullptr, 10);
        if (errno == ERANGE || mib > (1ull << 40))
            throw UsageError("PPMCL_MAX_ALLOCATION_MB=" + text + ": expected a whole number of MiB, at most 2^40");
        lower(cl_ulong(mib) << 20, "PPMCL_MAX_ALLOCATION_MB=" + text);
    }
    cl_ulong live = *liveBytes_;
    lower(description_.globalMemory > live ? description_.globalMemory - live : 0,
          "its " + mebibytes(description_.globalMemory) + " of global memory hold " + mebibytes(live) + " of buffers already");
    if (description_.usesHostMemory()) {
        // Headroom for what the host and the driver allocate beside the buffers.
        constexpr cl_ulong reserve = cl_ulong(64) << 20;
        std::string hostWhy;
        cl_ulong host = hostMemoryAvailable(hostWhy);
        lower(host > reserve ? host - reserve : 0, hostWhy + ", less 64 MiB kept for the host");
    }
    if (why) *why = reason;
    return limit;
}

cl::Buffer OpenClContext::createBuffer(const char* what, size_t bytes, cl_mem_flags flags, void* hostData) {
    auto refusal = [&](const std::string& why) {
        return OpenClError("cannot allocate " + mebibytes(bytes) + " for " + what + " on " + description_.name + " (" + why +
                           "); lower the resolution or use a device with more memory");
    };
    std::string why;
    if (bytes > allocationLimit(&why)) throw refusal(why);
    // On a CPU device, host-allocated buffers are allocated now, so a failure is an error here
    // rather than an assertion at first use; the memory is the same host memory either way.
    if (description_.usesHostMemory()) flags |= CL_MEM_ALLOC_HOST_PTR;
    try {
        cl::Buffer buffer(context_, flags | (hostData ? CL_MEM_COPY_HOST_PTR : 0), std::max<size_t>(1, bytes), hostData);
        struct Release {
            std::shared_ptr<std::atomic<cl_ulong>> live;
            cl_ulong bytes;
        };
        *liveBytes_ += bytes;
        auto* release = new Release{liveBytes_, bytes};
        if (clSetMemObjectDestructorCallback(buffer(), [](cl_mem, void* data) {
                auto* r = static_cast<Release*>(data);
                *r->live -= r->bytes;
                delete r;
            }, release) != CL_SUCCESS) {
            *liveBytes_ -= bytes;
            delete release;
        }
        return buffer;
    } catch (const cl::Error& e) {
        throw refusal(describeClError(e));
    }
}

// The stack of the threads this process creates with default attributes, as PoCL's workers are.
static size_t workerStackBytes() {
    size_t bytes = 0;
#ifdef __GLIBC__
    pthread_attr_t attributes;
    if (pthread_getattr_default_np(&attributes) == 0) {
        pthread_attr_getstacksize(&attributes, &bytes);
        pthread_attr_destroy(&attributes);
    }
#endif
    rlimit limit{};
    if (bytes == 0 && getrlimit(RLIMIT_STACK, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) bytes = limit.rlim_cur;
    return bytes ? bytes : size_t(2) << 20; // the smallest default of common C libraries
}

WorkGroupLimit OpenClContext::workGroupLimit(const cl::Kernel& kernel, size_t privateArrayBytes) const {
    const cl::Device& device = description_.device;
    WorkGroupLimit limit;
    limit.kernelMaximum = std::min(kernel.getWorkGroupInfo<CL_KERNEL_WORK_GROUP_SIZE>(device),
                                   device.getInfo<CL_DEVICE_MAX_WORK_ITEM_SIZES>().at(0));
    limit.safeMaximum = limit.kernelMaximum;
    limit.reason = "its CL_KERNEL_WORK_GROUP_SIZE";
    if (!description_.usesHostMemory()) return limit;
    // A CPU driver runs a work-group on one worker thread, and PoCL keeps the private variables
    // of all its work-items in arrays on that thread's stack: 4096 items of a 2 KiB eye stack
    // overflow an 8 MiB stack (measured: SIGSEGV). Half the stack is left for the rest.
    size_t perItem = size_t(kernel.getWorkGroupInfo<CL_KERNEL_PRIVATE_MEM_SIZE>(device)) + privateArrayBytes;
    size_t stack = workerStackBytes();
    size_t fit = std::max<size_t>(1, stack / 2 / std::max<size_t>(1, perItem));
    if (fit < limit.safeMaximum) {
        limit.safeMaximum = fit;
        limit.reason = "each work-item takes about " + std::to_string(perItem) + " bytes of private memory, and a CPU driver keeps a "
                       "whole work-group's on one worker thread's " + mebibytes(stack) + " stack (ulimit -s); " +
                       std::to_string(fit) + " fit in half of it";
    }
    return limit;
}

// Once per entry and process: the entry is rebuilt, and a cache that cannot be written would
// otherwise repeat the line at every build.
static void reportDamagedCacheEntry(const CachedProgram& entry) {
    static std::mutex mutex;
    static std::set<std::string> reported;
    std::lock_guard<std::mutex> lock(mutex);
    if (reported.insert(entry.path).second)
        std::fprintf(stderr, "ppmcl: the program cache entry %s is damaged (%s); rebuilding it\n", entry.path.c_str(),
                     entry.damage.c_str());
}

cl::Program OpenClContext::buildProgram(const std::string& mainFile, const std::string& options,
                                        const std::vector<EmbeddedSource>& extraSources) const {
    std::string source = expandKernelSource(mainFile, extraSources);
    std::string flags = "-cl-std=CL1.2 " + options;
    const char* cacheSetting = std::getenv("PPMCL_PROGRAM_CACHE");
    bool useCache = programCache_ && !(cacheSetting && std::string(cacheSetting) == "0");
    std::string key = programCacheKey(description_.name, description_.driver, flags, source);
    lastBuildWasCached_ = false;
    if (useCache) {
        CachedProgram entry = loadProgramBinary(key);
        if (!entry.damage.empty()) reportDamagedCacheEntry(entry);
        if (const auto& binary = entry.binary) {
            try {
                cl::Program cached(context_, {description_.device}, {*binary});
                cached.build(std::vector<cl::Device>{description_.device}, flags.c_str());
                lastBuildWasCached_ = true;
                return cached;
            } catch (const cl::Error&) {
                // A stale or foreign binary: build from source below and replace it.
            }
        }
    }
    cl::Program program(context_, source);
    try {
        program.build(std::vector<cl::Device>{description_.device}, flags.c_str());
        if (useCache) {
            std::vector<std::vector<unsigned char>> binaries = program.getInfo<CL_PROGRAM_BINARIES>();
            if (binaries.size() == 1) storeProgramBinary(key, binaries[0]);
        }
    } catch (const cl::Error& e) {
        std::string log;
        try {
            log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(description_.device);
        } catch (const cl::Error&) {
            log = "(no build log available)";
        }
        throw OpenClError("clBuildProgram failed for kernels/" + mainFile + " with options '" + options +
                          "' on " + description_.name + ": " + describeClError(e) + "\nbuild log:\n" + log);
    }
    return program;
}

static const EmbeddedSource* findSource(const std::string& path, const std::vector<EmbeddedSource>& extra) {
    for (const auto& s : extra)
        if (path == s.path) return &s;
    for (const auto& s : embeddedKernelSources())
        if (path == s.path) return &s;
    return nullptr;
}

static void expandInto(const std::string& path, const std::vector<EmbeddedSource>& extra,
                       std::set<std::string>& included, std::string& out) {
    if (!included.insert(path).second) return;
    const EmbeddedSource* source = findSource(path, extra);
    if (!source) throw OpenClError("kernel source " + path + " is not embedded in this build");
    std::string directory = path.find('/') == std::string::npos ? "" : path.substr(0, path.rfind('/') + 1);
    std::istringstream lines(source->text);
    std::string line;
    while (std::getline(lines, line)) {
        size_t start = line.find("#include \"");
        if (start != std::string::npos && line.find_first_not_of(" \t") == start) {
            std::string name = line.substr(start + 10, line.find('"', start + 10) - start - 10);
            // Includes are relative to the including file, then to kernels/.
            std::string candidate = directory + name;
            expandInto(findSource(candidate, extra) ? candidate : name, extra, included, out);
            continue;
        }
        out += line;
        out += '\n';
    }
}

std::string expandKernelSource(const std::string& path, const std::vector<EmbeddedSource>& extra) {
    std::set<std::string> included;
    std::string out;
    expandInto(path, extra, included, out);
    return out;
}

} // namespace ppmcl
