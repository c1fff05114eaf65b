// `render --display-server`: the progressive image streamed to a tev viewer (here a stand-in
// that parses tev's packets, tev_listener.h), and a render that goes on without one.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "film/display_server.h"
#include "film/image.h"
#include "film/tev_protocol.h"
#include "tev_listener.h"

namespace fs = std::filesystem;
using namespace ppmcl;
using namespace ppmcl::testing;

namespace {

// Channel c of pixel (x, y) of `image` against the viewer's; the count of values that differ
// in any bit, and the first of them in *first.
size_t differences(const Image& image, const ViewerImage& shown, std::string* first) {
    size_t count = 0;
    const char* names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c) {
        size_t channel = size_t(std::find(shown.channels.begin(), shown.channels.end(), names[c]) - shown.channels.begin());
        if (channel >= shown.channels.size()) return size_t(image.width) * image.height * 3;
        for (int y = 0; y < image.height; ++y)
            for (int x = 0; x < image.width; ++x) {
                float expected = image.pixel(x, y)[c], got = shown.values[channel][size_t(y) * image.width + x];
                if (std::memcmp(&expected, &got, sizeof(float)) == 0) continue;
                if (count++ == 0) {
                    std::ostringstream text;
                    text << names[c] << " at (" << x << ", " << y << "): image " << expected << ", viewer " << got;
                    *first = text.str();
                }
            }
    }
    return count;
}

// Every value distinct, per channel too, so a tile or a channel sent to the wrong place shows.
Image numberedImage(int width, int height) {
    Image image(width, height);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            for (int c = 0; c < 3; ++c) image.pixel(x, y)[c] = float(c + 1) * 1e6f + float(y) * 1000.0f + float(x) + 0.25f;
    return image;
}

// A local port bound, so no one else takes it, but not listening, so a connection to it is
// refused. Once listen() is called, it is a viewer that hangs: the kernel completes
// connections into its backlog and buffers what they send, but nothing ever reads it.
class LocalPort {
public:
    LocalPort() {
        socket_ = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
        sockaddr_in address{};
        address.sin_family = AF_INET;
        address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        socklen_t length = sizeof address;
        bind(socket_, (sockaddr*)&address, sizeof address);
        getsockname(socket_, (sockaddr*)&address, &length);
        port_ = ntohs(address.sin_port);
    }
    ~LocalPort() { close(socket_); }
    void listen() { ::listen(socket_, 4); }
    std::string address() const { return "127.0.0.1:" + std::to_string(port_); }

private:
    int socket_ = -1, port_ = 0;
};

// cli_runner.h's tiny scene at 64 x 48, its floor and light coloured: R, G and B differ in
// every lit pixel, so channels sent to the wrong place show.
std::string colouredScene() {
    nlohmann::json scene = nlohmann::json::parse(tinySceneText());
    scene["camera"]["width"] = 64;
    scene["camera"]["height"] = 48;
    scene["materials"]["floor"]["albedo"] = {0.8, 0.45, 0.15};
    scene["lights"][0]["intensity"] = {140, 90, 40};
    return writeTestFile("display-scene.json", scene.dump());
}

fs::path outputPath(const std::string& name) {
    fs::path directory = fs::path(::testing::TempDir()) / ("ppmcl-display-" + std::to_string(getpid()));
    fs::create_directories(directory);
    fs::remove(directory / name);
    return directory / name;
}

std::vector<std::string> linesWith(const std::string& output, const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(output);
    for (std::string line; std::getline(in, line);)
        if (line.find(text) != std::string::npos) lines.push_back(line);
    return lines;
}

std::string joined(const std::vector<std::string>& lines) {
    std::string text;
    for (const std::string& line : lines) text += line + "\n";
    return text;
}

} // namespace

TEST(TevProtocol, CreateImagePacketLayout) {
    TevPacket packet = tevCreateImagePacket("a.exr", 300, 200, true);
    // length, type, grabFocus, "a.exr\0", width, height, channel count, "R\0G\0B\0"
    ASSERT_EQ(packet.size(), 4u + 1 + 1 + 6 + 4 + 4 + 4 + 6);
    uint32_t length;
    std::memcpy(&length, packet.data(), 4);
    EXPECT_EQ(length, packet.size());
    EXPECT_EQ(packet[4], 4); // CreateImage
    EXPECT_EQ(packet[5], 1);
    EXPECT_EQ(std::string((const char*)&packet[6]), "a.exr");
    int32_t fields[3];
    std::memcpy(fields, &packet[12], sizeof fields);
    EXPECT_EQ(fields[0], 300);
    EXPECT_EQ(fields[1], 200);
    EXPECT_EQ(fields[2], 3);
    EXPECT_EQ(std::string((const char*)&packet[24], 6), std::string("R\0G\0B\0", 6));
}

TEST(TevProtocol, ImagesGoInTilesUnderAMebibyte) {
    Image image = numberedImage(300, 200); // 3 x 2 tiles, the last column and row partial
    std::vector<TevPacket> packets = tevUpdateImagePackets("a.exr", image);
    EXPECT_EQ(packets.size(), 6u);
    for (const TevPacket& packet : packets) EXPECT_LT(packet.size(), 1u << 20);
}

// The whole path but the ppmcl binary: a DisplayServer sends a multi-tile image over TCP.
TEST(DisplayServer, ViewerAssemblesTheFinalFrameBitForBit) {
    TevListener viewer;
    Image first = numberedImage(300, 200), last = numberedImage(300, 200);
    for (float& value : last.rgb) value = -value;
    {
        DisplayServer display(*parseDisplayAddress(viewer.address()), "numbered.exr", 300, 200);
        for (int i = 0; i < 500 && !display.ready(); ++i) usleep(10'000);
        ASSERT_TRUE(display.ready());
        display.show(first);
        display.finish(last);
        EXPECT_TRUE(display.takeNotices().empty());
    }
    viewer.stop();
    EXPECT_TRUE(viewer.errors().empty()) << joined(viewer.errors());
    auto images = viewer.images();
    ASSERT_EQ(images.count("numbered.exr"), 1u);
    const ViewerImage& shown = images["numbered.exr"];
    EXPECT_EQ(shown.width, 300);
    EXPECT_EQ(shown.height, 200);
    EXPECT_EQ(shown.channels, (std::vector<std::string>{"R", "G", "B"}));
    EXPECT_EQ(shown.creates, 1);
    EXPECT_EQ(shown.updates, 12); // two frames of six tiles
    std::string first_difference;
    EXPECT_EQ(differences(last, shown, &first_difference), 0u) << first_difference;
}

TEST(DisplayServer, AViewerThatHangsIsLeftAfterTheStallTime) {
    LocalPort hung;
    hung.listen();
    // 48 MiB a frame, far more than the sockets on both sides buffer.
    Image frame = numberedImage(2048, 2048);
    auto started = std::chrono::steady_clock::now();
    std::vector<std::string> notices;
    {
        DisplayServer display(*parseDisplayAddress(hung.address()), "hung.exr", 2048, 2048);
        display.finish(frame);
        notices = display.takeNotices();
    }
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    // Well under finish()'s own limit: the stall, not that limit, ended the wait.
    EXPECT_LT(seconds, DisplayServer::kFinishWaitSeconds / 2);
    ASSERT_EQ(notices.size(), 1u) << joined(notices);
    EXPECT_NE(notices[0].find("connection lost: it took no data for 3.0 s"), std::string::npos) << notices[0];
}

TEST(DisplayServer, AViewerStartedLaterIsPickedUp) {
    LocalPort later;
    Image frame = numberedImage(8, 8);
    DisplayServer display(*parseDisplayAddress(later.address()), "later.exr", 8, 8);
    std::vector<std::string> notices;
    for (int i = 0; i < 500 && notices.empty(); ++i, usleep(10'000)) notices = display.takeNotices();
    ASSERT_EQ(notices.size(), 1u);
    EXPECT_NE(notices[0].find("cannot connect: Connection refused"), std::string::npos) << notices[0];
    // Refused just now: the next attempt waits for the retry interval.
    EXPECT_FALSE(display.ready());
    later.listen();
    auto refused = std::chrono::steady_clock::now();
    for (int i = 0; i < 2000 && !display.ready(); ++i) usleep(10'000);
    ASSERT_TRUE(display.ready());
    EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - refused).count(), DisplayServer::kRetrySeconds * 0.9);
    display.show(frame);
    display.finish(frame);
    notices = display.takeNotices();
    ASSERT_EQ(notices.size(), 1u) << joined(notices);
    EXPECT_NE(notices[0].find(": connected"), std::string::npos) << notices[0];
}

TEST(DisplayServer, AddressSyntax) {
    auto ipv4 = parseDisplayAddress("127.0.0.1:14158");
    ASSERT_TRUE(ipv4);
    EXPECT_EQ(ipv4->host, "127.0.0.1");
    EXPECT_EQ(ipv4->port, "14158");
    auto ipv6 = parseDisplayAddress("[::1]:99");
    ASSERT_TRUE(ipv6);
    EXPECT_EQ(ipv6->host, "::1");
    EXPECT_EQ(ipv6->port, "99");
    EXPECT_TRUE(parseDisplayAddress("viewer.example:1"));
    for (const char* bad : {"localhost", "localhost:", ":14158", "localhost:0", "localhost:65536", "localhost:14x", "::1:14158",
                            "[::1:14158", "local host:1", "localhost:-1", "localhost:000001"})
        EXPECT_FALSE(parseDisplayAddress(bad)) << bad;
}

TEST(DisplayServerCli, ViewerGetsTheFinalImage) {
    TevListener viewer;
    fs::path out = outputPath("streamed.exr");
    // --time: long enough for frames during the render as well as the final one.
    CliResult r = runPpmcl("render " + colouredScene() + " --photons 100G --batch 10k --time 2.5s --quiet -o " + out.string() +
                           " --display-server " + viewer.address());
    viewer.stop();
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_TRUE(linesWith(r.output, "--display-server").empty()) << r.output;
    EXPECT_TRUE(viewer.errors().empty()) << joined(viewer.errors());
    auto images = viewer.images();
    ASSERT_EQ(images.count("streamed.exr"), 1u) << "images shown: " << images.size();
    const ViewerImage& shown = images["streamed.exr"];
    EXPECT_EQ(shown.width, 64);
    EXPECT_EQ(shown.height, 48);
    EXPECT_EQ(shown.channels, (std::vector<std::string>{"R", "G", "B"}));
    EXPECT_EQ(shown.creates, 1);
    EXPECT_GE(shown.updates, 2) << "a frame during the render and the final one";
    Image written = readImage(out.string());
    ASSERT_EQ(written.width, 64);
    std::string first_difference;
    EXPECT_EQ(differences(written, shown, &first_difference), 0u) << first_difference;
    // The scene's colour reached the viewer: channels differ (offsets or strides that put R
    // where G belongs would otherwise pass unseen on a grey image).
    double red = 0, blue = 0;
    for (size_t i = 0; i < shown.values[0].size(); ++i) red += shown.values[0][i], blue += shown.values[2][i];
    EXPECT_GT(red, 1.5 * blue);
}

TEST(DisplayServerCli, ViewerThatQuitsMidRenderCostsOneLine) {
    TevListener viewer(1); // quits after the first update
    fs::path out = outputPath("abandoned.exr");
    CliResult r = runPpmcl("render " + colouredScene() + " --photons 100G --batch 10k --time 3s --quiet -o " + out.string() +
                           " --display-server " + viewer.address());
    viewer.stop();
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_TRUE(fs::exists(out));
    EXPECT_EQ(readImage(out.string()).width, 64);
    EXPECT_EQ(viewer.connections(), 1);
    EXPECT_TRUE(viewer.errors().empty()) << joined(viewer.errors());
    std::vector<std::string> said = linesWith(r.output, "--display-server");
    ASSERT_EQ(said.size(), 1u) << r.output;
    EXPECT_NE(said[0].find("connection lost"), std::string::npos) << said[0];
    EXPECT_NE(said[0].find("the render goes on"), std::string::npos) << said[0];
}

TEST(DisplayServerCli, NoViewerCostsOneLine) {
    LocalPort nobody;
    fs::path out = outputPath("unseen.exr");
    CliResult r = runPpmcl("render " + colouredScene() + " --quiet -o " + out.string() + " --display-server " + nobody.address());
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_TRUE(fs::exists(out));
    std::vector<std::string> said = linesWith(r.output, "--display-server");
    ASSERT_EQ(said.size(), 1u) << r.output;
    EXPECT_NE(said[0].find("Connection refused"), std::string::npos) << said[0];
    EXPECT_NE(said[0].find(nobody.address()), std::string::npos) << said[0];
}

TEST(DisplayServerCli, BadAddressIsAUsageError) {
    fs::path out = outputPath("never.exr");
    for (const char* bad : {"localhost", "localhost:70000", "'[::1'", "''"}) {
        CliResult r = runPpmcl("render " + colouredScene() + " -o " + out.string() + " --display-server " + bad);
        EXPECT_EQ(r.exitCode, 2) << bad << "\n" << r.output;
        EXPECT_NE(r.output.find("--display-server"), std::string::npos) << r.output;
        EXPECT_NE(r.output.find("expected HOST:PORT"), std::string::npos) << r.output;
        EXPECT_FALSE(fs::exists(out));
    }
}
