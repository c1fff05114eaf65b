// `ppmcl tune`: photons/s against batch size and work-group size on one device. Every
// configuration renders the same photons from a fresh eye pass, so the radii shrink alike,
// and is repeated; the median decides. The best is stored for `render`.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <set>
#include <sstream>

#include "cli/commands.h"
#include "cli/render_flags.h"
#include "cli/units.h"
#include "device/tuning_cache.h"
#include "render/renderer.h"
#include "scene/scene_loader.h"
#include "util/atomic_file.h"

namespace ppmcl {
namespace {

struct TuneOptions {
    std::string scenePath, device, budget = "60s", batches = "64k,256k,1M,4M", workGroups = "0,16,64,256", photons;
    int repeat = 3;
    bool approximate = false;
};

std::vector<uint64_t> counts(const char* listFlag, const char* settingFlag, const std::string& list) {
    std::vector<uint64_t> values;
    for (const SettingValue& v : parseSettingList(listFlag, settingFlag, list)) values.push_back(v.count);
    return values;
}

int runTune(const TuneOptions& o) {
    Scene scene = loadScene(o.scenePath, {o.approximate, &std::cerr});
    // Each value is checked against the range render takes, so what tune stores render can use.
    std::vector<uint64_t> batches = counts("batches", "batch", o.batches);
    std::vector<uint64_t> groups = counts("work-groups", "work-group", o.workGroups);
    auto b = parseDuration(o.budget);
    if (!b || *b <= 0) throw UsageError("--budget: expected a duration > 0 such as 60s, got \"" + o.budget + "\"");
    double budget = *b;
    uint64_t photons = o.photons.empty() ? std::max<uint64_t>(4'000'000, 2 * *std::max_element(batches.begin(), batches.end()))
                                         : parseSettingText(*findSettingByFlag("photons"), o.photons).count;
    if (o.repeat < 1) throw UsageError("--repeat: expected an integer >= 1, got " + std::to_string(o.repeat));
    auto start = std::chrono::steady_clock::now();
    auto spent = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    installStopHandler();
    int status = withOpenCl([&]() -> int {
        OpenClContext opencl(o.device);
        std::printf("# %s on %s: %s photons per run, median of %d runs, budget %.0f s\n", o.scenePath.c_str(),
                    opencl.description().name.c_str(), formatCount(photons).c_str(), o.repeat, budget);
        std::printf("%10s %11s %14s %14s\n", "batch", "work-group", "photons/s", "spread");
        std::fflush(stdout);
        Tuning best;
        bool outOfTime = false;
        std::set<uint64_t> unsafeGroups;
        for (uint64_t batch : batches) {
            for (uint64_t group : groups) {
                if (unsafeGroups.count(group)) continue;
                std::vector<double> rates;
                // Run 0 warms up (the driver compiles kernels at first launch); then `repeat` runs.
                // A signal ends the run at its next batch; that run is not measured.
                for (int r = 0; r <= o.repeat && !outOfTime && !stopSignal(); ++r) {
                    RenderSettings settings = scene.render;
                    settings.photons = photons;
                    settings.batch = batch;
                    settings.workGroupSize = int(group);
                    Renderer renderer(scene, settings, opencl);
                    try {
                        renderer.begin();
                    } catch (const UnsupportedSettingError& e) {
                        // Unsafe on this device for this scene: never measured, so never stored.
                        std::printf("# work-group %s skipped: %s\n", std::to_string(group).c_str(), e.what());
                        unsafeGroups.insert(group);
                        break;
                    }
                    while (!renderer.finished() && !stopSignal()) renderer.step(batch);
                    if (stopSignal()) break;
                    if (r > 0) {
                        rates.push_back(renderer.stats().photonsPerSecond());
                        std::fprintf(stderr, "tune: batch %s, work-group %s, run %d/%d: %.0f photons/s\n",
                                     formatCount(double(batch)).c_str(), group ? std::to_string(group).c_str() : "driver", r,
                                     o.repeat, rates.back());
                    }
                    outOfTime = spent() > budget;
                }
                if (rates.empty()) continue;
                std::sort(rates.begin(), rates.end());
                double median = rates[rates.size() / 2];
                std::printf("%10s %11s %14.0f %13.1f%%\n", formatCount(double(batch)).c_str(),
                            group ? std::to_string(group).c_str() : "driver", median,
                            100.0 * (rates.back() - rates.front()) / median);
                std::fflush(stdout);
                if (median > best.photonsPerSecond) best = {batch, int(group), median, o.scenePath};
            }
        }
        std::string found = best.batch == 0 ? std::string() : "batch " + formatCount(double(best.batch)) + ", work-group " +
                                                                  (best.workGroupSize ? std::to_string(best.workGroupSize) : "driver") +
                                                                  ", " + std::to_string(std::llround(best.photonsPerSecond)) + " photons/s";
        if (stopSignal()) {
            // Not stored: the configurations not measured might have been faster.
            std::printf("# stopped by signal %d: configurations after the last row were not measured; nothing stored in %s%s\n",
                        stopSignal(), tuningCachePath().c_str(), found.empty() ? "" : ("; the best measured: " + found).c_str());
            return ExitInterrupted;
        }
        if (outOfTime) std::printf("# the budget ran out; configurations after the last row were not measured\n");
        if (best.batch == 0) {
            std::cerr << "ppmcl: the budget allowed no measurement; give a larger --budget\n";
            return ExitBadInput;
        }
        try {
            saveTuning(opencl.description().name, best);
        } catch (const OutputError& e) {
            std::printf("best: %s; not stored\n", found.c_str());
            std::fflush(stdout);
            std::cerr << "ppmcl: " << e.what() << "\n";
            return ExitCannotWrite;
        }
        std::printf("best: %s; stored in %s\n", found.c_str(), tuningCachePath().c_str());
        return ExitOk;
    });
    return status;
}

} // namespace

void addTuneCommand(CLI::App& app, std::function<int()>& run) {
    auto options = std::make_shared<TuneOptions>();
    CLI::App* sub = app.add_subcommand("tune", "Find the fastest batch and work-group size for a device");
    sub->add_option("scene", options->scenePath, "scene file (JSON, or Mitsuba 3 XML)")->required();
    addDeviceOption(sub, options->device);
    sub->add_flag("--approximate", options->approximate,
                  "Mitsuba XML scenes: render what ppmcl cannot by the nearest thing it can, listing each substitution on stderr");
    sub->add_option("--budget", options->budget, "stop measuring after this long (default 60s)")
        ->check(nonEmpty("a duration > 0 such as 60s"));
    sub->add_option("--batches", options->batches, "batch sizes to try (default 64k,256k,1M,4M)")
        ->check(nonEmpty("batch sizes such as 64k,1M"));
    sub->add_option("--work-groups", options->workGroups, "work-group sizes to try, 0 = the driver's (default 0,16,64,256)")
        ->check(nonEmpty("work-group sizes such as 0,64"));
    sub->add_option("--photons", options->photons, "photons per run (default max(4M, 2 x largest batch))")
        ->check(nonEmpty("a photon count such as 4M"));
    sub->add_option("--repeat", options->repeat, "measured runs per configuration, after one warm-up (default 3)")
        ->check(nonEmpty("an integer >= 1"));
    sub->callback([options, &run] { run = [options] { return runTune(*options); }; });
}

} // namespace ppmcl
