// Runs the ppmcl binary as a user does, for tests of its exit codes and messages.
#pragma once
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace ppmcl::testing {

struct CliResult {
    int exitCode; // -1 if ppmcl died of a signal (a crash)
    std::string output; // stdout and stderr
};

// `environment` is what env(1) takes before the command ("-u NAME" first, then NAME=VALUE ...); ppmcl gets
// its own cache directory (no tuning from the user's) unless the environment names one.
inline CliResult runPpmcl(const std::string& arguments, const std::string& environment = "") {
    std::string isolated = environment.find("XDG_CACHE_HOME") == std::string::npos
                               ? "XDG_CACHE_HOME=" + ::testing::TempDir() + "/ppmcl-errors-cache "
                               : "";
    std::string command = "env " + environment + " " + isolated + std::string(PPMCL_BINARY) + " " + arguments + " 2>&1";
    FILE* pipe = popen(command.c_str(), "r");
    std::string output;
    std::array<char, 4096> buffer;
    while (size_t n = fread(buffer.data(), 1, buffer.size(), pipe)) output.append(buffer.data(), n);
    int status = pclose(pipe);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

// A file of this test's own (tests run in parallel processes), written whole then renamed.
inline std::string writeTestFile(const std::string& name, const std::string& content) {
    std::filesystem::path directory = std::filesystem::path(::testing::TempDir()) / "ppmcl-errors";
    std::filesystem::create_directories(directory);
    std::filesystem::path path = directory / name;
    std::filesystem::path temporary = path.string() + ".writing-" + std::to_string(getpid());
    std::ofstream(temporary) << content;
    std::filesystem::rename(temporary, path);
    return path.string();
}

} // namespace ppmcl::testing
