// ppmcl: progressive photon mapping on OpenCL.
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
