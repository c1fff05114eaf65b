// Files for tests: a fresh directory per test process, and a file's bytes.
#pragma once
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace ppmcl::testing {

// Empty, and named by `name` and this process, so tests running at once do not meet.
inline std::filesystem::path freshDirectory(const std::string& name) {
    std::filesystem::path directory = std::filesystem::path(::testing::TempDir()) / ("ppmcl-" + name + "-" + std::to_string(getpid()));
    std::filesystem::remove_all(directory);
    std::filesystem::create_directories(directory);
    return directory;
}

inline std::string contents(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

} // namespace ppmcl::testing
