// Setting a kernel's arguments in one call and launching it over n work-items.
#pragma once
#include <CL/opencl.hpp>

namespace ppmcl {

// One argument: a buffer, a scalar or a parameter struct (by value). A group of buffers (such
// as SceneBuffers, render/scene_buffers.h) overloads this to set its consecutive arguments.
template <typename T>
void setKernelArgument(cl::Kernel& kernel, cl_uint& index, const T& value) {
    kernel.setArg(index++, value);
}

template <typename... Args>
void setKernelArguments(cl::Kernel& kernel, const Args&... args) {
    cl_uint index = 0;
    (setKernelArgument(kernel, index, args), ...);
}

// n work-items, rounded up to whole work-groups (kernels ignore ids >= their count);
// workGroupSize 0 leaves the size to the driver; n = 0 launches nothing (OpenCL refuses it).
inline void enqueueKernel(cl::CommandQueue& queue, cl::Kernel& kernel, size_t n, size_t workGroupSize = 0) {
    if (n == 0) return;
    if (workGroupSize == 0) {
        queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(n), cl::NullRange);
        return;
    }
    size_t global = (n + workGroupSize - 1) / workGroupSize * workGroupSize;
    queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(global), cl::NDRange(workGroupSize));
}

// A kernel with the work-group size it was checked to run safely at (0: the driver's
// choice, where every size the driver may choose is safe; see OpenClContext::workGroupLimit).
struct SizedKernel {
    cl::Kernel kernel;
    size_t workGroupSize = 0;
};

inline void enqueueKernel(cl::CommandQueue& queue, SizedKernel& sized, size_t n) {
    enqueueKernel(queue, sized.kernel, n, sized.workGroupSize);
}

} // namespace ppmcl
