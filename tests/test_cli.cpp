// The ppmcl binary as a user runs it: exit codes, messages, and no output on failure.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "film/image.h"

using ppmcl::Image;
using ppmcl::readImage;
namespace fs = std::filesystem;

namespace {

using Result = ppmcl::testing::CliResult;
using ppmcl::testing::runPpmcl;

// Starts ppmcl in the background (its own cache directory, output discarded); returns its pid.
pid_t startPpmcl(const std::string& arguments) {
    std::string command = "XDG_CACHE_HOME=" + ppmcl::testing::testCacheDirectory() + " exec " + std::string(PPMCL_BINARY) + " " +
                          arguments + " > /dev/null 2>&1";
    pid_t child = fork();
    if (child == 0) {
        execl("/bin/sh", "sh", "-c", command.c_str(), (char*)nullptr);
        _exit(127);
    }
    return child;
}

// Waits, without a time bound that a loaded machine could exceed, until `path` exists; false
// if the child exits first (its status is then in *status) or after 10 minutes, a hang.
bool waitForFile(const fs::path& path, pid_t child, int* status) {
    for (int i = 0; i < 6000; ++i) {
        if (fs::exists(path)) return true;
        if (waitpid(child, status, WNOHANG) == child) return false;
        usleep(100'000);
    }
    return false;
}

fs::path workDirectory() {
    fs::path directory = fs::path(::testing::TempDir()) / "ppmcl-cli";
    fs::create_directories(directory);
    return directory;
}

std::string tinyScene(const std::string& edit = "") {
    nlohmann::json scene = nlohmann::json::parse(ppmcl::testing::tinySceneText());
    if (edit == "bad material") scene["shapes"][0]["material"] = "marble";
    fs::path path = workDirectory() / ("scene" + std::to_string(std::hash<std::string>()(edit)) + ".json");
    // Tests run in parallel processes that share this file: write it whole, then rename, so a
    // reader never sees it half-written.
    fs::path temporary = path.string() + ".writing-" + std::to_string(getpid());
    std::ofstream(temporary) << scene.dump();
    fs::rename(temporary, path);
    return path.string();
}

} // namespace

TEST(Cli, RendersBothImagesAndStats) {
    fs::path directory = workDirectory();
    fs::path exr = directory / "out.exr", png = directory / "out.png", stats = directory / "stats.json";
    Result r = runPpmcl("render " + tinyScene() + " -o " + exr.string() + " -o " + png.string() + " --stats-json " + stats.string() + " --photons 30k");
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_TRUE(fs::file_size(exr) > 0 && fs::file_size(png) > 0);
    nlohmann::json figures = nlohmann::json::parse(std::ifstream(stats));
    EXPECT_EQ(figures["photons_emitted"], 30000);
    EXPECT_GT(figures["hit_points"].get<int>(), 0);
    EXPECT_NE(r.output.find("HitPoints"), std::string::npos);
    // No temporary files are left beside the outputs.
    for (const auto& entry : fs::directory_iterator(directory))
        EXPECT_EQ(entry.path().filename().string().find(".partial"), std::string::npos) << entry.path();
}

TEST(Cli, BadSceneExitsTwoNamingTheFieldAndWritesNothing) {
    fs::path out = workDirectory() / "never.exr";
    fs::remove(out);
    Result r = runPpmcl("render " + tinyScene("bad material") + " -o " + out.string());
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.output.find("shapes[0].material"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, BadFlagsExitTwo) {
    fs::path out = workDirectory() / "never.exr";
    for (const char* flags : {"--alpha 1.5", "--alpha x", "--radius 0", "--photons -3", "--photons 10Q", "--update sometimes",
                              "--time never", "--batch 0", "-o /nonexistent-directory/x.exr", "-o out.tiff", "--bogus-flag",
                              "--stats-json /nonexistent-directory/s.json", "--no-skip=bogus", "--caustic-boost 0.5",
                              "--caustic-boost many", "--kd-split quadtree"}) {
        fs::remove(out);
        Result r = runPpmcl("render " + tinyScene() + " " + flags + (std::string(flags).find("-o ") == 0 ? "" : " -o " + out.string()));
        EXPECT_EQ(r.exitCode, 2) << flags << ": " << r.output;
        EXPECT_FALSE(fs::exists(out)) << flags;
    }
    Result missing = runPpmcl("render /nonexistent/scene.json");
    EXPECT_EQ(missing.exitCode, 2);
    EXPECT_NE(missing.output.find("/nonexistent/scene.json"), std::string::npos);
}

TEST(Cli, FailedRenderKeepsTheOldImage) {
    fs::path out = workDirectory() / "keep.exr";
    std::ofstream(out) << "a good image";
    Result r = runPpmcl("render " + tinyScene("bad material") + " -o " + out.string());
    EXPECT_EQ(r.exitCode, 2);
    std::ifstream in(out);
    std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(content, "a good image");
}

TEST(Cli, UnknownDeviceExitsTwoListingDevices) {
    Result r = runPpmcl("render " + tinyScene() + " --device 99 -o " + (workDirectory() / "x.exr").string());
    EXPECT_EQ(r.exitCode, 2) << r.output; // a bad flag, as README says
    EXPECT_NE(r.output.find("0: "), std::string::npos) << r.output;
}

TEST(Cli, DevicesListsAtLeastOne) {
    Result r = runPpmcl("devices");
    EXPECT_EQ(r.exitCode, 0) << r.output;
    EXPECT_NE(r.output.find("0: "), std::string::npos) << r.output;
}

TEST(Cli, InfoPrintsKernelOptions) {
    Result r = runPpmcl("info " + tinyScene());
    EXPECT_EQ(r.exitCode, 0) << r.output;
    EXPECT_NE(r.output.find("HAS_GLASS"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("HAS_MIRROR"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("HitPoints:"), std::string::npos) << r.output;
}

// The update form follows the device: the lock word on PoCL's CPU device on x86, the GPUs'
// compare-exchange elsewhere and wherever --exchange-updates asks for it.
TEST(Cli, CpuDevicesUpdateUnderLocksUnlessAskedNot) {
    Result devices = runPpmcl("devices");
    ASSERT_EQ(devices.exitCode, 0) << devices.output;
    std::string first = devices.output.substr(0, devices.output.find("\n   compute units"));
#if defined(__x86_64__) || defined(_M_X64)
    bool x86 = true;
#else
    bool x86 = false;
#endif
    bool locks = x86 && first.find(", CPU") != std::string::npos && first.find("Portable Computing Language") != std::string::npos;
    Result locked = runPpmcl("info " + tinyScene() + " --device 0"), exchange = runPpmcl("info " + tinyScene() + " --device 0 --exchange-updates");
    ASSERT_EQ(locked.exitCode, 0) << locked.output;
    ASSERT_EQ(exchange.exitCode, 0) << exchange.output;
    EXPECT_EQ(locked.output.find("UPDATE_LOCKED") != std::string::npos, locks) << devices.output << locked.output;
    EXPECT_EQ(exchange.output.find("UPDATE_LOCKED"), std::string::npos) << exchange.output;
}

// --kd-split forces the HitPoint tree's split of every stochastic eye pass; the stats say
// which it was, and how many passes split at medians.
TEST(Cli, KdSplitChoosesEveryStochasticPassesTree) {
    for (std::string split : {"median", "morton"}) {
        fs::path stats = workDirectory() / ("split-" + split + ".json"), out = workDirectory() / ("split-" + split + ".exr");
        Result r = runPpmcl("render " + tinyScene() + " -o " + out.string() + " --stats-json " + stats.string() +
                            " --photons 40k --batch 10k --kd-split " + split);
        ASSERT_EQ(r.exitCode, 0) << r.output;
        nlohmann::json figures = nlohmann::json::parse(std::ifstream(stats));
        EXPECT_EQ(figures["settings"]["kd_split"], split);
        ASSERT_GE(figures["eye_passes"].get<int>(), 2);
        EXPECT_EQ(figures["eye_median_split_trees"].get<int>(), split == "median" ? figures["eye_passes"].get<int>() : 0);
    }
}

TEST(Cli, NoOpenClPlatformSaysHowToInstallOne) {
    fs::path empty = workDirectory() / "no-icd";
    fs::create_directories(empty);
    fs::path out = workDirectory() / "y.exr";
    fs::remove(out);
    // ocl-icd reads the vendor list from OCL_ICD_VENDORS: an empty directory is a machine without a driver.
    Result r = runPpmcl("render " + tinyScene() + " -o " + out.string(), "OCL_ICD_VENDORS=" + empty.string());
    EXPECT_EQ(r.exitCode, 3) << r.output;
    EXPECT_NE(r.output.find("pocl-opencl-icd"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, RefusedAllocationNamesTheSize) {
    fs::path out = workDirectory() / "alloc.exr";
    fs::remove(out);
    // PPMCL_MAX_ALLOCATION_MB=0 makes every buffer larger than the device allows.
    Result r = runPpmcl("render " + tinyScene() + " -o " + out.string(), "PPMCL_MAX_ALLOCATION_MB=0");
    EXPECT_EQ(r.exitCode, 3) << r.output;
    EXPECT_NE(r.output.find("cannot allocate"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("MiB for"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, InterruptWritesTheEstimateSoFar) {
    fs::path out = workDirectory() / "interrupted.exr";
    fs::remove(out);
    // The first snapshot is the event that says the kernels are built and batches are running.
    fs::path snapshot = workDirectory() / "interrupted-first.exr";
    fs::remove(snapshot);
    pid_t child = startPpmcl("render " + tinyScene() + " --photons 100G --batch 100k --snapshot-every 0.1s -o " + out.string() +
                             " -o " + snapshot.string() + " --quiet");
    int status = 0;
    ASSERT_TRUE(waitForFile(snapshot, child, &status)) << "no snapshot before the render ended";
    kill(child, SIGINT);
    waitpid(child, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 130);
    ASSERT_TRUE(fs::exists(out));
    Image image = readImage(out.string());
    EXPECT_EQ(image.width, 40);
    auto input = OIIO::ImageInput::open(out.string());
    ASSERT_TRUE(input);
    long long photons = std::stoll(input->spec().get_string_attribute("ppmcl:photons_emitted", "0"));
    EXPECT_GT(photons, 0);
    EXPECT_LT(photons, 100'000'000'000LL);
    EXPECT_EQ(photons % 6250, 0); // whole batches only (the ramp starts at batch / 16)
    double sum = 0;
    for (float v : image.rgb) {
        ASSERT_TRUE(std::isfinite(v));
        sum += v;
    }
    EXPECT_GT(sum, 0);
}

TEST(Cli, TimeLimitAndSnapshots) {
    fs::path out = workDirectory() / "timed.exr", stats = workDirectory() / "timed.json";
    Result r = runPpmcl("render " + tinyScene() + " --photons 100G --batch 50k --time 2s --snapshot-every 0.5s -o " +
                     out.string() + " --stats-json " + stats.string());
    ASSERT_EQ(r.exitCode, 0) << r.output;
    nlohmann::json figures = nlohmann::json::parse(std::ifstream(stats));
    double elapsed = figures["eye_pass_seconds"].get<double>() + figures["photon_pass_seconds"].get<double>();
    EXPECT_GE(elapsed, 2.0);
    // The limit, not the photon count, ended it. How far past 2 s it stopped depends on the
    // machine's load, so no upper bound on seconds is asserted (it would fail on a cold machine).
    EXPECT_GT(figures["photons_emitted"].get<long long>(), 0);
    EXPECT_LT(figures["photons_emitted"].get<long long>(), 100'000'000'000LL);
    EXPECT_TRUE(fs::exists(out));
}

TEST(Cli, BenchMeasuresErrorAgainstAReference) {
    fs::path directory = workDirectory(), reference = directory / "bench-ref.exr", csv = directory / "bench.csv",
             plot = directory / "bench.png";
    ASSERT_EQ(runPpmcl("render " + tinyScene() + " --photons 400k -o " + reference.string()).exitCode, 0);
    Result r = runPpmcl("bench " + tinyScene() + " --reference " + reference.string() + " --photons 10k,40k,160k --compare update=photon,batch" +
                        " --roi 10,10,29,19 --csv " + csv.string() + " --plot " + plot.string());
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_NE(r.output.find("slope"), std::string::npos) << r.output;
    std::ifstream in(csv);
    std::string line;
    std::vector<std::vector<std::string>> rows;
    while (std::getline(in, line)) {
        std::vector<std::string> cells;
        std::stringstream cellStream(line);
        for (std::string cell; std::getline(cellStream, cell, ',');) cells.push_back(cell);
        rows.push_back(cells);
    }
    ASSERT_EQ(rows.size(), 7u); // header, 2 configurations x 3 budgets
    // More photons, less error: relMSE (column 8) falls from the first budget to the last.
    EXPECT_GT(std::stod(rows[1][8]), std::stod(rows[3][8])) << line;
    EXPECT_GT(fs::file_size(plot), 1000u);

    // A reference of another size is refused before any work.
    fs::path small = directory / "small-ref.exr";
    ppmcl::writeImage(Image(8, 8), small.string());
    Result refused = runPpmcl("bench " + tinyScene() + " --reference " + small.string());
    EXPECT_EQ(refused.exitCode, 2) << refused.output;
    EXPECT_NE(refused.output.find("expected 40x30"), std::string::npos) << refused.output;
}

TEST(Cli, BenchTimesTheRenderToATargetError) {
    fs::path directory = workDirectory(), reference = directory / "target-ref.exr", csv = directory / "target.csv";
    ASSERT_EQ(runPpmcl("render " + tinyScene() + " --photons 400k -o " + reference.string()).exitCode, 0);
    // A loose target is met, an impossible one is reported as not reached within the cap.
    Result r = runPpmcl("bench " + tinyScene() + " --reference " + reference.string() +
                        " --target 0.05 --photons 2M --compare no-skip=none,refit --csv " + csv.string());
    ASSERT_EQ(r.exitCode, 0) << r.output;
    std::ifstream in(csv);
    std::string header, line;
    std::getline(in, header);
    EXPECT_EQ(header, "configuration,target,photons_per_second,image_photons,image_seconds,roi_photons,roi_seconds");
    int rows = 0;
    while (std::getline(in, line)) {
        std::vector<std::string> cells;
        std::stringstream cellStream(line);
        for (std::string cell; std::getline(cellStream, cell, ',');) cells.push_back(cell);
        ASSERT_GE(cells.size(), 5u) << line;
        EXPECT_GT(std::stoll(cells[3]), 0) << line;       // photons when it was met
        EXPECT_LE(std::stoll(cells[3]), 2'000'000) << line;
        ++rows;
    }
    EXPECT_EQ(rows, 2);
    Result never = runPpmcl("bench " + tinyScene() + " --reference " + reference.string() + " --target 1e-12 --photons 100k");
    ASSERT_EQ(never.exitCode, 0) << never.output;
    EXPECT_NE(never.output.find("not reached"), std::string::npos) << never.output;
    Result bad = runPpmcl("bench " + tinyScene() + " --reference " + reference.string() + " --target -1");
    EXPECT_EQ(bad.exitCode, 2) << bad.output;
    EXPECT_NE(bad.output.find("--target"), std::string::npos) << bad.output;
}

TEST(Cli, TuneStoresTheBestBatchForRender) {
    fs::path cache = workDirectory() / "cache";
    fs::remove_all(cache);
    std::string environment = "XDG_CACHE_HOME=" + cache.string();
    Result r = runPpmcl("tune " + tinyScene() + " --batches 10k,40k --work-groups 0,16 --photons 80k --repeat 2", environment);
    ASSERT_EQ(r.exitCode, 0) << r.output;
    nlohmann::json stored = nlohmann::json::parse(std::ifstream(cache / "ppmcl" / "tuning.json"));
    ASSERT_EQ(stored.size(), 1u);
    uint64_t batch = stored.begin().value()["batch"].get<uint64_t>();
    EXPECT_TRUE(batch == 10000 || batch == 40000) << stored.dump();
    EXPECT_NE(runPpmcl("devices", environment).output.find("tuned: batch " + std::to_string(batch)), std::string::npos);
    Result render = runPpmcl("render " + tinyScene() + " -o " + (workDirectory() / "tuned.exr").string(), environment);
    EXPECT_NE(render.output.find("from " + (cache / "ppmcl" / "tuning.json").string()), std::string::npos) << render.output;
}

TEST(Cli, SnapshotsAppearWhileRenderingAndSigtermKeepsThem) {
    fs::path out = workDirectory() / "snapshots.exr";
    fs::remove(out);
    pid_t child = startPpmcl("render " + tinyScene() + " --photons 100G --batch 50k --snapshot-every 0.5s -o " + out.string() +
                             " --quiet");
    // A snapshot must appear while the render runs (it could not end on its own: 100G photons).
    int status = 0;
    ASSERT_TRUE(waitForFile(out, child, &status)) << "the render ended or hung before its first snapshot";
    EXPECT_EQ(waitpid(child, &status, WNOHANG), 0) << "the render is still running while its snapshots appear";
    kill(child, SIGTERM);
    waitpid(child, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 130);
    EXPECT_GT(readImage(out.string()).width, 0);
}
