// `ppmcl render`: renders a scene progressively and writes the images and figures.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/render_flags.h"
#include "cli/units.h"
#include "device/tuning_cache.h"
#include "render/renderer.h"
#include "scene/scene_loader.h"
#include "util/atomic_file.h"

namespace ppmcl {

void RenderFlags::add(CLI::App* command) {
    command->add_option("--photons", photons, "photons to emit, e.g. 10M (k/M/G suffixes)");
    command->add_option("--time", time, "stop after this long, e.g. 30s, 2m");
    command->add_option("--batch", batch, "photons per batch, e.g. 1M");
    command->add_option("--alpha", alpha, "radius reduction alpha, in (0, 1)");
    command->add_option("--radius", radius, "initial radius R0 (scene units), > 0");
    command->add_option("--seed", seed, "random seed (integer)");
    command->add_option("--max-depth", maxDepth, "path depth limit, 1..32");
    command->add_option("--update", update, "photon (compare-exchange per photon) or batch (shrink per batch)");
    command->add_option("--counting", counting, "alpha (N += alpha M) or unit (N += 1 per photon)");
    command->add_option("--direct", direct, "photons (pure photon mapping) or rays (shadow rays at HitPoints)");
    command->add_option("--work-group", workGroup, "OpenCL work-group size (0: the driver's choice)");
    command->add_flag("--no-deposits", noDeposits, "trace photons without updating HitPoints (throughput runs)");
    command->add_flag("--float-sums", floatSums,
                      "sum photons in float as devices without fp64 or 64-bit atomics do (to test that fallback)");
    command->add_flag("--no-skip{all}", noSkip,
                      "do the work skipping saves: all, or =refit, =photon-pass, =zero-weight, =program-cache, =guiding, "
                      "=caustic-guiding, =facing-away");
    command->add_option("--caustic-boost", causticBoost,
                        "caustic guiding: photons per steradian toward mirrors and glass over elsewhere, >= 1 (1: none)");
}

[[noreturn]] static void fail(const std::string& flag, const std::string& value, const std::string& expected) {
    throw SceneError("--" + flag + ": expected " + expected + ", got \"" + value + "\"");
}

void RenderFlags::apply(RenderSettings& s) const {
    auto positiveNumber = [&](const std::string& flag, const std::string& value) {
        try {
            size_t used;
            double x = std::stod(value, &used);
            if (used == value.size() && std::isfinite(x)) return x;
        } catch (...) {
        }
        fail(flag, value, "a number");
    };
    if (!photons.empty()) {
        auto n = parseCount(photons);
        if (!n || *n == 0) fail("photons", photons, "a positive count such as 10M");
        s.photons = *n;
    }
    if (!batch.empty()) {
        auto n = parseCount(batch);
        if (!n || *n == 0 || *n > (uint64_t(1) << 28)) fail("batch", batch, "a count in [1, 268M]");
        s.batch = *n;
    }
    if (!time.empty()) {
        auto t = parseDuration(time);
        if (!t || *t <= 0) fail("time", time, "a duration > 0 such as 30s or 2m");
        s.timeLimitSeconds = *t;
    }
    if (!alpha.empty()) {
        double a = positiveNumber("alpha", alpha);
        if (!(a > 0 && a < 1)) fail("alpha", alpha, "a number in (0, 1)");
        s.alpha = a;
    }
    if (!radius.empty()) {
        double r = positiveNumber("radius", radius);
        if (!(r > 0)) fail("radius", radius, "a number > 0");
        s.initialRadius = r;
    }
    if (!seed.empty()) {
        auto n = parseCount(seed);
        if (!n) fail("seed", seed, "a non-negative integer");
        s.seed = *n;
    }
    if (!maxDepth.empty()) {
        auto n = parseCount(maxDepth);
        if (!n || *n < 1 || *n > 32) fail("max-depth", maxDepth, "an integer in [1, 32]");
        s.maxDepth = int(*n);
    }
    if (!workGroup.empty()) {
        auto n = parseCount(workGroup);
        if (!n || *n > 4096) fail("work-group", workGroup, "an integer in [0, 4096]");
        s.workGroupSize = int(*n);
    }
    if (noDeposits) s.deposits = false;
    if (floatSums) s.doubleSums = false;
    for (const std::string& item : noSkip) {
        Skips& k = s.skips;
        if (item == "all") k = Skips::none();
        else if (item == "guiding") k.guiding = false;
        else if (item == "caustic-guiding") k.causticGuiding = false;
        else if (item == "facing-away") k.facingAway = false;
        else if (item == "refit") k.refit = false;
        else if (item == "photon-pass") k.photonPass = false;
        else if (item == "zero-weight") k.zeroWeight = false;
        else if (item == "program-cache") k.programCache = false;
        else fail("no-skip", item, "all, refit, photon-pass, zero-weight, program-cache, guiding, caustic-guiding or facing-away");
    }
    if (!causticBoost.empty()) {
        double boost = positiveNumber("caustic-boost", causticBoost);
        if (!(boost >= 1 && boost <= 1e6)) fail("caustic-boost", causticBoost, "a number in [1, 1e6]");
        s.causticBoost = boost;
    }
    if (!update.empty()) {
        if (update != "photon" && update != "batch") fail("update", update, "photon or batch");
        s.update = update == "photon" ? UpdateRule::PerPhoton : UpdateRule::Batch;
    }
    if (!counting.empty()) {
        if (counting != "alpha" && counting != "unit") fail("counting", counting, "alpha or unit");
        s.counting = counting == "alpha" ? CountingRule::Alpha : CountingRule::Unit;
    }
    if (!direct.empty()) {
        if (direct != "photons" && direct != "rays") fail("direct", direct, "photons or rays");
        s.direct = direct == "photons" ? DirectLight::Photons : DirectLight::Rays;
    }
}

namespace {

struct RenderCommand {
    std::string scenePath, statsJson, device, snapshotEvery;
    std::vector<std::string> outputs;
    RenderFlags flags;
    bool quiet = false;

    int run() const;
};

std::string formatSeconds(double s) {
    char buffer[32];
    if (s < 60) std::snprintf(buffer, sizeof buffer, "%.1fs", s);
    else std::snprintf(buffer, sizeof buffer, "%dm%02ds", int(s / 60), int(std::fmod(s, 60)));
    return buffer;
}

nlohmann::json statsToJson(const RenderStats& stats, const RenderSettings& s, double total) {
    return {{"device", stats.device},
            {"compile_seconds", stats.compileSeconds},
            {"eye_pass_seconds", stats.eyePassSeconds},
            {"photon_pass_seconds", stats.photonPassSeconds},
            {"total_seconds", total},
            {"hit_points", stats.hitPoints},
            {"max_photons_at_hit_point", stats.maxPhotonsAtHitPoint},
            {"photons_accepted", stats.photonsAccepted},
            {"photons_emitted", stats.photonsEmitted},
            {"photons_per_second", stats.photonsPerSecond()},
            {"batches", stats.batches},
            {"settings",
             {{"alpha", s.alpha}, {"initial_radius", s.initialRadius}, {"batch", s.batch}, {"seed", s.seed},
              {"max_depth", s.maxDepth}, {"update", toString(s.update)}, {"counting", toString(s.counting)},
              {"direct", toString(s.direct)}}}};
}

void printFigures(const RenderStats& stats, double total) {
    std::printf("device:              %s\n", stats.device.c_str());
    std::printf("kernel build:        %.2f s\n", stats.compileSeconds);
    std::printf("eye pass:            %.3f s\n", stats.eyePassSeconds);
    std::printf("photon pass:         %.3f s\n", stats.photonPassSeconds);
    std::printf("total:               %.3f s\n", total);
    std::printf("HitPoints:           %llu\n", (unsigned long long)stats.hitPoints);
    std::printf("max photons at one:  %llu\n", (unsigned long long)stats.maxPhotonsAtHitPoint);
    std::printf("photons emitted:     %llu\n", (unsigned long long)stats.photonsEmitted);
    std::printf("photons/s:           %.0f\n", stats.photonsPerSecond());
}

int RenderCommand::run() const {
    auto started = std::chrono::steady_clock::now();
    Scene scene;
    std::vector<std::string> targets = outputs;
    try {
        scene = loadScene(scenePath);
        flags.apply(scene.render);
        if (targets.empty()) {
            std::string stem = std::filesystem::path(scenePath).stem().string();
            targets = {stem + ".exr", stem + ".png"};
        }
        std::vector<NamedPath> outputFiles;
        for (const std::string& target : targets) {
            checkOutputPath(target);
            outputFiles.push_back({"-o", target});
        }
        if (!snapshotEvery.empty() && !(parseDuration(snapshotEvery) > 0.0))
            throw SceneError("--snapshot-every: expected a duration > 0 such as 30s, got \"" + snapshotEvery + "\"");
        if (!statsJson.empty()) {
            checkOutputFile(statsJson);
            outputFiles.push_back({"--stats-json", statsJson});
        }
        checkDistinctFiles(outputFiles, {{"the scene", scenePath}});
    } catch (const std::exception& e) {
        std::cerr << "ppmcl: " << e.what() << "\n";
        return ExitBadInput;
    }
    RenderSettings settings = scene.render;
    bool terminal = isatty(STDERR_FILENO) && !quiet;

    installStopHandler();
    double snapshotInterval = snapshotEvery.empty() ? 0 : *parseDuration(snapshotEvery);
    auto lastSnapshot = std::chrono::steady_clock::now();
    // Each target on its own, so one that fails does not stop the others; returns the
    // failures, by target.
    auto writeAll = [&](const Renderer& renderer) {
        Image image = renderer.snapshot();
        std::map<std::string, std::string> metadata = {
            {"ppmcl:photons_emitted", std::to_string(renderer.photonsEmitted())}, {"ppmcl:scene", scenePath}};
        std::map<std::string, std::string> failures;
        for (const std::string& target : targets) {
            try {
                writeImage(image, target, metadata);
            } catch (const std::exception& e) {
                failures[target] = e.what();
            }
        }
        return failures;
    };
    // A failed snapshot (a full disk, a network share gone) is no reason to lose the render:
    // it is reported, a repeat of the same reason counted instead, and the render goes on.
    std::string lastSnapshotFailure;
    int snapshotFailures = 0;
    auto snapshot = [&](const Renderer& renderer) {
        for (const auto& [target, failure] : writeAll(renderer)) {
            ++snapshotFailures;
            if (failure == lastSnapshotFailure) continue;
            std::fprintf(stderr, "%sppmcl: snapshot not written, the render goes on: %s\n", terminal ? "\n" : "", failure.c_str());
            lastSnapshotFailure = failure;
        }
    };

    int status = withOpenCl([&]() -> int {
        OpenClContext opencl(device);
        if (flags.batch.empty() && flags.workGroup.empty()) {
            if (auto tuned = loadTuning(opencl.description().name)) {
                settings.batch = tuned->batch;
                settings.workGroupSize = tuned->workGroupSize;
                if (!quiet) std::fprintf(stderr, "batch %s, work-group %d from %s\n", formatCount(double(tuned->batch)).c_str(),
                                         tuned->workGroupSize, tuningCachePath().c_str());
            }
        }
        Renderer renderer(scene, settings, opencl);
        renderer.begin();
        while (!renderer.finished() && !stopSignal()) {
            renderer.step(settings.batch);
            if (snapshotInterval > 0 &&
                std::chrono::duration<double>(std::chrono::steady_clock::now() - lastSnapshot).count() >= snapshotInterval) {
                snapshot(renderer);
                lastSnapshot = std::chrono::steady_clock::now();
            }
            // Progress from the host's own counters: stats() would read the HitPoints back.
            double elapsed = renderer.elapsedSeconds();
            uint64_t emitted = renderer.photonsEmitted();
            if (terminal) {
                double rate = emitted / std::max(1e-9, elapsed);
                double eta = rate > 0 ? (settings.photons - emitted) / rate : 0;
                std::fprintf(stderr, "\rphotons %s/%s  %s/s  elapsed %s  ETA %s   ", formatCount(double(emitted)).c_str(),
                             formatCount(double(settings.photons)).c_str(), formatCount(rate).c_str(), formatSeconds(elapsed).c_str(),
                             formatSeconds(eta).c_str());
            }
            if (settings.timeLimitSeconds > 0 && elapsed >= settings.timeLimitSeconds) break;
        }
        std::map<std::string, std::string> failures = writeAll(renderer);
        RenderStats stats = renderer.stats();
        double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
        if (!quiet)
            std::fprintf(stderr, "%sphotons %s in %s (%s/s)\n", terminal ? "\r" : "", formatCount(stats.photonsEmitted).c_str(),
                         formatSeconds(stats.photonPassSeconds).c_str(), formatCount(stats.photonsPerSecond()).c_str());
        printFigures(stats, total);
        if (!statsJson.empty()) {
            try {
                writeFileAtomically(statsJson, statsToJson(stats, settings, total).dump(2) + "\n");
            } catch (const std::exception& e) {
                failures[statsJson] = e.what();
            }
        }
        for (const std::string& target : targets)
            if (!failures.count(target)) std::printf("wrote:               %s\n", target.c_str());
        std::fflush(stdout);
        if (snapshotFailures > 0) std::fprintf(stderr, "ppmcl: %d snapshot write(s) failed\n", snapshotFailures);
        for (const auto& [target, failure] : failures) std::fprintf(stderr, "ppmcl: %s\n", failure.c_str());
        return failures.empty() ? ExitOk : ExitCannotWrite;
    });
    if (stopSignal() && (status == ExitOk || status == ExitCannotWrite))
        std::fprintf(stderr, "ppmcl: stopped by signal %d; %s\n", stopSignal(),
                     status == ExitOk ? "the images hold the estimate so far" : "the estimate so far was not all written");
    if (status != ExitOk) return status;
    return stopSignal() ? ExitInterrupted : ExitOk;
}

} // namespace

void addRenderCommand(CLI::App& app, std::function<int()>& run) {
    auto command = std::make_shared<RenderCommand>();
    CLI::App* sub = app.add_subcommand("render", "Render a scene with progressive photon mapping");
    sub->add_option("scene", command->scenePath, "scene file (JSON)")->required();
    sub->add_option("-o,--output", command->outputs, "output image(s): .exr (linear float) or .png (sRGB)");
    command->flags.add(sub);
    sub->add_option("--device", command->device, "OpenCL device: index from `ppmcl devices`, or part of its name");
    sub->add_option("--stats-json", command->statsJson, "write the figures as JSON");
    sub->add_flag("--quiet", command->quiet, "no progress line");
    sub->add_option("--snapshot-every", command->snapshotEvery, "write the images every so often, e.g. 30s");
    sub->callback([command, &run] { run = [command] { return command->run(); }; });
}

} // namespace ppmcl
