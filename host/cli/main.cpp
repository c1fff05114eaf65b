// ppmcl: progressive photon mapping on OpenCL.
#include <iostream>
#include <string>

#include "cli/commands.h"

int main(int argc, char** argv) {
    CLI::App app{"ppmcl: progressive photon mapping (Hachisuka et al. 2008) on any OpenCL device"};
    app.require_subcommand(1);
    std::function<int()> run;
    ppmcl::addRenderCommand(app, run);
    ppmcl::addDevicesCommand(app, run);
    ppmcl::addInfoCommand(app, run);
    ppmcl::addCompareCommand(app, run);
    ppmcl::addBenchCommand(app, run);
    ppmcl::addTuneCommand(app, run);
    ppmcl::addConvertCommand(app, run);
    ppmcl::addMergeCommand(app, run);
    // CLI11 reads "--no-skip=" as the bare flag (all): an empty value must be refused instead.
    for (int i = 1; i < argc; ++i)
        if (std::string(argv[i]) == "--no-skip=") {
            std::cerr << "ppmcl: --no-skip=: expected all or a skip's name, got an empty value\n";
            return ppmcl::ExitBadInput;
        }
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return ppmcl::ExitBadInput;
    } catch (...) {
        return ppmcl::reportFailure();
    }
    try {
        return run();
    } catch (...) {
        return ppmcl::reportFailure();
    }
}
