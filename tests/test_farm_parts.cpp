// Render farms: `ppmcl render --part i/K` and `ppmcl merge` (host/cli/farm_part.h,
// host/cli/merge_command.cpp): the shares' random streams, the merge's weights, and every
// input the merge must refuse without writing anything.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli/farm_part.h"
#include "film/image.h"
#include "cli_runner.h"
#include "scratch_files.h"

using namespace ppmcl;
using ppmcl::testing::contents;
using ppmcl::testing::Finished;
using ppmcl::testing::freshDirectory;
using ppmcl::testing::runPpmcl;
namespace fs = std::filesystem;

namespace {

// The tests' glass ball on a floor under a point light (caustic photons), at 64x48:
// rendered in a fraction of a second.
nlohmann::json glassScene() {
    nlohmann::json scene = nlohmann::json::parse(ppmcl::testing::tinySceneText());
    scene["camera"]["width"] = 64;
    scene["camera"]["height"] = 48;
    scene["render"] = {{"photons", 30000}, {"batch", 5000}};
    return scene;
}

// A lone diffuse ball under a point light: no light can bounce, so no photon is traced and
// the image is the eye passes' alone (direct light by shadow rays, exact for a point light).
nlohmann::json loneBallScene() {
    return nlohmann::json::parse(R"({
      "camera": {"eye": [3,0,0], "look_at": [0,0,0], "fov_y": 40, "width": 64, "height": 48},
      "materials": {"white": {"type": "diffuse", "albedo": [0.8,0.8,0.8]}},
      "shapes": [{"type": "sphere", "center": [0,0,0], "radius": 1, "material": "white"}],
      "lights": [{"type": "point", "position": [0,4,0], "intensity": [10,10,10]}],
      "render": {"photons": 8000, "batch": 1000}
    })");
}

std::string writeScene(const fs::path& directory, const std::string& name, const nlohmann::json& scene) {
    fs::path path = directory / name;
    std::ofstream(path) << scene.dump();
    return path.string();
}

struct Rendered {
    Image image;
    std::map<std::string, std::string> attributes;
    uint64_t photons() const { return std::stoull(attributes.at("ppmcl:photons_emitted")); }
};

Rendered read(const fs::path& path) {
    Rendered r;
    r.image = readImage(path.string(), &r.attributes);
    return r;
}

// Renders `scene` with `flags` to `output`, which must succeed.
Rendered render(const std::string& scene, const fs::path& output, const std::string& flags,
                const std::string& environment = "") {
    Finished r = runPpmcl("render " + scene + " " + flags + " --quiet -o " + output.string(), environment);
    EXPECT_EQ(r.exitCode, 0) << r.output;
    return read(output);
}

// On several threads the order in which photons win their compare-exchanges, and so the
// float sums, differs from run to run; one PoCL thread runs the work-groups in one order, so
// that a difference between two images is theirs, not the threads'.
constexpr const char* kOneThread = "POCL_MAX_PTHREAD_COUNT=1";

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

size_t differingValues(const Image& a, const Image& b) {
    size_t count = 0;
    for (size_t i = 0; i < a.rgb.size(); ++i) count += a.rgb[i] != b.rgb[i];
    return count;
}

// Each merged value against sum(n_i v_i) / sum(n_i), in double: equal up to float rounding.
void expectPhotonWeightedMean(const Image& merged, const std::vector<const Rendered*>& parts) {
    uint64_t total = 0;
    for (const Rendered* part : parts) total += part->photons();
    ASSERT_EQ(merged.rgb.size(), parts[0]->image.rgb.size());
    for (size_t i = 0; i < merged.rgb.size(); ++i) {
        double sum = 0;
        for (const Rendered* part : parts) sum += double(part->photons()) * part->image.rgb[i];
        double expected = sum / double(total);
        ASSERT_NEAR(merged.rgb[i], expected, 1e-7 * std::fabs(expected) + 1e-30) << "value " << i;
    }
}

} // namespace

TEST(FarmParts, PhotonRangesCoverTheTotalOnceAndSampleNumbersStayApart) {
    for (uint64_t total : {uint64_t(10), uint64_t(4096), uint64_t(30001), uint64_t(1) << 50})
        for (uint32_t count : {1u, 3u, 7u, kMaxFarmParts}) {
            if (total < count) continue;
            uint64_t next = 0, largest = 0, smallest = UINT64_MAX;
            uint32_t previousSample = 0;
            for (uint32_t index = 1; index <= count; ++index) {
                RenderSettings s;
                s.photons = total;
                applyFarmPart({index, count}, s);
                ASSERT_EQ(s.firstPhoton, next) << index << "/" << count << " of " << total;
                next += s.photons;
                largest = std::max(largest, s.photons);
                smallest = std::min(smallest, s.photons);
                if (index > 1) ASSERT_GE(uint64_t(s.firstSample) - previousSample, uint64_t(1) << 20) << index << "/" << count;
                else ASSERT_EQ(s.firstSample, 0u);
                previousSample = s.firstSample;
            }
            EXPECT_EQ(next, total) << count;
            EXPECT_LE(largest - smallest, 1u) << count;
        }
    RenderSettings few;
    few.photons = 3;
    EXPECT_THROW(applyFarmPart({4, 4}, few), UsageError);
}

TEST(FarmParts, PartOneOfOneIsThePlainRenderBitForBit) {
    fs::path work = freshDirectory("farm-one");
    std::string scene = writeScene(work, "glass.json", glassScene());
    Rendered plain = render(scene, work / "plain.exr", "", kOneThread);
    Rendered whole = render(scene, work / "whole.exr", "--part 1/1", kOneThread);
    ASSERT_EQ(whole.image.rgb.size(), plain.image.rgb.size());
    EXPECT_EQ(differingValues(whole.image, plain.image), 0u);
    EXPECT_EQ(whole.photons(), 30000u);
    EXPECT_EQ(whole.attributes.at(part_keys::kPart), "1/1");
}

// The fixed eye pass through pixel centres and a point light's exact direct light leave the
// photons as the only random numbers: parts differ only if their photons do.
TEST(FarmParts, PartsTraceTheirOwnPhotons) {
    fs::path work = freshDirectory("farm-photons");
    std::string scene = writeScene(work, "glass.json", glassScene());
    Rendered first = render(scene, work / "p1.exr", "--eye fixed --part 1/2", kOneThread);
    Rendered second = render(scene, work / "p2.exr", "--eye fixed --part 2/2", kOneThread);
    Rendered again = render(scene, work / "p1-again.exr", "--eye fixed --part 1/2", kOneThread);
    EXPECT_EQ(first.photons(), 15000u);
    EXPECT_EQ(second.photons(), 15000u);
    EXPECT_EQ(differingValues(first.image, again.image), 0u);
    EXPECT_GT(differingValues(first.image, second.image), first.image.rgb.size() / 100);
    // 10 photons in 3 parts: 4, 3, 3.
    EXPECT_EQ(render(scene, work / "q1.exr", "--photons 10 --part 1/3").photons(), 4u);
    EXPECT_EQ(render(scene, work / "q3.exr", "--photons 10 --part 3/3").photons(), 3u);
}

// No photon is traced in the lone ball: parts differ only if their eye passes do (the
// anti-aliased silhouette).
TEST(FarmParts, PartsTraceTheirOwnEyePasses) {
    fs::path work = freshDirectory("farm-eye");
    std::string scene = writeScene(work, "ball.json", loneBallScene());
    Rendered first = render(scene, work / "p1.exr", "--part 1/2", kOneThread);
    Rendered second = render(scene, work / "p2.exr", "--part 2/2", kOneThread);
    Rendered again = render(scene, work / "p1-again.exr", "--part 1/2", kOneThread);
    EXPECT_EQ(differingValues(first.image, again.image), 0u);
    EXPECT_GT(differingValues(first.image, second.image), 20u);
}

// Under a sphere light the fixed eye pass's pixel centres leave the shadow rays' samples
// as the only random numbers: parts differ only if their samples do.
TEST(FarmParts, PartsTraceTheirOwnShadowSamples) {
    fs::path work = freshDirectory("farm-shadow");
    nlohmann::json scene = loneBallScene();
    scene["lights"] = nlohmann::json::parse(R"([{"type": "sphere", "center": [0,4,0], "radius": 1, "power": [400,400,400]}])");
    std::string path = writeScene(work, "ball.json", scene);
    Rendered first = render(path, work / "p1.exr", "--eye fixed --part 1/2", kOneThread);
    Rendered second = render(path, work / "p2.exr", "--eye fixed --part 2/2", kOneThread);
    Rendered again = render(path, work / "p1-again.exr", "--eye fixed --part 1/2", kOneThread);
    EXPECT_EQ(differingValues(first.image, again.image), 0u);
    EXPECT_GT(differingValues(first.image, second.image), first.image.rgb.size() / 10);
}

TEST(FarmParts, MergeIsThePhotonWeightedMeanOfTheParts) {
    fs::path work = freshDirectory("farm-merge");
    std::string scene = writeScene(work, "glass.json", glassScene());
    Rendered p1 = render(scene, work / "p1.exr", "--part 1/3");
    Rendered p2 = render(scene, work / "p2.exr", "--part 2/3");
    Rendered p3 = render(scene, work / "p3.exr", "--part 3/3");
    EXPECT_GT(differingValues(p1.image, p2.image), p1.image.rgb.size() / 100);

    Finished r = runPpmcl("merge " + (work / "p1.exr").string() + " " + (work / "p2.exr").string() + " -o " +
                          (work / "m12.exr").string());
    ASSERT_EQ(r.exitCode, 0) << r.output;
    Rendered m12 = read(work / "m12.exr");
    expectPhotonWeightedMean(m12.image, {&p1, &p2});
    EXPECT_EQ(m12.photons(), p1.photons() + p2.photons());
    EXPECT_EQ(m12.attributes.at(part_keys::kPart), "1,2/3");
    EXPECT_TRUE(contains(r.output, "note: part 3/3 is missing")) << r.output;

    // A merge of two parts weighs 2 against the third part's 1.
    r = runPpmcl("merge " + (work / "m12.exr").string() + " " + (work / "p3.exr").string() + " -o " +
                 (work / "all.exr").string());
    ASSERT_EQ(r.exitCode, 0) << r.output;
    Rendered all = read(work / "all.exr");
    expectPhotonWeightedMean(all.image, {&m12, &p3});
    EXPECT_EQ(all.photons(), 30000u);
    EXPECT_EQ(all.attributes.at(part_keys::kPart), "1,2,3/3");
    EXPECT_FALSE(contains(r.output, "missing")) << r.output;
}

TEST(FarmParts, BadPartIsRefusedNamingTheFlag) {
    fs::path work = freshDirectory("farm-flag");
    std::string scene = writeScene(work, "glass.json", glassScene());
    for (const char* text : {"0/3", "4/3", "a/b", "3", "1/0", "-1/3", "1/3x", "1/5000", "/", "\"\""}) {
        fs::path out = work / "out.exr";
        Finished r = runPpmcl("render " + scene + " --part " + text + " --quiet -o " + out.string());
        EXPECT_EQ(r.exitCode, 2) << text << ": " << r.output;
        EXPECT_TRUE(contains(r.output, "--part")) << text << ": " << r.output;
        EXPECT_TRUE(contains(r.output, "expected i/K")) << text << ": " << r.output;
        EXPECT_FALSE(fs::exists(out)) << text;
    }
    Finished r = runPpmcl("render " + scene + " --photons 3 --part 2/4 --quiet -o " + (work / "few.exr").string());
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_TRUE(contains(r.output, "--part 2/4: the render's 3 photons")) << r.output;
    r = runPpmcl("render " + scene + " --part 2/4 --quiet -o " + (work / "only.png").string());
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_TRUE(contains(r.output, "--part: expected an .exr among the outputs")) << r.output;
    EXPECT_FALSE(fs::exists(work / "only.png"));
}

TEST(FarmParts, MergeRefusesWhatIsNotPartsOfOneRenderAndWritesNothing) {
    fs::path work = freshDirectory("farm-refusals");
    nlohmann::json small = glassScene(), brighter = glassScene();
    small["camera"]["width"] = 32;
    small["camera"]["height"] = 24;
    brighter["lights"][0]["intensity"] = {200, 200, 200};
    std::string scene = writeScene(work, "glass.json", glassScene());
    std::string smallScene = writeScene(work, "small.json", small), brighterScene = writeScene(work, "brighter.json", brighter);
    std::string p1 = (work / "p1.exr").string(), p2 = (work / "p2.exr").string();
    render(scene, p1, "--part 1/2 --photons 4000");
    render(scene, p2, "--part 2/2 --photons 4000");
    std::string plain = (work / "plain.exr").string(), smallPart = (work / "small2.exr").string();
    std::string brighterPart = (work / "brighter2.exr").string(), ofThree = (work / "of-three.exr").string();
    std::string seed2 = (work / "seed2.exr").string(), alpha = (work / "alpha.exr").string();
    render(scene, plain, "--photons 4000");
    render(smallScene, smallPart, "--part 2/2 --photons 4000");
    render(brighterScene, brighterPart, "--part 2/2 --photons 4000");
    render(scene, ofThree, "--part 2/3 --photons 4000");
    render(scene, seed2, "--part 2/2 --photons 4000 --seed 2");
    render(scene, alpha, "--part 2/2 --photons 4000 --alpha 0.7");
    std::string png = (work / "p2.png").string();
    ASSERT_EQ(runPpmcl("render " + scene + " --part 2/2 --photons 4000 --quiet -o " + png + " -o " +
                       (work / "p2-too.exr").string()).exitCode, 0);
    std::string missing = (work / "nowhere.exr").string();
    std::ofstream(work / "not-an-image.exr") << "not an EXR\n";
    std::string garbage = (work / "not-an-image.exr").string();

    // An output already there stays as it was: the merge writes it whole or not at all.
    fs::path previous = work / "out.exr";
    fs::copy_file(p1, previous);
    std::string before = contents(previous);
    struct Case {
        std::string inputs, file, message;
    };
    for (const Case& c : std::vector<Case>{
             {p1 + " " + missing, missing, "no such file"},
             {garbage + " " + p2, garbage, "cannot read the image"},
             {p1 + " " + plain, plain, "not a part of a farm render"},
             {p1 + " " + png, png, "a png image, expected a part's EXR file"},
             {p1 + " " + smallPart, smallPart, "32x24 pixels, but " + p1 + " has 64x48"},
             {p1 + " " + brighterPart, brighterPart, "rendered from the scene " + brighterScene},
             {p1 + " " + ofThree, ofThree, "is of 2 parts"},
             {p1 + " " + seed2, seed2, "seed 2, but"},
             {p1 + " " + alpha, alpha, "rendered with alpha 0.7, but " + p1 + " with alpha 0.5: expected the parts of one render"},
             {p1 + " " + p1, p1, "part 1/2 again: " + p1 + " holds it too"},
             {p2 + " " + p1 + " " + p2, p2, "part 2/2 again"},
         }) {
        Finished r = runPpmcl("merge " + c.inputs + " -o " + previous.string());
        EXPECT_EQ(r.exitCode, 2) << c.inputs << ": " << r.output;
        EXPECT_TRUE(contains(r.output, "ppmcl: " + c.file + ": ")) << c.inputs << ": " << r.output;
        EXPECT_TRUE(contains(r.output, c.message)) << c.inputs << ": " << r.output;
        EXPECT_EQ(contents(previous), before) << c.inputs;
        fs::path fresh = work / "fresh.exr";
        r = runPpmcl("merge " + c.inputs + " -o " + fresh.string());
        EXPECT_EQ(r.exitCode, 2) << c.inputs << ": " << r.output;
        EXPECT_FALSE(fs::exists(fresh)) << c.inputs;
    }
    // The output may not be one of the parts it would overwrite.
    Finished r = runPpmcl("merge " + p1 + " " + p2 + " -o " + p1);
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_TRUE(contains(r.output, "which it would overwrite")) << r.output;
    for (const auto& entry : fs::directory_iterator(work))
        EXPECT_NE(entry.path().filename().string().rfind(".ppmcl-", 0), 0u) << "a temporary left: " << entry.path();
}
