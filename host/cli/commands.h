// One file per command; main.cpp wires them to CLI11. Each returns the process exit code or
// throws one of the errors of util/errors.h, which reportFailure turns into the exit code.
#pragma once
#include <CLI/CLI.hpp>

#include <functional>

#include "util/errors.h"

namespace ppmcl {

// The one place where a failure becomes a message on stderr and an exit code (README.md):
// ppmcl::Error its own code, cl::Error ExitOpenCl, anything else ExitInternal, said so.
// Call it inside a catch block: it rethrows the exception in flight to tell which it is.
int reportFailure();

// After this, SIGINT and SIGTERM only ask the command to stop (stopSignal() turns non-zero):
// it ends its current batch, writes what it has and returns ExitInterrupted. A second signal
// ends the process at once, which the atomic output files survive.
void installStopHandler();
int stopSignal();

// Runs `body`; a failure ends the progress line on a terminal, then is reported as reportFailure does.
int withOpenCl(const std::function<int()>& body);

// Refuses an empty value ("--device ''") at parse time, naming the flag and `expected`.
CLI::Validator nonEmpty(const std::string& expected);
// --device, as every command that opens one takes it.
// several: the command (render) takes a list of devices or "all" (resolveDeviceList).
void addDeviceOption(CLI::App* command, std::string& device, bool several = false);

// Wraps what reading or checking a file the user named throws (std::runtime_error or an
// OutputError naming the file) as a UsageError: bad input, exit 2, rather than an internal
// error or a failed write.
template <typename Function> auto asUsageError(const std::string& context, Function&& function) {
    try {
        return function();
    } catch (const OutputError& e) {
        throw UsageError(context.empty() ? e.what() : context + ": " + e.what());
    } catch (const Error&) {
        throw;
    } catch (const std::runtime_error& e) {
        throw UsageError(context.empty() ? e.what() : context + ": " + e.what());
    }
}

// Registers the subcommand; `run` is set to the command's action when it is chosen.
void addRenderCommand(CLI::App& app, std::function<int()>& run);
void addDevicesCommand(CLI::App& app, std::function<int()>& run);
void addInfoCommand(CLI::App& app, std::function<int()>& run);
void addCompareCommand(CLI::App& app, std::function<int()>& run);
void addBenchCommand(CLI::App& app, std::function<int()>& run);
void addTuneCommand(CLI::App& app, std::function<int()>& run);
void addConvertCommand(CLI::App& app, std::function<int()>& run);
void addMergeCommand(CLI::App& app, std::function<int()>& run);

} // namespace ppmcl
