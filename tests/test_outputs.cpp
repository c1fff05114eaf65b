// What ppmcl's commands leave on the disk when writing fails or they are stopped: the old
// files intact, no temporaries, every failure said and in the exit code, outputs checked
// before the work, and what was measured kept.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "film/image.h"
#include "ppmcl_process.h"
#include "scratch_files.h"
#include "small_filesystem.h"
#include "util/atomic_file.h"

using ppmcl::testing::contents;
using ppmcl::testing::Finished;
using ppmcl::testing::freshDirectory;
using ppmcl::testing::PpmclProcess;
using ppmcl::testing::runPpmcl;
using ppmcl::testing::SmallFilesystem;
namespace fs = std::filesystem;

namespace {

// A lit floor under a mirror ball, 32x24: a render of 20k photons takes a fraction of a second.
std::string writeScene(const fs::path& directory) {
    fs::path path = directory / "scene.json";
    std::ofstream(path) << R"({
      "camera": {"eye": [0,2,6], "look_at": [0,0.5,0], "fov_y": 45, "width": 32, "height": 24},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.7,0.7,0.7]}, "mirror": {"type": "mirror"}},
      "shapes": [{"type": "sphere", "center": [0,0.8,0], "radius": 0.8, "material": "mirror"},
                 {"type": "quad", "corner": [-6,0,-6], "edge1": [0,0,12], "edge2": [12,0,0], "material": "floor"}],
      "lights": [{"type": "point", "position": [3,5,2], "intensity": [80,80,80]}],
      "render": {"photons": 20000, "batch": 10000}
    })";
    return path.string();
}

// Every name in `directory` other than the ones given: temporaries, *.partial files.
std::vector<std::string> strayFiles(const fs::path& directory, const std::vector<std::string>& expected) {
    std::vector<std::string> stray;
    for (const auto& entry : fs::directory_iterator(directory)) {
        std::string name = entry.path().filename().string();
        if (std::find(expected.begin(), expected.end(), name) == expected.end()) stray.push_back(name);
    }
    return stray;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

} // namespace

TEST(Outputs, AFullFilesystemFailsTheRenderAndKeepsThePreviousFiles) {
    SmallFilesystem disk("render");
    if (!disk.mounted()) GTEST_SKIP() << disk.whyNot();
    fs::path work = freshDirectory("outputs-full"), good = work / "good.png";
    std::string scene = writeScene(work);
    ASSERT_EQ(runPpmcl("render " + scene + " -o " + good.string() + " --quiet").exitCode, 0);
    fs::path png = disk.path() / "out.png", stats = disk.path() / "stats.json";
    fs::copy_file(good, png);
    std::ofstream(stats) << "{\"previous\": true}\n";
    ASSERT_TRUE(disk.fill());

    Finished r = runPpmcl("render " + scene + " -o " + png.string() + " --stats-json " + stats.string() + " --quiet");
    EXPECT_EQ(r.exitCode, 4) << r.output; // an output could not be written (README, "Exit codes")
    EXPECT_TRUE(contains(r.output, png.string() + ": cannot write: No space left on device")) << r.output;
    EXPECT_TRUE(contains(r.output, stats.string() + ": cannot write: No space left on device")) << r.output;
    EXPECT_FALSE(contains(r.output, "wrote:")) << r.output;
    EXPECT_EQ(contents(png), contents(good));
    EXPECT_EQ(contents(stats), "{\"previous\": true}\n");
    EXPECT_EQ(strayFiles(disk.path(), {"out.png", "stats.json", "filler"}), std::vector<std::string>{});
}

TEST(Outputs, TuneOnAFullFilesystemKeepsEveryStoredDevice) {
    SmallFilesystem disk("tune");
    if (!disk.mounted()) GTEST_SKIP() << disk.whyNot();
    fs::path work = freshDirectory("outputs-tune-full"), cache = disk.path() / "ppmcl" / "tuning.json";
    fs::create_directories(cache.parent_path());
    std::string stored = R"({"Another device": {"batch": 65536, "work_group": 64, "photons_per_second": 1e6, "scene": "x"}})";
    std::ofstream(cache) << stored;
    ASSERT_TRUE(disk.fill());
    Finished r = runPpmcl("tune " + writeScene(work) + " --batches 10k --work-groups 0 --photons 20k --repeat 1",
                          "XDG_CACHE_HOME=" + disk.path().string());
    EXPECT_EQ(r.exitCode, 4) << r.output; // an output could not be written (README, "Exit codes")
    EXPECT_TRUE(contains(r.output, "not stored")) << r.output;
    EXPECT_FALSE(contains(r.output, "stored in")) << r.output;
    EXPECT_TRUE(contains(r.output, cache.string() + ": cannot write: No space left on device")) << r.output;
    EXPECT_EQ(contents(cache), stored);
}

TEST(Outputs, AFailedSnapshotIsReportedAndTheRenderGoesOn) {
    SmallFilesystem disk("snapshot", "256k");
    if (!disk.mounted()) GTEST_SKIP() << disk.whyNot();
    fs::path work = freshDirectory("outputs-snapshot"), out = disk.path() / "progress.exr";
    ASSERT_TRUE(disk.fill());
    // --time only bounds a regression that never reports the failure (0-byte files, as before).
    PpmclProcess render("render " + writeScene(work) + " --photons 100G --time 60s --batch 10k --snapshot-every 0.01s -o " +
                        out.string() + " --quiet");
    ASSERT_TRUE(render.waitForLine("snapshot not written, the render goes on")) << render.finish().output;
    disk.empty(); // room again: the render, still going, can write the final image
    render.signal(SIGINT);
    Finished r = render.finish();
    EXPECT_EQ(r.exitCode, 130) << r.output;
    EXPECT_TRUE(contains(r.output, "No space left on device")) << r.output;
    EXPECT_TRUE(contains(r.output, "snapshot write(s) failed")) << r.output;
    auto image = OIIO::ImageInput::open(out.string());
    ASSERT_TRUE(image) << r.output;
    EXPECT_GT(std::stoll(image->spec().get_string_attribute("ppmcl:photons_emitted", "0")), 0);
}

TEST(Outputs, StatsJsonNamingAnImageOrTheSceneIsRefusedBeforeTheWork) {
    fs::path work = freshDirectory("outputs-same");
    std::string scene = writeScene(work), sceneText = contents(scene);
    fs::path image = work / "out.png";
    std::ofstream(image) << "an image";
    for (const std::string& stats : {image.string(), (work / "." / "out.png").string(), scene}) {
        Finished r = runPpmcl("render " + scene + " -o " + image.string() + " --stats-json " + stats);
        EXPECT_EQ(r.exitCode, 2) << r.output;
        EXPECT_TRUE(contains(r.output, "--stats-json " + stats + ": the same file as")) << r.output;
        EXPECT_FALSE(contains(r.output, "photons emitted")) << "refused after the render: " << r.output;
    }
    EXPECT_EQ(contents(image), "an image");
    EXPECT_EQ(contents(scene), sceneText);
}

TEST(Outputs, DirectoriesAsOutputsAreRefusedBeforeTheWork) {
    fs::path work = freshDirectory("outputs-directories"), reference = work / "reference.exr";
    std::string scene = writeScene(work);
    ppmcl::writeImage(ppmcl::Image(32, 24), reference.string());
    fs::create_directories(work / "taken.exr");
    fs::create_directories(work / "taken.json");
    fs::create_directories(work / "taken.csv");
    struct Case {
        std::string arguments, refused;
    };
    for (const Case& c : {Case{"render " + scene + " -o " + (work / "taken.exr").string(), "taken.exr"},
                          Case{"render " + scene + " -o " + (work / "x.exr").string() + " --stats-json " + (work / "taken.json").string(),
                               "taken.json"},
                          Case{"bench " + scene + " --reference " + reference.string() + " --csv " + (work / "taken.csv").string(),
                               "taken.csv"}}) {
        Finished r = runPpmcl(c.arguments);
        EXPECT_EQ(r.exitCode, 2) << c.arguments << ": " << r.output;
        EXPECT_TRUE(contains(r.output, c.refused + ": is a directory")) << r.output;
        EXPECT_FALSE(contains(r.output, "Success")) << r.output;
    }
    EXPECT_EQ(strayFiles(work, {"scene.json", "reference.exr", "taken.exr", "taken.json", "taken.csv"}), std::vector<std::string>{});
}

TEST(Outputs, TheLongestFileNamesAreWritten) {
    fs::path work = freshDirectory("outputs-long");
    std::string stem(251, 'n');
    fs::path png = work / (stem + ".png"), exr = work / (stem + ".exr"), stats = work / (std::string(250, 's') + ".json");
    Finished r = runPpmcl("render " + writeScene(work) + " -o " + png.string() + " -o " + exr.string() + " --stats-json " +
                          stats.string() + " --quiet");
    EXPECT_EQ(r.exitCode, 0) << r.output;
    EXPECT_GT(fs::file_size(png), 0u);
    EXPECT_GT(fs::file_size(exr), 0u);
    EXPECT_EQ(nlohmann::json::parse(contents(stats))["photons_emitted"], 20000);
}

TEST(Outputs, TheNextRenderRemovesTheTemporaryOfAKilledOne) {
    fs::path work = freshDirectory("outputs-killed"), out = work / "out.exr";
    std::string scene = writeScene(work);
    // Killed in the middle of writing, as by SIGKILL during a snapshot.
    pid_t child = fork();
    if (child == 0) {
        ppmcl::AtomicFile file(out.string());
        file.write("half an image");
        raise(SIGKILL);
    }
    int status = 0;
    waitpid(child, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status));
    ASSERT_EQ(strayFiles(work, {"scene.json"}).size(), 1u) << "the killed writer left its temporary";
    Finished r = runPpmcl("render " + scene + " -o " + out.string() + " --quiet");
    EXPECT_EQ(r.exitCode, 0) << r.output;
    EXPECT_EQ(strayFiles(work, {"scene.json", "out.exr"}), std::vector<std::string>{});
}

TEST(Outputs, AnInterruptedBenchWritesWhatWasMeasured) {
    fs::path work = freshDirectory("outputs-bench-stop"), reference = work / "reference.exr", csv = work / "bench.csv";
    std::string scene = writeScene(work);
    ASSERT_EQ(runPpmcl("render " + scene + " --photons 100k -o " + reference.string() + " --quiet").exitCode, 0);
    // The signal comes while the second budget is being rendered, long before it is reached.
    PpmclProcess bench("bench " + scene + " --reference " + reference.string() + " --time 0.05s,60s --csv " + csv.string());
    ASSERT_TRUE(bench.waitForLine("bench: default, repeat 1/1:")) << bench.finish().output;
    bench.signal(SIGINT);
    Finished r = bench.finish();
    EXPECT_EQ(r.exitCode, 130) << r.output;
    EXPECT_TRUE(contains(r.output, "stopped by signal 2")) << r.output;
    std::ifstream in(csv);
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    ASSERT_EQ(lines.size(), 2u) << r.output; // the header and the one budget reached
    EXPECT_EQ(lines[1].rfind("\"default\",0.05,", 0), 0u) << lines[1];
}

TEST(Outputs, AnInterruptedTuneSaysItStoredNothing) {
    fs::path work = freshDirectory("outputs-tune-stop"), cache = work / "cache";
    // Far more configurations than run before the signal arrives: the same batch, many times.
    std::string batches = "10k";
    for (int i = 0; i < 200; ++i) batches += ",10k";
    PpmclProcess tune("tune " + writeScene(work) + " --batches " + batches + " --work-groups 0 --photons 20k --repeat 1 --budget 1h",
                      "XDG_CACHE_HOME=" + cache.string());
    ASSERT_TRUE(tune.waitForLine("tune: batch 10.0k, work-group driver, run 1/1:")) << tune.finish().output;
    tune.signal(SIGINT);
    Finished r = tune.finish();
    EXPECT_EQ(r.exitCode, 130) << r.output;
    EXPECT_TRUE(contains(r.output, "stopped by signal 2")) << r.output;
    EXPECT_TRUE(contains(r.output, "nothing stored in " + (cache / "ppmcl" / "tuning.json").string())) << r.output;
    EXPECT_TRUE(contains(r.output, "the best measured: batch 10.0k")) << r.output;
    EXPECT_FALSE(fs::exists(cache / "ppmcl" / "tuning.json"));
}
