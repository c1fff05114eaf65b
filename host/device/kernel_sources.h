// The kernel sources embedded at build time (cmake/embed_kernels.cmake), and the tiny
// preprocessor that inlines their #include "..." lines so OpenCL gets one self-contained text.
#pragma once
#include <string>
#include <vector>

namespace ppmcl {

struct EmbeddedSource {
    const char* path; // relative to kernels/, e.g. "shared/types.h"
    const char* text;
};

const std::vector<EmbeddedSource>& embeddedKernelSources();

// The text of kernels/<path> with its project #includes expanded (each file once).
// Extra sources (tests' kernels) may be passed and are searched first.
std::string expandKernelSource(const std::string& path,
                               const std::vector<EmbeddedSource>& extra = {});

} // namespace ppmcl
