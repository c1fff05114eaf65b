// The ppmcl binary run as a user runs it, for tests: to the end, or started and watched line
// by line so a test can act on an event (a progress line) instead of sleeping.
#pragma once
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <string>

namespace ppmcl::testing {

// ppmcl's cache directory (tuning, programs) for every test that runs the binary.
inline std::string testCacheDirectory() { return ::testing::TempDir() + "/ppmcl-test-cache"; }

struct Finished {
    int exitCode; // -1 if ended by a signal
    std::string output; // stdout and stderr
};

// One ppmcl process, its stdout and stderr in one pipe. `environment` is what env(1) takes
// before the command ("-u NAME" first, then NAME=VALUE ...); unless it names them, the cache
// directory is the tests' own (no tuning from the user's) and PoCL's kernel cache is kept
// under the test's temporary directory.
class PpmclProcess {
public:
    // launcher: what starts ppmcl, such as "mpirun -n 2" (empty: ppmcl itself).
    PpmclProcess(const std::string& arguments, const std::string& environment = "", const std::string& launcher = "") {
        std::string defaults;
        if (environment.find("XDG_CACHE_HOME") == std::string::npos)
            defaults += "XDG_CACHE_HOME=" + testCacheDirectory() + " ";
        if (!std::getenv("POCL_CACHE_DIR") && environment.find("POCL_CACHE_DIR") == std::string::npos)
            defaults += "POCL_CACHE_DIR=" + ::testing::TempDir() + "/ppmcl-pocl-cache ";
        // The caller's "-u NAME" must come before any assignment, so the defaults follow it.
        std::string command = "exec env " + environment + " " + defaults + launcher + " " + PPMCL_BINARY + " " + arguments;
        int channel[2];
        if (pipe(channel) != 0) return;
        pid_ = fork();
        if (pid_ == 0) {
            dup2(channel[1], STDOUT_FILENO);
            dup2(channel[1], STDERR_FILENO);
            close(channel[0]);
            close(channel[1]);
            execl("/bin/sh", "sh", "-c", command.c_str(), (char*)nullptr);
            _exit(127);
        }
        close(channel[1]);
        output_ = channel[0];
    }
    ~PpmclProcess() {
        if (pid_ > 0 && !reaped_) {
            kill(pid_, SIGKILL);
            waitpid(pid_, nullptr, 0);
        }
        if (output_ >= 0) close(output_);
    }
    PpmclProcess(const PpmclProcess&) = delete;
    PpmclProcess& operator=(const PpmclProcess&) = delete;

    // Reads until a line containing `text` has arrived; false if the output ended first.
    bool waitForLine(const std::string& text) {
        for (;;) {
            for (size_t end; (end = output.find('\n', scanned_)) != std::string::npos; scanned_ = end + 1)
                if (output.substr(scanned_, end - scanned_).find(text) != std::string::npos) {
                    scanned_ = end + 1;
                    return true;
                }
            if (!readMore()) return false;
        }
    }
    void signal(int number) { kill(pid_, number); }
    pid_t pid() const { return pid_; }
    // Reads the rest of the output and waits for the process to end.
    Finished finish() {
        while (readMore()) {
        }
        int status = 0;
        waitpid(pid_, &status, 0);
        reaped_ = true;
        return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
    }

    std::string output; // everything read so far

private:
    bool readMore() {
        char buffer[4096];
        ssize_t n;
        while ((n = read(output_, buffer, sizeof buffer)) < 0 && errno == EINTR) {
        }
        if (n <= 0) return false;
        output.append(buffer, size_t(n));
        return true;
    }

    pid_t pid_ = -1;
    int output_ = -1;
    size_t scanned_ = 0;
    bool reaped_ = false;
};

inline Finished runPpmcl(const std::string& arguments, const std::string& environment = "") {
    return PpmclProcess(arguments, environment).finish();
}

} // namespace ppmcl::testing
