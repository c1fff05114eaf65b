#include "cli/commands.h"

#include <unistd.h>

#include <signal.h>

#include <atomic>
#include <iostream>
#include <new>

#include "device/opencl_context.h"

namespace ppmcl {

int reportFailure() {
    try {
        throw;
    } catch (const Error& e) {
        std::cerr << "ppmcl: " << e.what() << "\n";
        return e.exitCode();
    } catch (const cl::Error& e) {
        std::cerr << "ppmcl: OpenCL call failed: " << describeClError(e) << "\n";
        return ExitOpenCl;
    } catch (const std::bad_alloc&) {
        std::cerr << "ppmcl: internal error: out of host memory\n";
        return ExitInternal;
    } catch (const std::exception& e) {
        std::cerr << "ppmcl: internal error (a bug of ppmcl; please report it): " << e.what() << "\n";
        return ExitInternal;
    } catch (...) {
        std::cerr << "ppmcl: internal error (a bug of ppmcl; please report it): an unknown exception\n";
        return ExitInternal;
    }
}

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
    } catch (...) {
        if (isatty(STDERR_FILENO)) std::cerr << "\n"; // a progress line may stand unfinished there
        return reportFailure();
    }
}

CLI::Validator nonEmpty(const std::string& expected) {
    return CLI::Validator(
        [expected](std::string& value) { return value.empty() ? "expected " + expected + ", got \"\"" : std::string(); },
        "", "non-empty");
}

void addDeviceOption(CLI::App* command, std::string& device, bool several) {
    if (several)
        command->add_option("--device", device, "OpenCL device(s): an index from `ppmcl devices` or part of a name; "
                                                "several as 0,2 or all, which share every batch")
            ->check(nonEmpty("an index from `ppmcl devices`, part of a device name, a list such as 0,2, or all"));
    else
        command->add_option("--device", device, "OpenCL device: index from `ppmcl devices`, or part of its name")
            ->check(nonEmpty("an index from `ppmcl devices` or part of a device name"));
}

} // namespace ppmcl
