// Bad input of every kind gets exit 2 and a message naming the file or flag, what was given
// and what was expected; OpenCL failures 3; anything else 1, said to be internal (issue 16).
#include <CL/opencl.hpp>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/units.h"
#include "cli_runner.h"
#include "film/image.h"
#include "scene/scene_loader.h"
#include "scene/settings_table.h"

using namespace ppmcl;
using ppmcl::testing::CliResult;
using ppmcl::testing::runPpmcl;
using ppmcl::testing::writeTestFile;
namespace fs = std::filesystem;

namespace {

nlohmann::json tinyScene() { return nlohmann::json::parse(ppmcl::testing::tinySceneText()); }

std::string tinySceneFile() { return writeTestFile("tiny.json", tinyScene().dump()); }

// The scene text with `render` replaced by raw JSON text, so values the json type would
// round (2^64) reach the loader as written.
std::string withRender(const std::string& renderText) {
    nlohmann::json scene = tinyScene();
    scene.erase("render");
    std::string text = scene.dump();
    return text.substr(0, text.size() - 1) + ",\"render\":" + renderText + "}";
}

std::string sceneError(const std::string& text) {
    try {
        parseScene(text, "test.json");
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Flags are all checked before a device is opened: with a device that does not exist, a
// refusal that names the flag shows the flag was checked, at no OpenCL cost.
constexpr const char* kNoDevice = " --device 99";

} // namespace

TEST(Errors, DeeplyNestedJsonIsRefusedNotACrash) {
    std::string deep = std::string(100000, '[') + std::string(100000, ']');
    CliResult r = runPpmcl("info " + writeTestFile("nested.json", deep));
    EXPECT_EQ(r.exitCode, 2) << r.output; // was 139: the message dumped the value recursively
    EXPECT_TRUE(contains(r.output, "nested.json") && contains(r.output, "nested deeper than")) << r.output;

    nlohmann::json scene = tinyScene();
    std::string text = scene.dump();
    size_t eye = text.find("[0,2.2,6.5]");
    text.replace(eye, 11, deep);
    CliResult eyeResult = runPpmcl("info " + writeTestFile("nested-eye.json", text));
    EXPECT_EQ(eyeResult.exitCode, 2) << eyeResult.output;
    EXPECT_TRUE(contains(eyeResult.output, "camera.eye")) << eyeResult.output;
}

TEST(Errors, DuplicateFieldsAreRefusedNamingTheField) {
    EXPECT_TRUE(contains(sceneError(withRender(R"({"seed": 1, "seed": 2})")), "test.json: render.seed: given twice"));
    std::string text = tinyScene().dump();
    text.replace(text.find("\"fov_y\":40"), 10, "\"fov_y\":40,\"fov_y\":50");
    EXPECT_TRUE(contains(sceneError(text), "camera.fov_y: given twice")) << sceneError(text);
    // The same name in two objects is no duplicate.
    EXPECT_EQ(sceneError(withRender(R"({"seed": 1, "alpha": 0.5})")), "");
}

TEST(Errors, SeedsHaveOneRangeInSceneAndFlag) {
    EXPECT_EQ(parseScene(withRender(R"({"seed": 18446744073709551615})"), "t.json").render.seed, UINT64_MAX);
    EXPECT_TRUE(contains(sceneError(withRender(R"({"seed": 18446744073709551616})")), "render.seed: expected an integer in [0, 2^64 - 1]"));
    EXPECT_EQ(parseCount("18446744073709551615"), UINT64_MAX); // was refused as > 1.8e19
    EXPECT_FALSE(parseCount("18446744073709551616"));
    EXPECT_FALSE(parseCount("18446744074G")); // past 2^64 with a suffix too
    EXPECT_EQ(parseCount("18.5G"), 18'500'000'000u);
}

// Every bounded setting: the last value inside is taken, the first outside refused, alike in
// a scene file and on the command line.
TEST(Errors, SceneAndFlagsShareEveryRange) {
    for (const Setting& s : renderSettingsTable()) {
        std::vector<std::pair<std::string, bool>> cases; // value text, inside?
        if (s.type == SettingType::Count) {
            cases.push_back({std::to_string(s.countHi), true});
            if (s.countHi < UINT64_MAX) cases.push_back({std::to_string(s.countHi + 1), false});
            if (s.countLo > 0) cases.push_back({std::to_string(s.countLo - 1), false});
        } else if (s.type == SettingType::Number && !std::isinf(s.hi)) {
            std::ostringstream inside, outside;
            inside.precision(17);
            outside.precision(17);
            inside << (s.openHi ? s.hi * (1 - 1e-9) : s.hi);
            outside << s.hi * (1 + 1e-9);
            cases.push_back({inside.str(), true});
            cases.push_back({outside.str(), false});
        } else if (s.type == SettingType::Choice) {
            cases.push_back({s.choices[1], true});
            cases.push_back({"neither", false});
        }
        for (const auto& [text, inside] : cases) {
            bool flagTaken = tryParseSettingText(s, text).has_value();
            EXPECT_EQ(flagTaken, inside) << "--" << s.flag << " " << text;
            if (!s.key) continue;
            std::string json = s.type == SettingType::Choice ? "\"" + text + "\"" : text;
            std::string error = sceneError(withRender("{\"" + std::string(s.key) + "\": " + json + "}"));
            EXPECT_EQ(error.empty(), inside) << s.key << " " << text << ": " << error;
        }
    }
    // 2^50 + 1 photons: refused on the command line as in a scene file.
    CliResult r = runPpmcl("info " + tinySceneFile() + " --photons 1125899906842625" + kNoDevice);
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_TRUE(contains(r.output, "--photons: expected an integer in [1, 2^50]")) << r.output;
}

TEST(Errors, DocsTableIsTheSettingsTable) {
    std::ifstream in(std::string(PPMCL_SOURCE_DIR) + "/docs/scene-format.md");
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_TRUE(contains(text.str(), settingsMarkdownRows()))
        << "docs/scene-format.md should hold these rows, from host/scene/settings_table.cpp:\n" << settingsMarkdownRows();
}

TEST(Errors, EmptyFlagValuesAreRefusedNamingTheFlag) {
    std::string scene = tinySceneFile();
    for (const char* flag : {"--time", "--photons", "--alpha", "--seed", "--stats-json"}) {
        CliResult r = runPpmcl("render " + scene + " " + flag + " ''" + kNoDevice);
        EXPECT_EQ(r.exitCode, 2) << flag << ": " << r.output;
        EXPECT_TRUE(contains(r.output, std::string(flag) + ": expected") && contains(r.output, "\"\"")) << flag << ": " << r.output;
    }
    CliResult device = runPpmcl("info " + scene + " --device ''");
    EXPECT_EQ(device.exitCode, 2) << device.output; // was 0: the first device was taken
    EXPECT_TRUE(contains(device.output, "--device: expected")) << device.output;
}

TEST(Errors, BenchAndTuneCheckTheirFlagsAsRenderDoes) {
    std::string scene = tinySceneFile();
    fs::path reference = fs::path(::testing::TempDir()) / "ppmcl-errors" / "bench-reference.exr";
    writeImage(Image(40, 30), reference.string());
    std::string bench = "bench " + scene + " --reference " + reference.string() + kNoDevice;
    for (const auto& [flags, named] : std::vector<std::pair<std::string, std::string>>{
             {"--target 0", "--target"}, {"--compare alpha=", "--compare alpha="}, {"--compare alpha=0.5,,0.6", "--compare"},
             {"--compare alpha=2", "--alpha: expected a number in (0, 1)"}, {"--photons 1M,,2M", "--photons"}}) {
        CliResult r = runPpmcl(bench + " " + flags);
        EXPECT_EQ(r.exitCode, 2) << flags << ": " << r.output;
        EXPECT_TRUE(contains(r.output, named)) << flags << ": " << r.output;
    }
    for (const auto& [flags, named] : std::vector<std::pair<std::string, std::string>>{
             {"--batches 1G", "--batches: expected a comma-separated list, each an integer in [1, 2^28]"},
             {"--work-groups 5000", "--work-groups: expected a comma-separated list, each an integer in [0, 4096]"},
             {"--photons 2000000000000000", "--photons"}}) {
        CliResult r = runPpmcl("tune " + scene + " " + flags + kNoDevice);
        EXPECT_EQ(r.exitCode, 2) << flags << ": " << r.output;
        EXPECT_TRUE(contains(r.output, named)) << flags << ": " << r.output;
    }
}

TEST(Errors, UnknownDeviceIsBadInputNamingWhereItCameFrom) {
    std::string scene = tinySceneFile();
    CliResult flag = runPpmcl("info " + scene + " --device 99");
    EXPECT_EQ(flag.exitCode, 2) << flag.output; // was 3, though README says bad flags exit 2
    EXPECT_TRUE(contains(flag.output, "--device 99: expected an index from 0 to")) << flag.output;
    EXPECT_TRUE(contains(flag.output, "0: ")) << flag.output;
    CliResult environment = runPpmcl("info " + scene, "PPMCL_DEVICE=garbage");
    EXPECT_EQ(environment.exitCode, 2) << environment.output;
    EXPECT_TRUE(contains(environment.output, "PPMCL_DEVICE=garbage")) << environment.output;
    EXPECT_FALSE(contains(environment.output, "--device")) << environment.output;
}

TEST(Errors, UnusableCacheDirectoryCostsOnlyTheCache) {
    std::string file = writeTestFile("not-a-directory", "a file where the cache directory should be");
    // Without POCL_CACHE_DIR (ctest sets one), PoCL would look under XDG_CACHE_HOME.
    std::string environment = "-u POCL_CACHE_DIR XDG_CACHE_HOME=" + file;
    CliResult devices = runPpmcl("devices", environment);
    EXPECT_EQ(devices.exitCode, 0) << devices.output; // was 3: "platforms exist but none has a device"
    EXPECT_TRUE(contains(devices.output, "0: ")) << devices.output;
    EXPECT_TRUE(contains(devices.output, file + " is not a directory")) << devices.output;
    fs::path out = fs::path(::testing::TempDir()) / "ppmcl-errors" / "uncached.exr";
    fs::remove(out);
    CliResult render = runPpmcl("render " + tinySceneFile() + " --photons 10k --quiet -o " + out.string(), environment);
    EXPECT_EQ(render.exitCode, 0) << render.output;
    EXPECT_TRUE(fs::exists(out));
}

TEST(Errors, PngIsComparedByTheLightItShows) {
    Image gradient(16, 8);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 16; ++x)
            for (int c = 0; c < 3; ++c) gradient.pixel(x, y)[c] = 0.05f + 0.9f * float(x) / 15;
    fs::path directory = fs::path(::testing::TempDir()) / "ppmcl-errors";
    std::string exr = (directory / "gradient.exr").string(), png = (directory / "gradient.png").string();
    writeImage(gradient, exr);
    writeImage(gradient, png);
    CliResult r = runPpmcl("compare " + exr + " " + png);
    ASSERT_EQ(r.exitCode, 0) << r.output;
    double relMse = std::stod(r.output.substr(r.output.find("relMSE") + 6));
    EXPECT_LT(relMse, 1e-4) << r.output; // 8-bit rounding only; read as linear it was about 0.1
}

TEST(Errors, NonFiniteImagesAreRefusedNamingThePixel) {
    Image good(4, 4), bad(4, 4);
    bad.pixel(3, 2)[1] = NAN;
    fs::path directory = fs::path(::testing::TempDir()) / "ppmcl-errors";
    std::string goodPath = (directory / "finite.exr").string(), badPath = (directory / "nan.exr").string();
    writeImage(good, goodPath);
    writeImage(bad, badPath);
    CliResult r = runPpmcl("compare " + goodPath + " " + badPath);
    EXPECT_EQ(r.exitCode, 2) << r.output; // was 0, printing "-nan"
    EXPECT_TRUE(contains(r.output, badPath + ": pixel (3, 2) holds NaN")) << r.output;
}

TEST(Errors, EachKindOfFailureHasItsExitCode) {
    auto codeOf = [](auto&& raise) {
        try {
            raise();
        } catch (...) {
            return reportFailure();
        }
        return -1;
    };
    ::testing::internal::CaptureStderr();
    EXPECT_EQ(codeOf([] { throw UsageError("--flag: expected x, got y"); }), 2);
    EXPECT_EQ(codeOf([] { throw SceneError("f.json: field: expected x, got y"); }), 2);
    EXPECT_EQ(codeOf([] { throw DeviceError("clBuildProgram failed"); }), 3);
    EXPECT_EQ(codeOf([] { throw cl::Error(CL_OUT_OF_RESOURCES, "clEnqueueNDRangeKernel"); }), 3);
    EXPECT_EQ(codeOf([] { throw std::logic_error("an index out of range"); }), 1);
    std::string messages = ::testing::internal::GetCapturedStderr();
    EXPECT_TRUE(contains(messages, "internal error")) << messages;
    EXPECT_TRUE(contains(messages, "an index out of range")) << messages;
    EXPECT_EQ(messages.find("internal error"), messages.rfind("internal error")) << "only the logic_error is internal";
}

// Found by the second hostile pass: each was a crash, a silent pick or a message that sent the
// user the wrong way.
TEST(Errors, EmptyPoclCacheDirIsUnusableNotACrash) {
    CliResult r = runPpmcl("info " + tinySceneFile(), "POCL_CACHE_DIR=");
    EXPECT_EQ(r.exitCode, 0) << r.output; // was 134: PoCL asserts on an empty cache directory
    EXPECT_TRUE(contains(r.output, "(from $POCL_CACHE_DIR) is unusable (it is empty)")) << r.output;
}

TEST(Errors, EmptyOrBlankDeviceVariableIsRefused) {
    CliResult empty = runPpmcl("info " + tinySceneFile(), "PPMCL_DEVICE=");
    EXPECT_EQ(empty.exitCode, 2) << empty.output; // was the first device, silently
    EXPECT_TRUE(contains(empty.output, "PPMCL_DEVICE: set but empty")) << empty.output;
    CliResult blank = runPpmcl("info " + tinySceneFile(), "PPMCL_DEVICE=' '");
    EXPECT_EQ(blank.exitCode, 2) << blank.output; // a space matched every device's name
    EXPECT_TRUE(contains(blank.output, "got a blank value")) << blank.output;
}

TEST(Errors, SceneArgumentThatIsNoFileIsNamedAsSuch) {
    CliResult empty = runPpmcl("info ''");
    EXPECT_EQ(empty.exitCode, 2);
    EXPECT_TRUE(contains(empty.output, "the scene file's path is empty")) << empty.output; // was "ppmcl: : cannot open"
    CliResult directory = runPpmcl("info " + ::testing::TempDir());
    EXPECT_EQ(directory.exitCode, 2);
    EXPECT_TRUE(contains(directory.output, "is a directory; expected a JSON scene file")) << directory.output; // was "not valid JSON"
}

TEST(Errors, GreyAndAlphaPngsAreComparedByTheirColour) {
    fs::path directory = fs::path(::testing::TempDir()) / "ppmcl-errors";
    fs::create_directories(directory);
    auto writePng = [&](const std::string& name, int channels, unsigned char alpha) {
        std::string path = (directory / name).string();
        std::vector<unsigned char> pixels;
        for (int i = 0; i < 16; ++i) {
            for (int c = 0; c < (channels >= 3 ? 3 : 1); ++c) pixels.push_back(128);
            if (channels == 2 || channels == 4) pixels.push_back(alpha);
        }
        auto out = OIIO::ImageOutput::create(path);
        OIIO::ImageSpec spec(4, 4, channels, OIIO::TypeDesc::UINT8);
        if (channels == 2 || channels == 4) spec.alpha_channel = channels - 1;
        EXPECT_TRUE(out && out->open(path, spec) && out->write_image(OIIO::TypeDesc::UINT8, pixels.data()) && out->close());
        return path;
    };
    std::string grey = writePng("grey.png", 1, 0), greyAlpha = writePng("grey-alpha.png", 2, 255);
    std::string rgb = writePng("rgb.png", 3, 0), transparent = writePng("rgba-clear.png", 4, 0);
    for (const auto& [a, b] : {std::pair{grey, greyAlpha}, std::pair{grey, rgb}, std::pair{rgb, transparent}}) {
        CliResult r = runPpmcl("compare " + a + " " + b);
        ASSERT_EQ(r.exitCode, 0) << r.output;
        // Alpha was read as green and blue (RMSE 0.64), and a clear pixel's colour as black.
        EXPECT_TRUE(contains(r.output, "RMSE 0 ")) << a << " " << b << ": " << r.output;
    }
}

TEST(Errors, EmptyNoSkipAndRepeatedCompareAxesAreRefused) {
    CliResult noSkip = runPpmcl("info " + tinySceneFile() + " --no-skip=");
    EXPECT_EQ(noSkip.exitCode, 2) << noSkip.output; // was every skip off, as the bare flag
    EXPECT_TRUE(contains(noSkip.output, "--no-skip=: expected all or a skip's name")) << noSkip.output;
    CliResult twice = runPpmcl("bench " + tinySceneFile() + " --reference x.exr --compare update=photon --compare update=batch");
    EXPECT_EQ(twice.exitCode, 2) << twice.output; // was one configuration labelled with both
    EXPECT_TRUE(contains(twice.output, "update is already an axis")) << twice.output;
}

TEST(Errors, CompareRefusesARegionOutsideBeforePrintingAnything) {
    fs::path directory = fs::path(::testing::TempDir()) / "ppmcl-errors";
    fs::create_directories(directory);
    std::string image = (directory / "region.exr").string();
    writeImage(Image(32, 24), image);
    CliResult r = runPpmcl("compare " + image + " " + image + " --roi 0,0,32,24");
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_FALSE(contains(r.output, "image:  RMSE")) << r.output; // the whole image's figures came first
    EXPECT_TRUE(contains(r.output, "--roi 0,0,32,24: expected x0,y0,x1,y1 (inclusive) inside the 32x24 image")) << r.output;
}

TEST(Errors, AllocationCapVariableTakesWholeMebibytesOnly) {
    // strtoull read "garbage" and "" as a cap of 0 (every render refused as out of memory, exit 3)
    // and "-1" as no cap at all.
    for (const char* value : {"garbage", "''", "-1", "99999999999999999999"}) {
        CliResult r = runPpmcl("render " + tinySceneFile() + " --photons 1k -o " + ::testing::TempDir() + "/cap.exr",
                               std::string("PPMCL_MAX_ALLOCATION_MB=") + value);
        EXPECT_EQ(r.exitCode, 2) << value << ": " << r.output;
        EXPECT_TRUE(contains(r.output, "expected a whole number of MiB")) << value << ": " << r.output;
    }
}
