// The scene's buffers on a device, in the order every tracing kernel takes them first: the
// list is SCENE_BUFFERS (kernels/shared/pass_parameters.h), which the kernels expand too.
#pragma once
#include <CL/opencl.hpp>

#include "kernels/shared/pass_parameters.h"

namespace ppmcl {

#define SCENE_BUFFER_MEMBER(type, name) cl::Buffer name;
struct SceneBuffers {
    SCENE_BUFFERS(SCENE_BUFFER_MEMBER)
};
#undef SCENE_BUFFER_MEMBER

// setKernelArguments (device/kernel_launch.h) takes a SceneBuffers as its consecutive arguments.
inline void setKernelArgument(cl::Kernel& kernel, cl_uint& index, const SceneBuffers& scene) {
#define SCENE_BUFFER_ARGUMENT(type, name) kernel.setArg(index++, scene.name);
    SCENE_BUFFERS(SCENE_BUFFER_ARGUMENT)
#undef SCENE_BUFFER_ARGUMENT
}

} // namespace ppmcl
