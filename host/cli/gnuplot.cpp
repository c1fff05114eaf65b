#include "cli/gnuplot.h"

#include <spawn.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "util/atomic_file.h"

extern char** environ;

namespace ppmcl {

std::string drawWithGnuplot(const std::string& script, const std::string& what) {
    // Anonymous in-memory files, not pipes: gnuplot reads all its input before it writes
    // the figure, and nothing is left behind however ppmcl ends.
    int input = memfd_create("ppmcl-plot-script", MFD_CLOEXEC), output = memfd_create("ppmcl-plot", MFD_CLOEXEC);
    auto closeBoth = [&] {
        if (input >= 0) close(input);
        if (output >= 0) close(output);
    };
    if (input < 0 || output < 0) {
        int error = errno;
        closeBoth();
        throw std::runtime_error(what + ": cannot run gnuplot: " + std::strerror(error));
    }
    std::string figure;
    try {
        writeAll(input, script.data(), script.size(), what + " (gnuplot's script)");
        lseek(input, 0, SEEK_SET);
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_adddup2(&actions, input, STDIN_FILENO);
        posix_spawn_file_actions_adddup2(&actions, output, STDOUT_FILENO);
        char* argv[] = {const_cast<char*>("gnuplot"), nullptr};
        pid_t child = 0;
        int spawned = posix_spawnp(&child, "gnuplot", &actions, nullptr, argv, environ);
        posix_spawn_file_actions_destroy(&actions);
        if (spawned != 0) throw std::runtime_error(what + ": cannot run gnuplot: " + std::strerror(spawned));
        int status = 0;
        while (waitpid(child, &status, 0) < 0 && errno == EINTR) {
        }
        if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) throw std::runtime_error(what + ": gnuplot failed to draw the plot");
        off_t size = lseek(output, 0, SEEK_END);
        figure.resize(size_t(std::max<off_t>(size, 0)));
        if (size <= 0 || pread(output, figure.data(), figure.size(), 0) != ssize_t(figure.size()))
            throw std::runtime_error(what + ": gnuplot drew nothing");
    } catch (...) {
        closeBoth();
        throw;
    }
    closeBoth();
    return figure;
}

} // namespace ppmcl
