// Choices that tune, a flag or a damaged cache can make must never crash a render: work-groups
// too large for a kernel's private memory, program-cache entries that are truncated, foreign or
// not files, and buffers the host cannot give.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "film/image.h"
#include "film/metrics.h"

namespace fs = std::filesystem;

namespace {

struct Outcome {
    int status; // the exit code, or 128 + the signal as a shell reports it (139: SIGSEGV)
    std::string output;
};

// `command` by /bin/sh with ppmcl's cache in `cache`; "ppmcl" in it is the binary under test.
Outcome runShell(const std::string& command, const fs::path& cache) {
    std::string line = "XDG_CACHE_HOME=" + cache.string() + " PPMCL=" + PPMCL_BINARY + " sh -c '" + command + "' 2>&1";
    FILE* pipe = popen(line.c_str(), "r");
    std::string output;
    std::array<char, 4096> buffer;
    while (size_t n = fread(buffer.data(), 1, buffer.size(), pipe)) output.append(buffer.data(), n);
    int status = pclose(pipe);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), output};
}

Outcome runPpmcl(const std::string& arguments, const fs::path& cache) {
    return runShell("exec \"$PPMCL\" " + arguments, cache);
}

// A fresh directory for one test.
fs::path scratch(const std::string& name) {
    fs::path directory = fs::path(::testing::TempDir()) / ("ppmcl-robustness-" + name);
    fs::remove_all(directory);
    fs::create_directories(directory);
    return directory;
}

// Five diffuse walls around a mirror and a glass ball: eye rays branch, so the eye stack
// (EYE_STACK_SIZE rays per work-item) lives in memory, and PoCL keeps a work-group's worth of
// it on one worker thread's stack.
std::string mirrorBox(const fs::path& directory, int size, int maxDepth) {
    nlohmann::json scene = nlohmann::json::parse(R"({
      "camera": {"eye": [0, 1, 3.5], "look_at": [0, 1, 0], "fov_y": 45, "width": 64, "height": 64},
      "materials": {"white": {"type": "diffuse", "albedo": [0.7, 0.7, 0.7]},
                    "red": {"type": "diffuse", "albedo": [0.7, 0.2, 0.2]},
                    "mirror": {"type": "mirror"}, "glass": {"type": "glass"}},
      "shapes": [
        {"type": "quad", "corner": [-1, 0, -1], "edge1": [0, 0, 2], "edge2": [2, 0, 0], "material": "white"},
        {"type": "quad", "corner": [-1, 2, -1], "edge1": [2, 0, 0], "edge2": [0, 0, 2], "material": "white"},
        {"type": "quad", "corner": [-1, 0, -1], "edge1": [2, 0, 0], "edge2": [0, 2, 0], "material": "mirror"},
        {"type": "quad", "corner": [-1, 0, -1], "edge1": [0, 2, 0], "edge2": [0, 0, 2], "material": "red"},
        {"type": "quad", "corner": [1, 0, -1], "edge1": [0, 0, 2], "edge2": [0, 2, 0], "material": "white"},
        {"type": "sphere", "center": [0, 0.5, 0], "radius": 0.4, "material": "glass"}
      ],
      "lights": [{"type": "point", "position": [0, 1.8, 0], "intensity": [10, 10, 10]}],
      "render": {"photons": 20000, "batch": 10000}
    })");
    scene["camera"]["width"] = size;
    scene["camera"]["height"] = size;
    scene["render"]["max_depth"] = maxDepth;
    fs::path path = directory / ("box-" + std::to_string(size) + "-" + std::to_string(maxDepth) + ".json");
    std::ofstream(path) << scene.dump();
    return path.string();
}

// Of 4 x 4 block means: two renders of one scene differ by about 3e-5 (the order of the
// per-photon updates varies), the program of --direct photons by about 2e-3.
double blockRelMse(const fs::path& image, const fs::path& reference) {
    return ppmcl::compareImages(ppmcl::blockMeans(ppmcl::readImage(image.string()), 4),
                                ppmcl::blockMeans(ppmcl::readImage(reference.string()), 4))
        .relMse;
}
constexpr double SameImage = 3e-4;

size_t occurrences(const std::string& text, const std::string& part) {
    size_t count = 0;
    for (size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++count;
    return count;
}

// 128 x 128 pixels: PoCL then picks 4096 work-items per group, whose 2 KiB eye stacks
// (max_depth 20) overflowed its 8 MiB worker stack (exit 139 before the work-group bound).
TEST(WorkGroups, DriversChoiceRendersDeepEyeStacks) {
    fs::path directory = scratch("driver-choice");
    fs::path out = directory / "box.exr";
    Outcome r = runPpmcl("render " + mirrorBox(directory, 128, 20) + " --work-group 0 -o " + out.string(), directory / "cache");
    ASSERT_EQ(r.status, 0) << r.output;
    ppmcl::Image image = ppmcl::readImage(out.string());
    double sum = 0;
    for (float v : image.rgb) sum += v;
    EXPECT_TRUE(std::isfinite(sum) && sum > 0) << sum;
}

TEST(WorkGroups, UnsafeFlagIsRefusedWithTheLimit) {
    fs::path directory = scratch("unsafe-flag");
    fs::path out = directory / "box.exr";
    Outcome r = runPpmcl("render " + mirrorBox(directory, 128, 20) + " --work-group 4096 -o " + out.string(), directory / "cache");
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("--work-group 4096: the eyePass kernel runs at most "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("stack"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("or 0 to let ppmcl choose"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
}

TEST(WorkGroups, TuneSkipsUnsafeSizesAndStoresOneThatRan) {
    fs::path directory = scratch("tune");
    Outcome r = runPpmcl("tune " + mirrorBox(directory, 128, 20) + " --batches 10k --work-groups 4096,64 --photons 20k --repeat 1",
                         directory / "cache");
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(occurrences(r.output, "# work-group 4096 skipped: "), 1u) << r.output;
    nlohmann::json stored = nlohmann::json::parse(std::ifstream(directory / "cache" / "ppmcl" / "tuning.json"));
    EXPECT_EQ(stored.begin().value()["work_group"].get<int>(), 64) << stored.dump();
}

// A size tuned on another scene (or by an older ppmcl) is lowered for this one, with a note.
TEST(WorkGroups, TunedSizeTooLargeForTheSceneIsClamped) {
    fs::path directory = scratch("tuned");
    std::string scene = mirrorBox(directory, 128, 20);
    Outcome devices = runPpmcl("devices", directory / "cache");
    std::string name = devices.output.substr(devices.output.find(": ") + 2, devices.output.find('\n') - devices.output.find(": ") - 2);
    fs::create_directories(directory / "cache" / "ppmcl");
    nlohmann::json tuning = {{name, {{"batch", 10000}, {"work_group", 4096}, {"photons_per_second", 1}, {"scene", "other"}}}};
    std::ofstream(directory / "cache" / "ppmcl" / "tuning.json") << tuning.dump();
    Outcome r = runPpmcl("render " + scene + " -o " + (directory / "box.exr").string(), directory / "cache");
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("work-group 4096 from"), std::string::npos) << r.output; // the tuning was used
    EXPECT_NE(r.output.find("is more than the eyePass kernel runs on"), std::string::npos) << r.output;
}

class ProgramCache : public ::testing::Test {
protected:
    void SetUp() override {
        directory = scratch(::testing::UnitTest::GetInstance()->current_test_info()->name());
        scene = mirrorBox(directory, 32, 10);
        cache = directory / "cache";
        ASSERT_EQ(render("reference.exr").status, 0);
        entry = onlyEntry();
    }

    Outcome render(const std::string& image, const std::string& flags = "") {
        return runPpmcl("render " + scene + " " + flags + " -o " + (directory / image).string(), cache);
    }

    fs::path onlyEntry() const {
        std::vector<fs::path> entries;
        for (const auto& e : fs::directory_iterator(cache / "ppmcl" / "programs")) entries.push_back(e.path());
        EXPECT_EQ(entries.size(), 1u);
        return entries.empty() ? fs::path() : entries[0];
    }

    // After the damage: the render is right, says so once, and leaves a good entry behind.
    void expectRebuilt() {
        Outcome r = render("again.exr");
        ASSERT_EQ(r.status, 0) << r.output;
        EXPECT_EQ(occurrences(r.output, "ppmcl: the program cache entry " + entry.string() + " is damaged ("), 1u) << r.output;
        EXPECT_EQ(occurrences(r.output, "rebuilding it"), 1u) << r.output;
        EXPECT_LT(blockRelMse(directory / "again.exr", directory / "reference.exr"), SameImage);
        Outcome after = render("after.exr");
        ASSERT_EQ(after.status, 0) << after.output;
        EXPECT_EQ(after.output.find("damaged"), std::string::npos) << after.output;
        EXPECT_LT(blockRelMse(directory / "after.exr", directory / "reference.exr"), SameImage);
    }

    void truncate(size_t bytes) {
        std::ifstream in(entry, std::ios::binary);
        std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        ASSERT_GT(content.size(), bytes);
        std::ofstream(entry, std::ios::binary | std::ios::trunc) << content.substr(0, bytes);
    }

    fs::path directory, cache, entry;
    std::string scene;
};

TEST_F(ProgramCache, EntryCutToHalfIsRebuilt) {
    truncate(fs::file_size(entry) / 2);
    expectRebuilt();
}

TEST_F(ProgramCache, EntryCutTo100BytesIsRebuilt) {
    truncate(100);
    expectRebuilt();
}

TEST_F(ProgramCache, DirectoryInPlaceOfAnEntryIsReplaced) {
    fs::remove(entry);
    fs::create_directories(entry / "inside");
    expectRebuilt();
}

// The program of other settings (photons do their own direct light: another image) under
// this key, as a copy or a rename would leave it.
TEST_F(ProgramCache, EntryOfAnotherKeyIsRebuilt) {
    fs::path original = directory / "original.bin";
    fs::rename(entry, original);
    ASSERT_EQ(render("photons.exr", "--direct photons").status, 0);
    fs::path foreign = onlyEntry();
    ASSERT_NE(foreign, entry);
    EXPECT_GT(blockRelMse(directory / "photons.exr", directory / "reference.exr"), SameImage); // the programs differ
    fs::copy_file(foreign, entry);
    expectRebuilt();
}

// PoCL allocates buffers at first use and asserts when that fails (exit 134 before the check):
// ppmcl checks the host's memory and `ulimit -v` first. 8192 x 8192 pixels need at least
// 4 GiB of HitPoints; the small scene shows the limit leaves room for ppmcl itself.
TEST(DeviceMemory, RenderBeyondTheAddressSpaceLimitIsRefusedWithSizes) {
    fs::path directory = scratch("memory");
    fs::path out = directory / "big.exr";
    Outcome small = runShell("ulimit -v 4000000 && exec \"$PPMCL\" render " + mirrorBox(directory, 32, 10) + " -o " +
                                 (directory / "small.exr").string(), directory / "cache");
    ASSERT_EQ(small.status, 0) << small.output;
    Outcome big = runShell("ulimit -v 4000000 && exec \"$PPMCL\" render " + mirrorBox(directory, 8192, 10) + " -o " + out.string(),
                           directory / "cache");
    EXPECT_EQ(big.status, 3) << big.output;
    EXPECT_NE(big.output.find("cannot allocate "), std::string::npos) << big.output;
    EXPECT_NE(big.output.find(" MiB for "), std::string::npos) << big.output;
    EXPECT_NE(big.output.find("ulimit -v"), std::string::npos) << big.output;
    EXPECT_NE(big.output.find("lower the resolution"), std::string::npos) << big.output;
    EXPECT_FALSE(fs::exists(out));
}

} // namespace
