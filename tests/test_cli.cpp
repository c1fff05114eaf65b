// The ppmcl binary as a user runs it: exit codes, messages, and no output on failure.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace {

struct Result {
    int exitCode;
    std::string output; // stdout and stderr
};

Result ppmcl(const std::string& arguments) {
    std::string command = std::string(PPMCL_BINARY) + " " + arguments + " 2>&1";
    FILE* pipe = popen(command.c_str(), "r");
    std::string output;
    std::array<char, 4096> buffer;
    while (size_t n = fread(buffer.data(), 1, buffer.size(), pipe)) output.append(buffer.data(), n);
    int status = pclose(pipe);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

fs::path workDirectory() {
    fs::path directory = fs::path(::testing::TempDir()) / "ppmcl-cli";
    fs::create_directories(directory);
    return directory;
}

std::string tinyScene(const std::string& edit = "") {
    nlohmann::json scene = nlohmann::json::parse(R"({
      "camera": {"eye": [0,2.2,6.5], "look_at": [0,0.8,0], "fov_y": 40, "width": 40, "height": 30},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.75,0.75,0.75]}, "glass": {"type": "glass"}},
      "shapes": [{"type": "sphere", "center": [0,1,0], "radius": 1, "material": "glass"},
                 {"type": "quad", "corner": [-8,0,-8], "edge1": [0,0,16], "edge2": [16,0,0], "material": "floor"}],
      "lights": [{"type": "point", "position": [4,6,3], "intensity": [100,100,100]}],
      "render": {"photons": 20000, "batch": 10000}
    })");
    if (edit == "bad material") scene["shapes"][0]["material"] = "marble";
    fs::path path = workDirectory() / ("scene" + std::to_string(std::hash<std::string>()(edit)) + ".json");
    std::ofstream(path) << scene.dump();
    return path.string();
}

} // namespace

TEST(Cli, RendersBothImagesAndStats) {
    fs::path directory = workDirectory();
    fs::path exr = directory / "out.exr", png = directory / "out.png", stats = directory / "stats.json";
    Result r = ppmcl("render " + tinyScene() + " -o " + exr.string() + " -o " + png.string() + " --stats-json " + stats.string() + " --photons 30k");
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
    Result r = ppmcl("render " + tinyScene("bad material") + " -o " + out.string());
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.output.find("shapes[0].material"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, BadFlagsExitTwo) {
    fs::path out = workDirectory() / "never.exr";
    for (const char* flags : {"--alpha 1.5", "--alpha x", "--radius 0", "--photons -3", "--photons 10Q", "--update sometimes",
                              "--time never", "--batch 0", "-o /nonexistent-directory/x.exr", "-o out.tiff", "--bogus-flag"}) {
        fs::remove(out);
        Result r = ppmcl("render " + tinyScene() + " " + flags + (std::string(flags).find("-o ") == 0 ? "" : " -o " + out.string()));
        EXPECT_EQ(r.exitCode, 2) << flags << ": " << r.output;
        EXPECT_FALSE(fs::exists(out)) << flags;
    }
    Result missing = ppmcl("render /nonexistent/scene.json");
    EXPECT_EQ(missing.exitCode, 2);
    EXPECT_NE(missing.output.find("/nonexistent/scene.json"), std::string::npos);
}

TEST(Cli, FailedRenderKeepsTheOldImage) {
    fs::path out = workDirectory() / "keep.exr";
    std::ofstream(out) << "a good image";
    Result r = ppmcl("render " + tinyScene("bad material") + " -o " + out.string());
    EXPECT_EQ(r.exitCode, 2);
    std::ifstream in(out);
    std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(content, "a good image");
}

TEST(Cli, UnknownDeviceExitsThreeListingDevices) {
    Result r = ppmcl("render " + tinyScene() + " --device 99 -o " + (workDirectory() / "x.exr").string());
    EXPECT_EQ(r.exitCode, 3) << r.output;
    EXPECT_NE(r.output.find("0: "), std::string::npos) << r.output;
}

TEST(Cli, DevicesListsAtLeastOne) {
    Result r = ppmcl("devices");
    EXPECT_EQ(r.exitCode, 0) << r.output;
    EXPECT_NE(r.output.find("0: "), std::string::npos) << r.output;
}

TEST(Cli, InfoPrintsKernelOptions) {
    Result r = ppmcl("info " + tinyScene());
    EXPECT_EQ(r.exitCode, 0) << r.output;
    EXPECT_NE(r.output.find("HAS_GLASS"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("HAS_MIRROR"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("HitPoints:"), std::string::npos) << r.output;
}
