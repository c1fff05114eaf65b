// Drawing a figure with gnuplot, whose output ppmcl writes itself (util/atomic_file.h), so
// a plot is checked and replaced whole like every other output.
#pragma once
#include <string>

namespace ppmcl {

// Runs gnuplot on `script` (which must send the figure to stdout: no `set output`, data in
// datablocks) and returns what it printed; nothing touches the disk. Throws
// std::runtime_error naming `what` if gnuplot cannot run or fails.
std::string drawWithGnuplot(const std::string& script, const std::string& what);

} // namespace ppmcl
