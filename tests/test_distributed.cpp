// One render over several devices (render --device 0,1) and several processes (mpirun):
// the batch rule's sums add exactly, so the image equals the single-device image within float
// rounding; the per-photon rule converges to it. PoCL shows this machine's CPU as two devices
// with POCL_DEVICES="pthread pthread".
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>
#include <numeric>
#include <thread>

#include "cli_runner.h"
#include "film/image.h"
#include "film/metrics.h"
#include "render/batch_exchange.h"
#include "scene/scene_bytes.h"
#include "scene/scene_loader.h"
#include "scratch_files.h"

using namespace ppmcl;
using ppmcl::testing::Finished;
using ppmcl::testing::freshDirectory;
using ppmcl::testing::PpmclProcess;
using ppmcl::testing::runPpmcl;
namespace fs = std::filesystem;

namespace {

// Two PoCL devices of one thread each: one thread runs its work-groups in one order, so a
// difference between two images is the devices', not the threads' (as test_farm_parts).
constexpr const char* kTwoDevices = "POCL_DEVICES='pthread pthread' POCL_MAX_PTHREAD_COUNT=1";

std::string glassScene(const fs::path& directory) {
    nlohmann::json scene = nlohmann::json::parse(ppmcl::testing::tinySceneText());
    scene["camera"]["width"] = 64;
    scene["camera"]["height"] = 48;
    scene["render"] = {{"photons", 60000}, {"batch", 10000}};
    fs::path path = directory / "glass.json";
    std::ofstream(path) << scene.dump();
    return path.string();
}

Image render(const std::string& arguments, const fs::path& output, const std::string& environment = kTwoDevices,
             const std::string& launcher = "") {
    Finished r = PpmclProcess("render " + arguments + " --quiet -o " + output.string(), environment, launcher).finish();
    EXPECT_EQ(r.exitCode, 0) << r.output;
    return readImage(output.string());
}

// The largest difference of two images, relative to the brightest value of the first.
double largestDifference(const Image& a, const Image& b) {
    EXPECT_EQ(a.rgb.size(), b.rgb.size());
    double brightest = 0, largest = 0;
    for (size_t i = 0; i < a.rgb.size() && i < b.rgb.size(); ++i) {
        brightest = std::max(brightest, double(a.rgb[i]));
        largest = std::max(largest, std::fabs(double(a.rgb[i]) - double(b.rgb[i])));
    }
    return brightest > 0 ? largest / brightest : largest;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// The auxiliary layers (--aov) of two EXR files, the channels after R, G, B: each pixel's
// paths are traced by one device or another, so the sums are equal but for rounding.
void expectSameLayers(const fs::path& a, const fs::path& b, const std::string& what) {
    auto layers = [](const fs::path& path) {
        auto input = OIIO::ImageInput::open(path.string());
        EXPECT_TRUE(input) << path;
        if (!input) return std::vector<float>{};
        const OIIO::ImageSpec& spec = input->spec();
        std::vector<float> all(size_t(spec.width) * spec.height * spec.nchannels), extra;
        input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data());
        for (size_t i = 0; i < all.size(); ++i)
            if (int(i % size_t(spec.nchannels)) >= 3) extra.push_back(all[i]);
        return extra;
    };
    std::vector<float> first = layers(a), second = layers(b);
    ASSERT_EQ(first.size(), second.size()) << what;
    ASSERT_FALSE(first.empty()) << what << ": no auxiliary layers";
    for (size_t i = 0; i < first.size(); ++i)
        ASSERT_NEAR(first[i], second[i], 1e-5 * (1 + std::fabs(first[i]))) << what << ": value " << i;
}

} // namespace

TEST(SplitByWeight, SharesAddUpAndFollowTheWeights) {
    for (uint64_t total : {uint64_t(0), uint64_t(1), uint64_t(7), uint64_t(1000003), uint64_t(1) << 40}) {
        for (const std::vector<double>& weights : std::vector<std::vector<double>>{{1}, {1, 1}, {3, 1}, {2.5, 0.5, 7}}) {
            std::vector<uint64_t> shares = splitByWeight(total, weights);
            ASSERT_EQ(shares.size(), weights.size());
            EXPECT_EQ(std::accumulate(shares.begin(), shares.end(), uint64_t(0)), total);
            double sum = std::accumulate(weights.begin(), weights.end(), 0.0);
            for (size_t i = 0; i < shares.size(); ++i) EXPECT_NEAR(double(shares[i]), double(total) * weights[i] / sum, 1.0);
        }
    }
    // A device not measured yet (weight 0): equal shares for all until every one is.
    EXPECT_EQ(splitByWeight(10, {5.0, 0.0}), (std::vector<uint64_t>{5, 5}));
    EXPECT_EQ(splitByWeight(3, {1.0, 1.0}), (std::vector<uint64_t>{2, 1})); // ties: the lower index
}

TEST(SceneBytes, AnInstancedTexturedSceneSurvivesTheTrip) {
    for (const char* name : {"ring-field.json", "textured-floor.json", "cornell-box.json"}) {
        Scene scene = loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/" + name);
        std::vector<unsigned char> bytes = sceneToBytes(scene);
        Scene back = sceneFromBytes(bytes);
        // (Not byte for byte: the padding inside the settings' struct is whatever it was.)
        EXPECT_EQ(sceneToBytes(back).size(), bytes.size()) << name;
        auto sameBytes = [](const auto& a, const auto& b) {
            return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
        };
        EXPECT_TRUE(sameBytes(back.primitives, scene.primitives)) << name;
        EXPECT_TRUE(sameBytes(back.texels, scene.texels)) << name;
        EXPECT_TRUE(sameBytes(back.lights, scene.lights)) << name;
        EXPECT_EQ(back.boundsHi, scene.boundsHi);
        EXPECT_EQ(back.path, scene.path);
        EXPECT_EQ(back.primitives.size(), scene.primitives.size());
        EXPECT_EQ(back.instancedMeshes.size(), scene.instancedMeshes.size());
        EXPECT_EQ(back.texels.size(), scene.texels.size());
        EXPECT_EQ(back.materialNames, scene.materialNames);
        EXPECT_EQ(back.render.photons, scene.render.photons);
        EXPECT_EQ(back.camera.width, scene.camera.width);
        // Cut short, it is refused, not read past its end.
        bytes.resize(bytes.size() / 2);
        EXPECT_THROW(sceneFromBytes(bytes), std::runtime_error) << name;
    }
}

TEST(SeveralDevices, TheBatchRuleGivesTheOneDeviceImage) {
    fs::path directory = freshDirectory("devices-batch");
    std::string scene = glassScene(directory);
    for (const char* eye : {"stochastic", "fixed"}) {
        std::string flags = scene + " --update batch --aov albedo,depth --eye " + eye;
        Image one = render(flags + " --device 0", directory / "one.exr");
        Image two = render(flags + " --device 0,1", directory / "two.exr");
        Image all = render(flags + " --device all", directory / "all.exr");
        expectSameLayers(directory / "one.exr", directory / "two.exr", eye);
        // Equal within float rounding: the batch sums are added in double before the shrink.
        EXPECT_LT(largestDifference(one, two), 1e-5) << eye;
        EXPECT_LT(largestDifference(one, all), 1e-5) << eye;
        EXPECT_LT(compareImages(two, one).relMse, 1e-10) << eye;
    }
}

TEST(SeveralDevices, ThePerPhotonRuleConvergesToTheOneDeviceImage) {
    fs::path directory = freshDirectory("devices-per-photon");
    std::string scene = glassScene(directory);
    Image one = render(scene + " --device 0", directory / "one.exr");
    Image two = render(scene + " --device 0,1", directory / "two.exr");
    Image otherSeed = render(scene + " --device 0 --seed 2", directory / "seed.exr");
    // Not equal (each device counts its own photons within a batch), but closer to the one-device
    // image than that image is to itself with other random numbers.
    double devices = compareImages(two, one).relMse, noise = compareImages(otherSeed, one).relMse;
    EXPECT_GT(devices, 0.0);
    EXPECT_LT(devices, noise / 4) << "two devices " << devices << ", another seed " << noise;
}

TEST(SeveralDevices, TheFiguresSayHowManyDevicesTookPart) {
    fs::path directory = freshDirectory("devices-figures");
    std::string scene = glassScene(directory);
    fs::path stats = directory / "stats.json";
    Finished r = runPpmcl("render " + scene + " --device 0,1 --quiet -o " + (directory / "a.exr").string() +
                              " --stats-json " + stats.string(), kTwoDevices);
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_TRUE(contains(r.output, "batch sums merged:")) << r.output;
    nlohmann::json figures = nlohmann::json::parse(std::ifstream(stats));
    EXPECT_EQ(figures["devices"], 2);
    EXPECT_EQ(figures["processes"], 1);
    EXPECT_EQ(figures["photons_emitted"], 60000);
    EXPECT_TRUE(contains(figures["device"].get<std::string>(), " + ")) << figures["device"];
}

TEST(SeveralDevices, BadListsAreRefusedByName) {
    fs::path directory = freshDirectory("devices-bad");
    std::string scene = glassScene(directory);
    fs::path output = directory / "never.exr";
    struct Case {
        std::string device, expected;
    } cases[] = {{"0,0", "named twice"}, {"0,", "empty entry"}, {"0,7", "expected an index from 0 to 1"}};
    for (const Case& c : cases) {
        Finished r = runPpmcl("render " + scene + " --device " + c.device + " -o " + output.string(), kTwoDevices);
        EXPECT_EQ(r.exitCode, 2) << c.device << ": " << r.output;
        EXPECT_TRUE(contains(r.output, "--device " + c.device)) << r.output;
        EXPECT_TRUE(contains(r.output, c.expected)) << r.output;
        EXPECT_FALSE(fs::exists(output));
    }
    // Commands that run on one device say so, for the flag and for $PPMCL_DEVICE.
    Finished info = runPpmcl("info " + scene + " --device 0,1", kTwoDevices);
    EXPECT_EQ(info.exitCode, 2) << info.output;
    EXPECT_TRUE(contains(info.output, "runs on one device")) << info.output;
    Finished environment = runPpmcl("info " + scene, std::string(kTwoDevices) + " PPMCL_DEVICE=all");
    EXPECT_EQ(environment.exitCode, 2) << environment.output;
    EXPECT_TRUE(contains(environment.output, "PPMCL_DEVICE=all")) << environment.output;
}

TEST(SeveralProcesses, DevicesSaysWhetherThisBuildHasMpi) {
    Finished r = runPpmcl("devices");
    EXPECT_EQ(r.exitCode, 0) << r.output;
#ifdef PPMCL_MPIEXEC
    const char* expected = "several processes (mpirun, srun): built with MPI";
#else
    const char* expected = "several processes (mpirun, srun): not built";
#endif
    EXPECT_TRUE(contains(r.output, expected)) << r.output;
}

#ifdef PPMCL_MPIEXEC
namespace {

// Open MPI refuses root without these; --oversubscribe lets 2 processes share 2 cores with
// whatever else runs.
std::string mpirun(int processes) {
    // --timeout: a hang would fail the test, not stall the suite.
    return std::string(PPMCL_MPIEXEC) + " --allow-run-as-root --oversubscribe --timeout 120 -n " + std::to_string(processes);
}

// The pid of the process of `rank` that mpirun `launcher` started (0 while there is none).
pid_t rankProcess(pid_t launcher, int rank) {
    for (const auto& entry : fs::directory_iterator("/proc")) {
        std::string name = entry.path().filename().string();
        if (name.find_first_not_of("0123456789") != std::string::npos) continue;
        std::ifstream stat(entry.path() / "stat");
        std::string pid, command, state;
        pid_t parent = 0;
        if (!(stat >> pid >> command >> state >> parent) || parent != launcher) continue;
        std::ifstream environ(entry.path() / "environ");
        std::string variable;
        while (std::getline(environ, variable, '\0'))
            if (variable == "OMPI_COMM_WORLD_RANK=" + std::to_string(rank)) return pid_t(std::stoi(pid));
    }
    return 0;
}

bool waitFor(const std::function<bool()>& condition, double seconds) {
    auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
        if (condition()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return condition();
}

constexpr const char* kOneThread = "POCL_MAX_PTHREAD_COUNT=1";

} // namespace

TEST(SeveralProcesses, TwoProcessesGiveTheOneProcessImage) {
    fs::path directory = freshDirectory("mpi-equal");
    std::string scene = glassScene(directory);
    for (const char* eye : {"stochastic", "fixed"}) {
        std::string flags = scene + " --update batch --aov albedo,normal --eye " + eye;
        Image one = render(flags, directory / "one.exr", kOneThread);
        Image two = render(flags, directory / "two.exr", kOneThread, mpirun(2));
        expectSameLayers(directory / "one.exr", directory / "two.exr", eye);
        EXPECT_LT(largestDifference(one, two), 1e-5) << eye;
        EXPECT_LT(compareImages(two, one).relMse, 1e-10) << eye;
    }
}

TEST(SeveralProcesses, RankZeroWritesTheFiguresOfAll) {
    fs::path directory = freshDirectory("mpi-figures");
    std::string scene = glassScene(directory);
    fs::path stats = directory / "stats.json";
    Finished r = PpmclProcess("render " + scene + " --quiet -o " + (directory / "a.exr").string() + " --stats-json " +
                                  stats.string(), kOneThread, mpirun(2)).finish();
    ASSERT_EQ(r.exitCode, 0) << r.output;
    nlohmann::json figures = nlohmann::json::parse(std::ifstream(stats));
    EXPECT_EQ(figures["processes"], 2);
    EXPECT_EQ(figures["photons_emitted"], 60000);
    EXPECT_GT(figures["bytes_exchanged"].get<uint64_t>(), 0u);
    // One process printed the figures and wrote the image.
    auto occurrences = [&](const std::string& text) {
        size_t count = 0;
        for (size_t at = r.output.find(text); at != std::string::npos; at = r.output.find(text, at + 1)) ++count;
        return count;
    };
    EXPECT_EQ(occurrences("photons emitted:"), 1u) << r.output;
    EXPECT_EQ(occurrences("wrote:"), 1u) << r.output;
    EXPECT_TRUE(contains(r.output, "2 process(es)")) << r.output;
}

// Two processes rendering for long, with snapshots; the process of `rank` gets signalNumber once the first
// snapshot is there. Returns how the run ended and how many seconds after the signal.
struct Interrupted {
    Finished finished;
    double seconds;
};

Interrupted interruptRender(const fs::path& output, int rank, int signalNumber) {
    fs::path directory = output.parent_path();
    PpmclProcess run("render " + glassScene(directory) + " --photons 1G --time 120s --snapshot-every 0.2s --quiet -o " +
                         output.string(), kOneThread, mpirun(2));
    EXPECT_TRUE(waitFor([&] { return fs::exists(output); }, 60)) << "no snapshot";
    pid_t process = rankProcess(run.pid(), rank);
    EXPECT_GT(process, 0);
    auto signalled = std::chrono::steady_clock::now();
    if (process > 0) kill(process, signalNumber);
    Finished finished = run.finish();
    return {finished, std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count()};
}

TEST(SeveralProcesses, ASignalToRankZeroStopsEveryProcessAfterTheSameBatch) {
    fs::path output = freshDirectory("mpi-signal") / "stopped.exr";
    auto [r, seconds] = interruptRender(output, 0, SIGTERM);
    EXPECT_EQ(r.exitCode, 130) << r.output;
    EXPECT_TRUE(contains(r.output, "stopped by signal 15")) << r.output;
    EXPECT_LT(seconds, 20.0);
    std::map<std::string, std::string> attributes;
    Image image = readImage(output.string(), &attributes);
    uint64_t photons = std::stoull(attributes.at("ppmcl:photons_emitted"));
    EXPECT_GT(photons, 0u);
    EXPECT_LT(photons, uint64_t(1) << 30);
    for (float v : image.rgb) ASSERT_TRUE(std::isfinite(v));
}

TEST(SeveralProcesses, ARankThatDiesEndsTheRunAndKeepsTheSnapshot) {
    fs::path output = freshDirectory("mpi-dies") / "kept.exr";
    auto [r, seconds] = interruptRender(output, 1, SIGKILL);
    EXPECT_NE(r.exitCode, 0) << r.output;
    EXPECT_LT(seconds, 20.0) << r.output;
    // mpirun names the process that died.
    EXPECT_TRUE(contains(r.output, "signal 9") || contains(r.output, "Killed")) << r.output;
    Image image = readImage(output.string());
    EXPECT_EQ(image.width, 64);
    for (float v : image.rgb) ASSERT_TRUE(std::isfinite(v));
}

#else

TEST(SeveralProcesses, ABuildWithoutMpiRefusesToRenderOncePerProcess) {
    fs::path directory = freshDirectory("no-mpi");
    std::string scene = glassScene(directory);
    fs::path output = directory / "never.exr";
    Finished r = runPpmcl("render " + scene + " -o " + output.string(), "OMPI_COMM_WORLD_SIZE=2");
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_TRUE(contains(r.output, "built without MPI")) << r.output;
    EXPECT_FALSE(fs::exists(output));
}

#endif
