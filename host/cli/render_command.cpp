// `ppmcl render`: renders a scene progressively and writes the images and figures.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "cli/commands.h"
#include "cli/farm_part.h"
#include "cli/render_flags.h"
#include "cli/units.h"
#include "device/tuning_cache.h"
#include "distributed/distributed.h"
#include "film/noise_estimate.h"
#include "film/display_server.h"
#include "film/image.h"
#include "render/renderer.h"
#include "scene/scene_bytes.h"
#include "scene/scene_loader.h"
#include "util/atomic_file.h"

namespace ppmcl {

namespace {

struct RenderCommand {
    std::string scenePath, statsJson, device, snapshotEvery, displayServer, part;
    std::vector<std::string> outputs;
    std::string aov;
    RenderFlags flags;
    bool quiet = false;

    int run() const;
    // exchange: the other processes of a distributed render (nullptr: this one alone).
    int render(BatchExchange* exchange) const;
};

// What the processes of a distributed render agree on after every batch: the largest wish.
enum StopWish { KeepGoing = 0, Halt = 1 /* rank 0's time limit or noise level */, StopBySignal = 2 };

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
            {"eye_passes", stats.eyePasses},
            {"eye_trace_seconds", stats.eyeTraceSeconds},
            {"eye_tree_seconds", stats.treeSeconds},
            {"eye_median_split_trees", stats.medianSplitTrees},
            {"eye_direct_seconds", stats.directSeconds},
            {"devices", stats.devices},
            {"processes", stats.processes},
            {"merge_seconds", stats.mergeSeconds},
            {"bytes_exchanged", stats.bytesExchanged},
            {"settings",
             {{"alpha", s.alpha}, {"initial_radius", describeInitialRadius(s)}, {"eye", toString(s.eye)}, {"batch", s.batch}, {"seed", s.seed},
              {"first_photon", s.firstPhoton}, {"first_sample", s.firstSample}, {"max_depth", s.maxDepth}, {"update", toString(s.update)}, {"counting", toString(s.counting)},
              {"direct", toString(s.direct)},
              {"kd_split", !s.treeSplit ? "auto" : *s.treeSplit == HitPointTreeSplit::Median ? "median" : "morton"}}}};
}

void printFigures(const RenderStats& stats, double total) {
    std::printf("device:              %s\n", stats.device.c_str());
    std::printf("kernel build:        %.2f s\n", stats.compileSeconds);
    std::printf("eye pass:            %.3f s\n", stats.eyePassSeconds);
    if (stats.eyePasses > 1)
        std::printf("  of which:          trace %.3f s, HitPoint tree %.3f s, shadow rays %.3f s\n", stats.eyeTraceSeconds,
                    stats.treeSeconds, stats.directSeconds);
    std::printf("photon pass:         %.3f s\n", stats.photonPassSeconds);
    std::printf("total:               %.3f s\n", total);
    std::printf("eye passes:          %llu\n", (unsigned long long)stats.eyePasses);
    std::printf("HitPoints:           %llu%s\n", (unsigned long long)stats.hitPoints, stats.eyePasses > 1 ? " (the last pass)" : "");
    std::printf("max photons at one:  %llu\n", (unsigned long long)stats.maxPhotonsAtHitPoint);
    std::printf("photons emitted:     %llu\n", (unsigned long long)stats.photonsEmitted);
    std::printf("photons/s:           %.0f\n", stats.photonsPerSecond());
    if (stats.devices > 1 || stats.processes > 1)
        std::printf("batch sums merged:   %.3f s (%d device(s) here, %d process(es), %.1f MB exchanged by this one)\n",
                    stats.mergeSeconds, stats.devices, stats.processes, double(stats.bytesExchanged) / 1e6);
}

// The devices this process renders on: --device (else $PPMCL_DEVICE) or, for a process of
// a distributed render given neither, the one its rank on this machine picks (0, 1, ... in
// turn), so the processes of one machine share its devices.
std::vector<std::string> devicesOfThisProcess(const std::string& requested, const BatchExchange* exchange) {
    if (exchange && requested.empty() && !std::getenv("PPMCL_DEVICE")) {
        std::vector<DeviceDescription> all = listDevices();
        return {std::to_string(all[size_t(exchange->nodeRank()) % all.size()].index)};
    }
    return resolveDeviceList(requested);
}

int RenderCommand::run() const {
    std::unique_ptr<BatchExchange> distributed = joinDistributedRun();
    if (!distributed || distributed->size() == 1) return render(nullptr);
    int status;
    try {
        status = render(distributed.get());
    } catch (...) {
        status = reportFailure();
    }
    // A process that failed ends the others, which would wait for it at the next batch; rank 0's
    // last snapshot stays as it was written (atomically).
    if (status != ExitOk && status != ExitInterrupted && status != ExitCannotWrite) {
        std::fprintf(stderr, "ppmcl: process %d of %d failed (exit %d); ending the render\n", distributed->rank(),
                     distributed->size(), status);
        distributed->abort(status);
    }
    return status;
}

int RenderCommand::render(BatchExchange* exchange) const {
    auto started = std::chrono::steady_clock::now();
    // Rank 0 reads the scene, checks the outputs, writes the images and shows progress; the
    // other processes receive the scene and trace their shares.
    bool root = !exchange || exchange->isRoot();
    std::optional<FarmPart> farmPart;
    if (!part.empty()) farmPart = parseFarmPart(part);
    Scene scene;
    std::vector<std::string> targets;
    std::map<std::string, std::string> partMetadata;
    std::optional<DisplayAddress> displayAddress;
    bool terminal = false;
    if (root) {
        scene = loadScene(scenePath, flags.sceneOptions());
        targets = outputs;
        flags.apply(scene.render);
        // `--time` alone renders for that long: the scene file's photon count would stop it first.
        if ((flags.has("time") || flags.has("halt-noise")) && !flags.has("photons")) scene.render.photons = uint64_t(1) << 50;
        // What merge needs to match the shares and to weigh them: set before the part takes its share.
        if (farmPart) {
            partMetadata = {{part_keys::kPart, formatPartList({farmPart->index}, farmPart->count)},
                            {part_keys::kPhotonsTotal, std::to_string(scene.render.photons)},
                            {part_keys::kSceneHash, sceneFileHash(scenePath)},
                            {part_keys::kSeed, std::to_string(scene.render.seed)},
                            {part_keys::kEstimator, estimatorSettingsText(scene.render)}};
            applyFarmPart(*farmPart, scene.render);
        }
        if (targets.empty()) {
            std::string stem = std::filesystem::path(scenePath).stem().string();
            targets = {stem + ".exr", stem + ".png"};
        }
        // A part is for `merge`, which reads EXR only (a PNG is clamped 8-bit sRGB).
        if (farmPart && std::none_of(targets.begin(), targets.end(), isExrPath))
            throw UsageError("--part: expected an .exr among the outputs (-o), which `ppmcl merge` reads");
        // Every output is checked before the work, so none is found unwritable after it.
        std::vector<NamedPath> outputFiles;
        for (const std::string& target : targets) {
            asUsageError("-o", [&] { checkOutputPath(target); });
            outputFiles.push_back({"-o", target});
        }
        if (!aov.empty()) {
            scene.render.auxiliaryImages = parseAuxiliaryImages("--aov", aov);
            if (std::none_of(targets.begin(), targets.end(), [](const std::string& t) { return std::filesystem::path(t).extension() == ".exr"; }))
                throw UsageError("--aov: the layers go into EXR files; give an output ending in .exr (-o out.exr)");
        }
        if (!snapshotEvery.empty() && !(parseDuration(snapshotEvery) > 0.0))
            throw UsageError("--snapshot-every: expected a duration > 0 such as 30s, got \"" + snapshotEvery + "\"");
        if (!statsJson.empty()) {
            asUsageError("--stats-json", [&] { checkOutputFile(statsJson); });
            outputFiles.push_back({"--stats-json", statsJson});
        }
        asUsageError("", [&] { checkDistinctFiles(outputFiles, {{"the scene", scenePath}}); });
        if (!displayServer.empty() && !(displayAddress = parseDisplayAddress(displayServer)))
            throw UsageError("--display-server: expected HOST:PORT such as 127.0.0.1:14158 (a port 1 to 65535, an IPv6 address in "
                             "brackets: [::1]:14158), got \"" + displayServer + "\"");
        terminal = isatty(STDERR_FILENO) && !quiet;
        if (scene.render.eye == EyeMode::Fixed && (scene.camera.apertureRadius > 0 || scene.camera.filter != FILTER_BOX) && !quiet)
            std::fprintf(stderr, "ppmcl: note: --eye fixed traces each pixel's centre from the lens centre; camera.filter and "
                                 "camera.aperture_radius act in the stochastic eye pass only\n");
    }
    RenderSettings settings = scene.render;

    installStopHandler();
    double snapshotInterval = snapshotEvery.empty() ? 0 : *parseDuration(snapshotEvery);
    auto lastSnapshot = std::chrono::steady_clock::now();
    // Each target on its own, so one that fails does not stop the others; returns the
    // failures, by target.
    auto writeAll = [&](const Image& image, uint64_t photonsEmitted) {
        std::map<std::string, std::string> metadata = partMetadata;
        metadata["ppmcl:photons_emitted"] = std::to_string(photonsEmitted);
        metadata["ppmcl:scene"] = scenePath;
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
    auto writeSnapshot = [&](const Image& image, uint64_t photonsEmitted) {
        for (const auto& [target, failure] : writeAll(image, photonsEmitted)) {
            ++snapshotFailures;
            if (failure == lastSnapshotFailure) continue;
            std::fprintf(stderr, "%sppmcl: snapshot not written, the render goes on: %s\n", terminal ? "\n" : "", failure.c_str());
            lastSnapshotFailure = failure;
        }
    };
    // Started before the kernels are built, so the viewer shows the image from the start.
    std::unique_ptr<DisplayServer> display;
    if (displayAddress)
        display = std::make_unique<DisplayServer>(*displayAddress, std::filesystem::path(targets.front()).filename().string(),
                                                  scene.camera.width, scene.camera.height);
    auto lastDisplay = std::chrono::steady_clock::now() - std::chrono::hours(1);
    auto printDisplayNotices = [&] {
        if (!display) return;
        for (const std::string& notice : display->takeNotices())
            std::fprintf(stderr, "%s%s\n", terminal ? "\n" : "", notice.c_str());
    };

    int decision = KeepGoing;
    int status = withOpenCl([&]() -> int {
        std::vector<std::unique_ptr<OpenClContext>> devices;
        for (const std::string& index : devicesOfThisProcess(device, exchange))
            devices.push_back(std::make_unique<OpenClContext>(index));
        OpenClContext& opencl = *devices.front();
        if (root && !flags.has("batch") && !flags.has("work-group")) {
            if (auto tuned = applyTuning(settings, opencl.description().name)) {
                if (!quiet && settings.eye == EyeMode::Fixed)
                    std::fprintf(stderr, "batch %s, work-group %d from %s\n", formatCount(double(tuned->batch)).c_str(),
                                 tuned->workGroupSize, tuningCachePath().c_str());
                else if (!quiet)
                    std::fprintf(stderr, "work-group %d from %s\n", tuned->workGroupSize, tuningCachePath().c_str());
            }
        }
        if (exchange) {
            // The scene as rank 0 loaded it, with its settings as flags and tuning made them, so
            // every process renders with the same batch.
            scene.render = settings;
            std::vector<unsigned char> bytes;
            if (root) bytes = sceneToBytes(scene);
            exchange->broadcast(bytes);
            if (!root) scene = sceneFromBytes(bytes);
            settings = scene.render;
        }
        Renderer renderer(scene, settings, opencl,
                          !flags.has("work-group") ? WorkGroupRequest::Preferred : WorkGroupRequest::Required);
        for (size_t d = 1; d < devices.size(); ++d) renderer.addDevice(*devices[d]);
        renderer.setExchange(exchange);
        renderer.begin();
        auto agree = [&](int wish) { return exchange ? exchange->agree(wish) : wish; };
        // The noise estimate costs a snapshot, taken only where it is shown or halts, and only
        // when the photons have grown by the ratio it compares at (NoiseEstimate::wants).
        NoiseEstimate noise;
        bool estimating = root && (settings.haltNoise > 0 || terminal);
        decision = agree(stopSignal() ? StopBySignal : KeepGoing);
        while (!renderer.finished() && decision == KeepGoing) {
            renderer.step(0);
            // The images this batch wants, as rank 0 decides: taking one is collective where
            // the processes hold parts of it (Renderer::snapshot), so all take it or none.
            bool noiseDue = false, snapshotDue = false, displayDue = false;
            if (root) {
                auto now = std::chrono::steady_clock::now();
                noiseDue = estimating && noiseWantsSnapshot(renderer, noise);
                snapshotDue = snapshotInterval > 0 && std::chrono::duration<double>(now - lastSnapshot).count() >= snapshotInterval;
                // About once a second, as pbrt-v4 updates tev; a snapshot only when the viewer can take it.
                displayDue = display && now - lastDisplay >= std::chrono::seconds(1) && display->ready();
            }
            if (agree(noiseDue || snapshotDue || displayDue)) {
                Image image = renderer.snapshot();
                if (noiseDue) noise.add(image, renderer.photonsEmitted());
                if (snapshotDue) {
                    writeSnapshot(image, renderer.photonsEmitted());
                    lastSnapshot = std::chrono::steady_clock::now();
                }
                if (displayDue) {
                    display->show(std::move(image));
                    lastDisplay = std::chrono::steady_clock::now();
                }
            }
            if (!root) {
                decision = agree(stopSignal() ? StopBySignal : KeepGoing);
                continue;
            }
            printDisplayNotices();
            // Progress from the host's own counters: stats() would read the HitPoints back.
            double elapsed = renderer.elapsedSeconds();
            uint64_t emitted = renderer.photonsEmitted();
            if (terminal) {
                double rate = emitted / std::max(1e-9, elapsed);
                // The ETA to whichever comes first: the photons, the time limit, the noise level.
                double eta = rate > 0 ? (settings.photons - emitted) / rate : 0;
                if (settings.timeLimitSeconds > 0) eta = std::min(eta, std::max(0.0, settings.timeLimitSeconds - elapsed));
                if (auto target = noise.photonsToReach(settings.haltNoise); target && rate > 0)
                    eta = std::min(eta, std::max(0.0, (double(*target) - double(emitted)) / rate));
                char noiseText[48] = "";
                if (noise.relMse()) std::snprintf(noiseText, sizeof noiseText, "  noise %.2g", *noise.relMse());
                std::fprintf(stderr, "\rphotons %s/%s  %s/s  iterations %llu%s  elapsed %s  ETA %s   ",
                             formatCount(double(emitted)).c_str(), formatCount(double(settings.photons)).c_str(),
                             formatCount(rate).c_str(), (unsigned long long)renderer.iterations(), noiseText,
                             formatSeconds(elapsed).c_str(), formatSeconds(eta).c_str());
            }
            bool halt = (settings.timeLimitSeconds > 0 && elapsed >= settings.timeLimitSeconds) || reachedHaltNoise(renderer, noise);
            decision = agree(stopSignal() ? StopBySignal : halt ? Halt : KeepGoing);
        }
        Image finalImage = renderer.snapshot();
        if (!root) return ExitOk;
        std::map<std::string, std::string> failures = writeAll(finalImage, renderer.photonsEmitted());
        RenderStats stats = renderer.stats();
        double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
        // After the figures are taken: a viewer that is slow to take the last frame is not the render's time.
        if (display) display->finish(std::move(finalImage));
        printDisplayNotices();
        if (!quiet)
            std::fprintf(stderr, "%sphotons %s in %s (%s/s)\n", terminal ? "\r" : "", formatCount(stats.photonsEmitted).c_str(),
                         formatSeconds(stats.photonPassSeconds).c_str(), formatCount(stats.photonsPerSecond()).c_str());
        printFigures(stats, total);
        if (noise.relMse())
            std::printf("noise estimate:      relMSE %.3g (at %s photons, against the image at half as many or more)\n", *noise.relMse(),
                        formatCount(double(noise.estimatedAt())).c_str());
        if (!statsJson.empty()) {
            try {
                nlohmann::json figures = statsToJson(stats, renderer.settings(), total);
                if (noise.relMse()) figures["estimated_rel_mse"] = *noise.relMse();
                writeFileAtomically(statsJson, figures.dump(2) + "\n");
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
    bool interrupted = decision == StopBySignal;
    if (root && interrupted && (status == ExitOk || status == ExitCannotWrite)) {
        std::string by = stopSignal() ? "signal " + std::to_string(stopSignal()) : "a signal to another process";
        std::fprintf(stderr, "ppmcl: stopped by %s; %s\n", by.c_str(),
                     status == ExitOk ? "the images hold the estimate so far" : "the estimate so far was not all written");
    }
    if (status != ExitOk) return status;
    return interrupted ? ExitInterrupted : ExitOk;
}

} // namespace

void addRenderCommand(CLI::App& app, std::function<int()>& run) {
    auto command = std::make_shared<RenderCommand>();
    CLI::App* sub = app.add_subcommand("render", "Render a scene with progressive photon mapping");
    sub->add_option("scene", command->scenePath, "scene file (JSON, or Mitsuba 3 XML)")->required();
    sub->add_option("-o,--output", command->outputs, "output image(s): .exr (linear float) or .png (sRGB)")
        ->check(nonEmpty("an image path ending in .exr or .png"));
    command->flags.add(sub);
    addDeviceOption(sub, command->device, true);
    sub->add_option("--stats-json", command->statsJson, "write the figures as JSON")->check(nonEmpty("a file path"));
    sub->add_flag("--quiet", command->quiet, "no progress line");
    sub->add_option("--aov", command->aov,
                    "add layers to EXR outputs for denoisers: albedo, normal, depth (comma-separated), at the first "
                    "surface that is not a mirror or glass")
        ->check(nonEmpty("albedo, normal or depth, or a comma-separated list of them"));
    sub->add_option("--part", command->part,
                    "render farms: this machine's share i/K of the render (--photons is the total over all K); "
                    "combine the shares' EXR files with `ppmcl merge`")
        ->check(nonEmpty("i/K, part i of K"));
    sub->add_option("--snapshot-every", command->snapshotEvery, "write the images every so often, e.g. 30s")
        ->check(nonEmpty("a duration > 0 such as 30s"));
    sub->add_option("--display-server", command->displayServer,
                    "show the progressive image in the tev viewer listening at HOST:PORT (tev's default: 127.0.0.1:14158)")
        ->check(nonEmpty("HOST:PORT such as 127.0.0.1:14158"));
    sub->callback([command, &run] { run = [command] { return command->run(); }; });
}

} // namespace ppmcl
