#include "cli/commands.h"

#include <signal.h>

#include <atomic>
#include <iostream>

#include "device/opencl_context.h"

namespace ppmcl {

namespace {
std::atomic<int> requestedStop{0};
extern "C" void requestStop(int signal) {
    requestedStop = signal;
    struct sigaction defaults {}; // a second SIGINT or SIGTERM, of either kind, ends the process
    defaults.sa_handler = SIG_DFL;
    sigaction(SIGINT, &defaults, nullptr);
    sigaction(SIGTERM, &defaults, nullptr);
}
} // namespace

void installStopHandler() {
    struct sigaction action {};
    action.sa_handler = requestStop;
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
}

int stopSignal() { return requestedStop; }

int withOpenCl(const std::function<int()>& body) {
    try {
        return body();
    } catch (const OpenClError& e) {
        std::cerr << "\nppmcl: " << e.what() << "\n";
    } catch (const cl::Error& e) {
        std::cerr << "\nppmcl: OpenCL call failed: " << describeClError(e) << "\n";
    }
    return ExitOpenCl;
}

} // namespace ppmcl
