#include "cli/commands.h"

#include <iostream>

#include "device/opencl_context.h"

namespace ppmcl {

int withOpenCl(const std::function<int()>& body) {
    try {
        return body();
    } catch (const UnsupportedSettingError& e) {
        std::cerr << "\nppmcl: " << e.what() << "\n";
        return ExitBadInput;
    } catch (const OpenClError& e) {
        std::cerr << "\nppmcl: " << e.what() << "\n";
    } catch (const cl::Error& e) {
        std::cerr << "\nppmcl: OpenCL call failed: " << describeClError(e) << "\n";
    }
    return ExitOpenCl;
}

} // namespace ppmcl
