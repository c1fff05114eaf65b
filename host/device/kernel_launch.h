// Setting a kernel's arguments in one call and launching it over n work-items.
#pragma once
#include <CL/opencl.hpp>

namespace ppmcl {

template <typename... Args>
void setKernelArguments(cl::Kernel& kernel, const Args&... args) {
    cl_uint index = 0;
    (kernel.setArg(index++, args), ...);
}

// The work-group size is left to the driver; n = 0 launches nothing (OpenCL refuses it).
inline void enqueueKernel(cl::CommandQueue& queue, cl::Kernel& kernel, size_t n) {
    if (n > 0) queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(n), cl::NullRange);
}

} // namespace ppmcl
