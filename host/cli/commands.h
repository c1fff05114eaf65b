// One file per command; main.cpp wires them to CLI11. Each returns the process exit code:
// 0 done, 1 an output could not be written, 2 bad scene or flags, 3 OpenCL failure, 130
// stopped by a signal.
#pragma once
#include <CLI/CLI.hpp>

#include <functional>

namespace ppmcl {

enum ExitCode { ExitOk = 0, ExitCannotWrite = 1, ExitBadInput = 2, ExitOpenCl = 3, ExitInterrupted = 130 };

// After this, SIGINT and SIGTERM only ask the command to stop (stopSignal() turns non-zero):
// it ends its current batch, writes what it has and returns ExitInterrupted. A second signal
// ends the process at once, which the atomic output files survive.
void installStopHandler();
int stopSignal();

// Runs `body`; an OpenCL failure prints its message (naming the call) and gives ExitOpenCl.
int withOpenCl(const std::function<int()>& body);

// Registers the subcommand; `run` is set to the command's action when it is chosen.
void addRenderCommand(CLI::App& app, std::function<int()>& run);
void addDevicesCommand(CLI::App& app, std::function<int()>& run);
void addInfoCommand(CLI::App& app, std::function<int()>& run);
void addCompareCommand(CLI::App& app, std::function<int()>& run);
void addBenchCommand(CLI::App& app, std::function<int()>& run);
void addTuneCommand(CLI::App& app, std::function<int()>& run);

} // namespace ppmcl
