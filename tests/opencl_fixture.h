// One OpenCL context for a test binary, and the tests' own kernels (tests/kernels/).
#pragma once
#include <cstring>
#include <fstream>
#include <sstream>

#include "device/kernel_launch.h"
#include "device/kernel_options.h"
#include "device/opencl_context.h"
#include "kernels/shared/types.h"

namespace ppmcl::testing {

inline OpenClContext& context() {
    static OpenClContext opencl;
    return opencl;
}

// Batch sums are doubles where the device allows (ACCUMULATE_DOUBLE), as in the renderer.
inline bool doubleSums() { return context().description().fp64 && context().description().int64Atomics; }

// The two forms of a HitPoint update (kernels/hitpoint_update.h): an atomic per field, as on
// GPUs, or the fields under the statistics' lock word, as on PoCL's x86 CPU device. Each
// update test runs both where the renderer could run both; the locked form is skipped on
// devices the renderer never gives it (where it could hang).
enum class UpdateForm { Exchange, Locked };
inline bool formRunsHere(UpdateForm form) { return form == UpdateForm::Exchange || takesUpdateLocks(context().description()); }
inline std::string updateFormOptions(UpdateForm form) { return form == UpdateForm::Locked ? " -D UPDATE_LOCKED" : ""; }
inline std::string updateFormName(UpdateForm form) { return form == UpdateForm::Locked ? "Locked" : "Exchange"; }

// Statistics for the per-photon rule: R^2(k) = radius2 x the schedule's table, so 1 leaves a
// table made for the R0 under test as it is.
inline HitPointState perPhotonState(float initialRadius2 = 1.0f) {
    HitPointState state{};
    state.radius2 = initialRadius2;
    return state;
}

inline double batchSum(const HitPointState& state, int channel) {
    if (!doubleSums()) {
        float value;
        std::memcpy(&value, reinterpret_cast<const char*>(state.batchFluxBits) + channel * sizeof value, sizeof value);
        return value;
    }
    double value;
    std::memcpy(&value, &state.batchFluxBits[channel], sizeof value);
    return value;
}

inline cl::Program buildUnitTestProgram(std::string options, bool allowDoubleSums = true) {
    if (allowDoubleSums && doubleSums()) options += " -D ACCUMULATE_DOUBLE";
    auto readTestKernel = [](const char* name) {
        std::ifstream in(std::string(PPMCL_SOURCE_DIR) + "/tests/kernels/" + name);
        std::stringstream s;
        s << in.rdbuf();
        return s.str();
    };
    static std::string text = readTestKernel("unit_tests.cl"), fields = readTestKernel("struct_fields.h");
    return context().buildProgram("unit_tests.cl", options,
                                  {{"unit_tests.cl", text.c_str()}, {"struct_fields.h", fields.c_str()}});
}

template <typename T>
cl::Buffer buffer(const std::vector<T>& data, cl_mem_flags flags = CL_MEM_READ_WRITE) {
    return cl::Buffer(context().context(), flags | CL_MEM_COPY_HOST_PTR, std::max<size_t>(1, data.size()) * sizeof(T),
                      const_cast<T*>(data.data()));
}

template <typename T>
std::vector<T> read(const cl::Buffer& b, size_t n) {
    std::vector<T> out(n);
    if (n) context().queue().enqueueReadBuffer(b, CL_TRUE, 0, n * sizeof(T), out.data());
    return out;
}

template <typename... Args>
void run(cl::Kernel& kernel, size_t n, const Args&... args) {
    setKernelArguments(kernel, args...);
    enqueueKernel(context().queue(), kernel, n);
    context().queue().finish();
}

} // namespace ppmcl::testing
