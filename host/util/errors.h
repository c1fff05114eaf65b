// The kinds of failure a user can meet, each with its exit code (README.md, "Exit
// codes"). Throw the one that says whose fault it is; main.cpp turns it into the message and
// the code, and anything else into exit 1 "internal error".
#pragma once
#include <stdexcept>
#include <string>

namespace ppmcl {

enum ExitCode { ExitOk = 0, ExitInternal = 1, ExitBadInput = 2, ExitOpenCl = 3, ExitCannotWrite = 4, ExitInterrupted = 130 };

class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
    virtual int exitCode() const = 0;
};

// A flag, an environment variable or an input file other than the scene: names the flag or
// the file, what was given and what was expected.
class UsageError : public Error {
public:
    using Error::Error;
    int exitCode() const override { return ExitBadInput; }
};

// A scene file: "FILE: FIELD: expected ..., got ...".
class SceneError : public Error {
public:
    using Error::Error;
    int exitCode() const override { return ExitBadInput; }
};

// The OpenCL platform, device, program or a buffer: names the call or the device.
class DeviceError : public Error {
public:
    using Error::Error;
    int exitCode() const override { return ExitOpenCl; }
};

// An output that could not be written once the work was done (a full disk, an I/O error):
// names the path and the system's reason. Checked before the work, the same failure is a
// UsageError (asUsageError converts it).
class OutputError : public Error {
public:
    using Error::Error;
    int exitCode() const override { return ExitCannotWrite; }
};

} // namespace ppmcl
