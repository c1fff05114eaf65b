// One file per command; main.cpp wires them to CLI11. Each returns the process exit code:
// 0 done, 2 bad scene or flags, 3 OpenCL failure.
#pragma once
#include <CLI/CLI.hpp>

#include <functional>

namespace ppmcl {

enum ExitCode { ExitOk = 0, ExitBadInput = 2, ExitOpenCl = 3 };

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
