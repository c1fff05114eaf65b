// `ppmcl bench`: run time against error. Each configuration is rendered progressively once
// per repeat, and a snapshot is taken at every budget (photon counts or seconds), so one
// render gives the whole curve; time excludes kernel compilation and the snapshots.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <iostream>
#include <set>
#include <sstream>

#include "cli/commands.h"
#include "cli/gnuplot.h"
#include "cli/render_flags.h"
#include "cli/units.h"
#include "film/metrics.h"
#include "render/renderer.h"
#include "scene/scene_loader.h"
#include "util/atomic_file.h"

namespace ppmcl {
namespace {

struct BenchOptions {
    std::string scenePath, referencePath, photons, time, csv, plot, device;
    std::vector<int> roi;
    std::vector<std::string> compare;
    int repeat = 1;
    std::string targetText; // as given to --target
    double target = 0;      // > 0: measure the time to this relMSE instead of the error at budgets
    RenderFlags flags;
};

struct Configuration {
    std::string label;
    RenderSettings settings;
};

struct Row {
    std::string label;
    double budget = 0;
    uint64_t photons = 0;
    double eyeSeconds = 0, photonSeconds = 0;
    ImageError image, region;
};

// "update=photon,batch" "alpha=0.5,0.7" -> the cartesian product of the values. The keys are
// the settings table's comparable flags, and no-skip ("none" is the baseline: everything
// skipped as by default); each value is checked as the flag checks it.
std::string compareKeys() {
    std::string keys;
    for (const Setting& setting : renderSettingsTable())
        if (setting.comparable) keys += std::string(setting.flag) + ", ";
    return keys + "no-skip";
}

std::vector<Configuration> configurations(const RenderSettings& base, const std::vector<std::string>& compare) {
    std::string keys = compareKeys();
    std::vector<Configuration> result = {{"", base}};
    std::set<std::string> seen;
    for (const std::string& axis : compare) {
        size_t equals = axis.find('=');
        if (equals == std::string::npos)
            throw UsageError("--compare " + axis + ": expected KEY=VALUE,VALUE,... with KEY among " + keys);
        std::string key = axis.substr(0, equals);
        // A key twice would take the later value in every configuration under both labels.
        if (!seen.insert(key).second)
            throw UsageError("--compare " + axis + ": " + key + " is already an axis; give its values once, as " + key + "=A,B");
        const Setting* setting = findSettingByFlag(key);
        if (key != "no-skip" && !(setting && setting->comparable))
            throw UsageError("--compare " + axis + ": expected a key among " + keys + ", got \"" + key + "\"");
        std::vector<std::string> values;
        std::stringstream in(axis.substr(equals + 1));
        for (std::string value; std::getline(in, value, ',');) values.push_back(value);
        if (values.empty() || axis.back() == ',' || std::count(values.begin(), values.end(), "") > 0)
            throw UsageError("--compare " + axis + ": expected one or more values after " + key + "=, separated by commas");
        std::vector<Configuration> next;
        for (const Configuration& c : result)
            for (const std::string& value : values) {
                RenderFlags flags;
                if (key != "no-skip") flags.given[key] = value;
                else if (value != "none") flags.noSkip = {value};
                Configuration derived = c;
                try {
                    flags.apply(derived.settings);
                } catch (const UsageError& e) {
                    throw UsageError("--compare " + axis + ": " + e.what());
                }
                derived.label += (derived.label.empty() ? "" : " ") + key + "=" + value;
                next.push_back(derived);
            }
        result = next;
    }
    if (result.size() == 1 && result[0].label.empty()) result[0].label = "default";
    return result;
}

// When one render first met the target: at a checkpoint, so late by at most kCheckpointGrowth
// of its photons or batch/16 photons, whichever is more.
struct Reached {
    bool reached = false;
    uint64_t photons = 0;
    double seconds = 0;
};
constexpr double kCheckpointGrowth = 0.125;

struct TargetRow {
    std::string label;
    std::vector<Reached> image, region; // one per repeat
    std::vector<double> photonsPerSecond;
};

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// Least-squares slope of log(y) against log(x).
double logLogSlope(const std::vector<double>& x, const std::vector<double>& y) {
    double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (size_t i = 0; i < x.size(); ++i) {
        if (!(x[i] > 0 && y[i] > 0)) continue;
        double lx = std::log(x[i]), ly = std::log(y[i]);
        n += 1; sx += lx; sy += ly; sxx += lx * lx; sxy += lx * ly;
    }
    return n >= 2 ? (n * sxy - sx * sy) / (n * sxx - sx * sx) : NAN;
}

// The figure is drawn in memory and written like every output, so a failed plot leaves the
// previous one and no temporary files.
void writePlot(const std::vector<Row>& rows, const std::vector<Configuration>& configs, const std::string& path,
               const std::string& title) {
    std::ostringstream data;
    int curves = 0;
    for (const Configuration& c : configs) {
        if (std::none_of(rows.begin(), rows.end(), [&](const Row& r) { return r.label == c.label; })) continue; // interrupted
        data << "\"" << c.label << "\"\n";
        for (const Row& r : rows)
            if (r.label == c.label) data << r.eyeSeconds + r.photonSeconds << " " << r.image.relMse << "\n";
        data << "\n\n";
        ++curves;
    }
    if (curves == 0) throw OutputError(path + ": not drawn: nothing was measured");
    std::string quotedTitle;
    for (char c : title) quotedTitle += c == '\'' ? std::string("''") : std::string(1, c);
    std::ostringstream script;
    script << "$data << EOD\n" << data.str() << "EOD\n"
           << "set terminal pngcairo size 1000,750\n"
           << "set logscale xy\nset xlabel 'seconds (eye + photon pass)'\nset ylabel 'relMSE'\n"
           << "set title '" << quotedTitle << "' noenhanced\nset key outside below noenhanced\nset grid\n"
           << "plot for [i=0:" << curves - 1 << "] $data index i using 1:2 with linespoints title columnheader(1)\n";
    writeFileAtomically(path, drawWithGnuplot(script.str(), path));
}

// Renders each repeat until the image (and the region, with --roi) reaches the target
// relMSE, with a snapshot at every checkpoint (each kCheckpointGrowth more photons), or until
// the cap (seconds or photons). Time excludes the snapshots, as elsewhere in bench.
TargetRow timeToTarget(const Configuration& config, const Scene& scene, const Image& reference, const BenchOptions& o,
                       const Region& region, double capSeconds, uint64_t capPhotons, OpenClContext& opencl) {
    TargetRow row{config.label, {}, {}, {}};
    for (int r = 0; r < o.repeat; ++r) {
        RenderSettings settings = config.settings;
        settings.seed += uint64_t(r);
        settings.photons = capPhotons ? capPhotons : uint64_t(1) << 50;
        Renderer renderer(scene, settings, opencl);
        renderer.begin();
        Reached image, inRegion;
        inRegion.reached = o.roi.empty();
        while (!(image.reached && inRegion.reached) && !renderer.finished() &&
               !(capSeconds > 0 && renderer.elapsedSeconds() >= capSeconds) && !stopSignal()) {
            uint64_t emitted = renderer.photonsEmitted();
            renderer.step(std::clamp<uint64_t>(uint64_t(double(emitted) * kCheckpointGrowth), std::max<uint64_t>(1, renderer.settings().batch / 16),
                                               renderer.settings().batch));
            Image snapshot = renderer.snapshot();
            auto check = [&](Reached& reached, const Region& where) {
                if (!reached.reached && compareImages(snapshot, reference, where).relMse <= o.target)
                    reached = {true, renderer.photonsEmitted(), renderer.elapsedSeconds()};
            };
            check(image, Region{});
            if (!o.roi.empty()) check(inRegion, region);
        }
        if (stopSignal()) break; // an unfinished repeat would read as "not reached"
        RenderStats stats = renderer.stats();
        row.image.push_back(image);
        row.region.push_back(o.roi.empty() ? Reached{} : inRegion);
        row.photonsPerSecond.push_back(stats.photonsPerSecond());
        std::string outcome = image.reached ? "the target at " + formatCount(double(image.photons)) + " photons" : "target not reached";
        std::fprintf(stderr, "bench: %s, repeat %d/%d: %s\n", config.label.c_str(), r + 1, o.repeat, outcome.c_str());
    }
    return row;
}

// Prints the table and returns it as CSV.
std::string printTargetRows(const std::vector<TargetRow>& rows, const BenchOptions& o) {
    std::printf("time to relMSE %g (medians of %d repeat(s); eye + photon pass at the first checkpoint, late by at most "
                "%.1f %% or batch/16 photons)\n", o.target, o.repeat, 100 * kCheckpointGrowth);
    std::printf("%-40s %11s %12s %9s", "configuration", "photons/s", "image_photons", "image_s");
    if (!o.roi.empty()) std::printf(" %12s %9s", "roi_photons", "roi_s");
    std::printf("\n");
    std::ostringstream csv;
    csv << "configuration,target,photons_per_second,image_photons,image_seconds,roi_photons,roi_seconds\n";
    auto summary = [](const std::vector<Reached>& runs, double& photons, double& seconds) {
        std::vector<double> p, t;
        for (const Reached& r : runs) {
            if (!r.reached) return false;
            p.push_back(double(r.photons));
            t.push_back(r.seconds);
        }
        photons = median(p);
        seconds = median(t);
        return true;
    };
    for (const TargetRow& r : rows) {
        double rate = median(r.photonsPerSecond), imagePhotons = 0, imageSeconds = 0, roiPhotons = 0, roiSeconds = 0;
        bool image = summary(r.image, imagePhotons, imageSeconds), roi = !o.roi.empty() && summary(r.region, roiPhotons, roiSeconds);
        std::printf("%-40s %11.0f", r.label.c_str(), rate);
        if (image) std::printf(" %12s %9.3f", formatCount(imagePhotons).c_str(), imageSeconds);
        else std::printf(" %22s", "not reached");
        if (!o.roi.empty()) {
            if (roi) std::printf(" %12s %9.3f", formatCount(roiPhotons).c_str(), roiSeconds);
            else std::printf(" %22s", "not reached");
        }
        std::printf("\n");
        csv << "\"" << r.label << "\"," << o.target << "," << rate << ",";
        csv << (image ? std::to_string(uint64_t(imagePhotons)) + "," + std::to_string(imageSeconds) : std::string(","));
        csv << ",";
        csv << (roi ? std::to_string(uint64_t(roiPhotons)) + "," + std::to_string(roiSeconds) : std::string(","));
        csv << "\n";
    }
    return csv.str();
}

// One configuration's rows at each budget: a progressive render per repeat, snapshotted at
// every budget. A signal stops it at the next batch; the budgets reached until then are kept.
std::vector<Row> measureAtBudgets(const Configuration& config, const Scene& scene, const Image& reference,
                                  const BenchOptions& o, const Region& region, const std::vector<double>& budgets,
                                  bool byTime, OpenClContext& opencl) {
    std::vector<std::vector<Row>> perBudget(budgets.size());
    for (int r = 0; r < o.repeat && !stopSignal(); ++r) {
        RenderSettings settings = config.settings;
        settings.seed += uint64_t(r);
        settings.photons = byTime ? uint64_t(1) << 50 : uint64_t(budgets.back());
        Renderer renderer(scene, settings, opencl);
        renderer.begin();
        for (size_t b = 0; b < budgets.size(); ++b) {
            for (;;) {
                double spent = byTime ? renderer.elapsedSeconds() : double(renderer.photonsEmitted());
                if (spent >= budgets[b] || renderer.finished() || stopSignal()) break;
                uint64_t step = renderer.settings().batch;
                if (!byTime) step = std::min<uint64_t>(step, uint64_t(budgets[b]) - renderer.photonsEmitted());
                renderer.step(step);
            }
            if (stopSignal()) break; // this budget was not reached: no measurement
            RenderStats s = renderer.stats();
            Image image = renderer.snapshot();
            Row row{config.label, budgets[b], s.photonsEmitted, s.eyePassSeconds, s.photonPassSeconds,
                    compareImages(image, reference), o.roi.empty() ? ImageError{} : compareImages(image, reference, region)};
            perBudget[b].push_back(row);
            std::fprintf(stderr, "bench: %s, repeat %d/%d: %s photons, relMSE %.4g\n", config.label.c_str(), r + 1, o.repeat,
                         formatCount(double(row.photons)).c_str(), row.image.relMse);
        }
    }
    std::vector<Row> rows;
    for (auto& samples : perBudget) {
        if (samples.empty()) continue;
        // Medians of the times (noisy machines), means of the errors (they average).
        Row row = samples[0];
        std::vector<double> eye, photon;
        row.image = row.region = ImageError{};
        for (const Row& s : samples) {
            eye.push_back(s.eyeSeconds);
            photon.push_back(s.photonSeconds);
            row.image.rmse += s.image.rmse / samples.size();
            row.image.relMse += s.image.relMse / samples.size();
            row.region.rmse += s.region.rmse / samples.size();
            row.region.relMse += s.region.relMse / samples.size();
        }
        row.eyeSeconds = median(eye);
        row.photonSeconds = median(photon);
        rows.push_back(row);
    }
    return rows;
}

// Prints the table and the slopes; returns the table as CSV.
std::string printBudgetRows(const std::vector<Row>& rows, const std::vector<Configuration>& configs, const BenchOptions& o,
                            bool byTime) {
    std::printf("%-36s %10s %11s %8s %8s %8s %11s %10s %11s", "configuration", "budget", "photons", "eye_s", "photon_s",
                "total_s", "photons/s", "RMSE", "relMSE");
    if (!o.roi.empty()) std::printf(" %10s %11s", "roi_RMSE", "roi_relMSE");
    std::printf("\n");
    std::ostringstream csv;
    csv << "configuration,budget,photons,eye_seconds,photon_seconds,total_seconds,photons_per_second,rmse,relmse,roi_rmse,roi_relmse\n";
    for (const Row& r : rows) {
        double rate = r.photonSeconds > 0 ? r.photons / r.photonSeconds : 0;
        std::printf("%-36s %10s %11llu %8.3f %8.3f %8.3f %11.0f %10.5g %11.5g", r.label.c_str(),
                    byTime ? (std::to_string(r.budget) + "s").c_str() : formatCount(r.budget).c_str(),
                    (unsigned long long)r.photons, r.eyeSeconds, r.photonSeconds, r.eyeSeconds + r.photonSeconds, rate,
                    r.image.rmse, r.image.relMse);
        if (!o.roi.empty()) std::printf(" %10.5g %11.5g", r.region.rmse, r.region.relMse);
        std::printf("\n");
        csv << "\"" << r.label << "\",";
        if (byTime) csv << r.budget;
        else csv << (unsigned long long)std::llround(r.budget);
        csv << "," << r.photons << "," << r.eyeSeconds << "," << r.photonSeconds << ","
            << r.eyeSeconds + r.photonSeconds << "," << rate << "," << r.image.rmse << "," << r.image.relMse << ","
            << r.region.rmse << "," << r.region.relMse << "\n";
    }
    // A slope needs two budgets: with one, none is printed rather than nan.
    std::set<double> budgets;
    for (const Row& r : rows) budgets.insert(r.budget);
    if (budgets.size() < 2) return csv.str();
    std::printf("\nslope of log(relMSE) against log(photons) (Knaus & Zwicker 2011: MSE ~ N^(-2/3) at alpha = 2/3):\n");
    for (const Configuration& c : configs) {
        std::vector<double> x, y, yRegion;
        for (const Row& r : rows)
            if (r.label == c.label) { x.push_back(double(r.photons)); y.push_back(r.image.relMse); yRegion.push_back(r.region.relMse); }
        std::printf("  %-36s image %7.3f", c.label.c_str(), logLogSlope(x, y));
        if (!o.roi.empty()) std::printf("   roi %7.3f", logLogSlope(x, yRegion));
        std::printf("   (theory -0.667)\n");
    }
    return csv.str();
}

int runBench(BenchOptions o) {
    bool byTime = !o.time.empty();
    Scene scene = loadScene(o.scenePath, o.flags.sceneOptions());
    o.flags.apply(scene.render);
    std::vector<Configuration> configs = configurations(scene.render, o.compare);
    if (!o.photons.empty() && byTime) throw UsageError("--photons and --time: give one budget list, not both");
    if (!o.targetText.empty()) {
        char* end = nullptr;
        o.target = std::strtod(o.targetText.c_str(), &end);
        if (end != o.targetText.c_str() + o.targetText.size() || !(o.target > 0) || !std::isfinite(o.target))
            throw UsageError("--target: expected a relMSE > 0 such as 0.01, got \"" + o.targetText + "\"");
    }
    std::string defaultBudgets = o.target > 0 ? "1G" : "1M,2M,4M";
    std::vector<double> budgets;
    for (const SettingValue& b : parseSettingList(byTime ? "time" : "photons", byTime ? "time" : "photons",
                                                  byTime ? o.time : (o.photons.empty() ? defaultBudgets : o.photons)))
        budgets.push_back(byTime ? b.number : double(b.count));
    std::sort(budgets.begin(), budgets.end());
    if (o.repeat < 1) throw UsageError("--repeat: expected an integer >= 1, got " + std::to_string(o.repeat));
    Image reference = readImageForComparison(o.referencePath);
    if (reference.width != scene.camera.width || reference.height != scene.camera.height)
        throw UsageError("--reference " + o.referencePath + ": expected " + std::to_string(scene.camera.width) + "x" +
                         std::to_string(scene.camera.height) + " like the scene's camera, got " +
                         std::to_string(reference.width) + "x" + std::to_string(reference.height));
    Region region;
    if (!o.roi.empty()) {
        region = {o.roi[0], o.roi[1], o.roi[2], o.roi[3]};
        if (region.x0 < 0 || region.y0 < 0 || region.x1 >= scene.camera.width || region.y1 >= scene.camera.height ||
            region.x0 > region.x1 || region.y0 > region.y1)
            throw UsageError("--roi: expected x0,y0,x1,y1 inside the image with x0 <= x1, y0 <= y1");
    }
    if (!o.plot.empty() && o.target > 0) throw UsageError("--plot draws the error at budgets: not with --target");
    if (!o.plot.empty() && std::system("command -v gnuplot >/dev/null 2>&1") != 0)
        throw UsageError("--plot: needs gnuplot (apt-get install gnuplot-nox)");
    std::vector<NamedPath> outputs;
    if (!o.csv.empty()) {
        asUsageError("--csv", [&] { checkOutputFile(o.csv); });
        outputs.push_back({"--csv", o.csv});
    }
    if (!o.plot.empty()) {
        if (o.plot.size() < 4 || o.plot.substr(o.plot.size() - 4) != ".png") throw UsageError("--plot " + o.plot + ": expected a .png file");
        asUsageError("--plot", [&] { checkOutputFile(o.plot); });
        outputs.push_back({"--plot", o.plot});
    }
    asUsageError("", [&] { checkDistinctFiles(outputs, {{"the scene", o.scenePath}, {"--reference", o.referencePath}}); });

    std::vector<Row> rows;
    std::vector<TargetRow> targetRows;
    installStopHandler();
    int status = withOpenCl([&]() -> int {
        OpenClContext opencl(o.device);
        std::printf("# %s on %s; %s; snapshots of one progressive render per repeat, %d repeat(s)\n", o.scenePath.c_str(),
                    opencl.description().name.c_str(), byTime ? "time budgets" : "photon budgets", o.repeat);
        for (const Configuration& config : configs) {
            if (stopSignal()) break;
            {
                // Warm-up: the driver compiles each kernel at its first launch (PoCL: seconds);
                // that cost is the cold compile, reported by render, not a point of the curve.
                RenderSettings warm = config.settings;
                warm.photons = std::max<uint64_t>(1, resolvedBatch(warm, scene.camera.width, scene.camera.height) / 8);
                Renderer renderer(scene, warm, opencl);
                renderer.begin();
                while (!renderer.finished() && !stopSignal()) renderer.step(0);
            }
            if (o.target > 0) {
                TargetRow row = timeToTarget(config, scene, reference, o, region, byTime ? budgets.back() : 0,
                                             byTime ? 0 : uint64_t(budgets.back()), opencl);
                if (!row.photonsPerSecond.empty()) targetRows.push_back(row);
                continue;
            }
            std::vector<Row> measured = measureAtBudgets(config, scene, reference, o, region, budgets, byTime, opencl);
            rows.insert(rows.end(), measured.begin(), measured.end());
        }
        return ExitOk;
    });
    if (status != ExitOk) return status;
    std::string csv = o.target > 0 ? printTargetRows(targetRows, o) : printBudgetRows(rows, configs, o, byTime);
    if (stopSignal())
        std::printf("# stopped by signal %d: only the rows above were measured (a configuration's last row may "
                    "average fewer repeats)\n", stopSignal());
    std::fflush(stdout);
    try {
        if (!o.csv.empty()) writeFileAtomically(o.csv, csv);
        if (!o.plot.empty() && !(stopSignal() && rows.empty())) writePlot(rows, configs, o.plot, o.scenePath);
    } catch (const std::exception& e) {
        std::cerr << "ppmcl: " << e.what() << "\n";
        return ExitCannotWrite;
    }
    return stopSignal() ? ExitInterrupted : ExitOk;
}

} // namespace

void addBenchCommand(CLI::App& app, std::function<int()>& run) {
    auto options = std::make_shared<BenchOptions>();
    CLI::App* sub = app.add_subcommand("bench", "Run time against error, against a reference image");
    sub->add_option("scene", options->scenePath, "scene file (JSON, or Mitsuba 3 XML)")->required();
    sub->add_option("--reference", options->referencePath, "reference image (EXR linear, or PNG sRGB), same resolution")
        ->required()
        ->check(nonEmpty("an image file"));
    options->flags.add(sub);
    // The render flags' --photons and --time are budgets here: lists of them.
    sub->remove_option(sub->get_option("--photons"));
    sub->remove_option(sub->get_option("--time"));
    sub->add_option("--photons", options->photons, "photon budgets, e.g. 1M,2M,4M (default)")
        ->check(nonEmpty("photon budgets such as 1M,2M,4M"));
    sub->add_option("--time", options->time, "time budgets instead, e.g. 1s,2s,4s")->check(nonEmpty("time budgets such as 1s,2s"));
    sub->add_option("--repeat", options->repeat, "renders per configuration (times: median; errors: mean)")
        ->check(nonEmpty("an integer >= 1"));
    sub->add_option("--target", options->targetText,
                    "report the time to this relMSE (image, and --roi) instead; --photons or --time is then the cap "
                    "(default 1G photons)")
        ->check(nonEmpty("a relMSE > 0 such as 0.01"));
    sub->add_option("--csv", options->csv, "write the table as CSV")->check(nonEmpty("a file path"));
    sub->add_option("--plot", options->plot, "draw relMSE against seconds, log-log (PNG, gnuplot)")->check(nonEmpty("a .png path"));
    sub->add_option("--roi", options->roi, "x0,y0,x1,y1: also the error over this region")->delimiter(',')->expected(4);
    sub->add_option("--compare", options->compare, "KEY=V1,V2 axes (" + compareKeys() + "=none,NAME); all combinations");
    addDeviceOption(sub, options->device);
    sub->callback([options, &run] { run = [options] { return runBench(*options); }; });
}

} // namespace ppmcl
