// A minimal stand-in for the tev viewer, for tests: listens on a local port, reads tev's IPC
// packets (create image, update image) the way tev's IpcPacket reads them, and assembles the
// images they describe. Written from the protocol, not from ppmcl's encoder
// (film/tev_protocol.h), so a packet that ppmcl lays out wrongly shows up as a wrong image or
// a recorded protocol error, not as the same mistake read back.
#pragma once
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace ppmcl::testing {

struct ViewerImage {
    int width = 0, height = 0;
    std::vector<std::string> channels;
    std::vector<std::vector<float>> values; // per channel, row-major, row 0 at the top
    int creates = 0, updates = 0;
};

class TevListener {
public:
    // `closeAfterUpdates` > 0: after that many update packets the listener closes its
    // connections and stops listening, as a viewer that quits does.
    explicit TevListener(int closeAfterUpdates = 0) : closeAfterUpdates_(closeAfterUpdates) {
        // CLOEXEC: a ppmcl started by the test must not inherit the listening socket, or it
        // would go on listening (and take ppmcl's own connections) after the viewer quits.
        listening_ = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
        sockaddr_in address{};
        address.sin_family = AF_INET;
        address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        address.sin_port = 0; // any free port
        socklen_t length = sizeof address;
        if (bind(listening_, (sockaddr*)&address, sizeof address) != 0 || listen(listening_, 4) != 0 ||
            getsockname(listening_, (sockaddr*)&address, &length) != 0) {
            error("cannot listen: " + std::string(std::strerror(errno)));
            return;
        }
        port_ = ntohs(address.sin_port);
        thread_ = std::thread([this] { serve(); });
    }
    ~TevListener() { stop(); }

    std::string address() const { return "127.0.0.1:" + std::to_string(port_); }

    // Reads what the connections still hold, until their senders close them (call it once
    // the sender has exited), then stops.
    void stop() {
        draining_ = true;
        if (thread_.joinable()) thread_.join();
        closeAll();
    }

    std::map<std::string, ViewerImage> images() {
        std::lock_guard<std::mutex> lock(mutex_);
        return images_;
    }
    std::vector<std::string> errors() {
        std::lock_guard<std::mutex> lock(mutex_);
        return errors_;
    }
    int connections() const { return connections_; }

private:
    struct Connection {
        int socket;
        std::vector<uint8_t> received;
    };

    // Reads tev's wire types from one packet, recording the first overrun.
    class Reader {
    public:
        Reader(const uint8_t* data, size_t size) : data_(data), size_(size) {}
        template <typename T> T read() {
            T value{};
            if (at_ + sizeof(T) > size_) {
                overrun = true;
                return value;
            }
            std::memcpy(&value, data_ + at_, sizeof(T));
            at_ += sizeof(T);
            return value;
        }
        std::string readString() {
            std::string text;
            while (at_ < size_ && data_[at_] != 0) text.push_back(char(data_[at_++]));
            if (at_ >= size_) overrun = true;
            else ++at_;
            return text;
        }
        size_t remaining() const { return size_ - at_; }
        const uint8_t* here() const { return data_ + at_; }
        bool overrun = false;

    private:
        const uint8_t* data_;
        size_t size_, at_ = 0;
    };

    void error(const std::string& what) {
        std::lock_guard<std::mutex> lock(mutex_);
        errors_.push_back(what);
    }

    void serve() {
        auto drainStarted = std::chrono::steady_clock::time_point::max();
        while (true) {
            if (draining_ && drainStarted == std::chrono::steady_clock::time_point::max())
                drainStarted = std::chrono::steady_clock::now();
            // Draining ends when every sender has closed, or after 10 s (one that never does).
            if (draining_ && (open_.empty() || std::chrono::steady_clock::now() - drainStarted > std::chrono::seconds(10))) return;
            std::vector<pollfd> watched;
            if (listening_ >= 0) watched.push_back({listening_, POLLIN, 0});
            for (const Connection& connection : open_) watched.push_back({connection.socket, POLLIN, 0});
            if (watched.empty()) {
                if (draining_) return;
                std::this_thread::sleep_for(std::chrono::milliseconds(20));
                continue;
            }
            if (poll(watched.data(), watched.size(), 50) <= 0) continue;
            size_t first = 0;
            if (listening_ >= 0) {
                first = 1;
                if (watched[0].revents & POLLIN) {
                    int accepted = accept4(listening_, nullptr, nullptr, SOCK_CLOEXEC);
                    if (accepted >= 0) {
                        open_.push_back({accepted, {}});
                        ++connections_;
                    }
                }
            }
            for (size_t i = first; i < watched.size(); ++i)
                if (watched[i].revents) readFrom(i - first);
            open_.erase(std::remove_if(open_.begin(), open_.end(), [](const Connection& c) { return c.socket < 0; }), open_.end());
            if (closeAfterUpdates_ > 0 && totalUpdates_ >= closeAfterUpdates_) {
                closeAfterUpdates_ = 0;
                closeAll();
            }
        }
    }

    void readFrom(size_t index) {
        Connection& connection = open_[index];
        uint8_t buffer[65536];
        ssize_t n = recv(connection.socket, buffer, sizeof buffer, 0);
        if (n <= 0) {
            if (!connection.received.empty()) error("a connection closed inside a packet");
            close(connection.socket);
            connection.socket = -1;
            return;
        }
        connection.received.insert(connection.received.end(), buffer, buffer + n);
        size_t used = 0;
        while (connection.received.size() - used >= 4) {
            uint32_t length;
            std::memcpy(&length, connection.received.data() + used, 4);
            if (length < 5) {
                error("a packet length of " + std::to_string(length));
                close(connection.socket);
                connection.socket = -1;
                return;
            }
            if (connection.received.size() - used < length) break;
            handle(connection.received.data() + used, length);
            used += length;
        }
        connection.received.erase(connection.received.begin(), connection.received.begin() + used);
    }

    void handle(const uint8_t* packet, size_t length) {
        Reader in(packet + 4, length - 4);
        uint8_t type = in.read<uint8_t>();
        in.read<uint8_t>(); // grabFocus
        std::string name = in.readString();
        std::lock_guard<std::mutex> lock(mutex_);
        if (type == 4) { // CreateImage
            ViewerImage image;
            image.width = in.read<int32_t>();
            image.height = in.read<int32_t>();
            int32_t channels = in.read<int32_t>();
            for (int32_t c = 0; c < channels && !in.overrun; ++c) image.channels.push_back(in.readString());
            if (in.overrun || in.remaining() != 0) return errors_.push_back("CreateImage " + name + ": wrong length");
            image.values.assign(image.channels.size(), std::vector<float>(size_t(image.width) * image.height, 0.0f));
            image.creates = images_[name].creates + 1;
            images_[name] = image;
            return;
        }
        if (type != 6) return errors_.push_back("packet type " + std::to_string(type) + " (expected 4 or 6)");
        // UpdateImageV3
        auto found = images_.find(name);
        if (found == images_.end()) return errors_.push_back("UpdateImage of " + name + " before it was created");
        ViewerImage& image = found->second;
        int32_t channels = in.read<int32_t>();
        std::vector<std::string> names;
        for (int32_t c = 0; c < channels && !in.overrun; ++c) names.push_back(in.readString());
        int32_t x = in.read<int32_t>(), y = in.read<int32_t>(), width = in.read<int32_t>(), height = in.read<int32_t>();
        std::vector<int64_t> offsets, strides;
        for (int32_t c = 0; c < channels; ++c) offsets.push_back(in.read<int64_t>());
        for (int32_t c = 0; c < channels; ++c) strides.push_back(in.read<int64_t>());
        if (in.overrun) return errors_.push_back("UpdateImage " + name + ": header overruns the packet");
        for (int32_t c = 0; c < channels; ++c)
            if (offsets[c] < 0 || strides[c] < 0) return errors_.push_back("UpdateImage " + name + ": a negative offset or stride");
        if (width <= 0 || height <= 0 || x < 0 || y < 0 || x + width > image.width || y + height > image.height)
            return errors_.push_back("UpdateImage " + name + ": rectangle outside the image");
        size_t pixels = size_t(width) * height, floats = 0;
        for (int32_t c = 0; c < channels; ++c) floats = std::max(floats, size_t(offsets[c] + int64_t(pixels - 1) * strides[c] + 1));
        // tev needs at least this many; more would mean a layout that ppmcl did not intend.
        if (in.remaining() != floats * sizeof(float))
            return errors_.push_back("UpdateImage " + name + ": " + std::to_string(in.remaining()) + " bytes of values, expected " +
                                     std::to_string(floats * sizeof(float)));
        const uint8_t* values = in.here();
        for (int32_t c = 0; c < channels; ++c) {
            auto channel = std::find(image.channels.begin(), image.channels.end(), names[c]);
            if (channel == image.channels.end()) return errors_.push_back("UpdateImage " + name + ": no channel " + names[c]);
            std::vector<float>& target = image.values[size_t(channel - image.channels.begin())];
            for (size_t p = 0; p < pixels; ++p) {
                float value;
                std::memcpy(&value, values + (offsets[c] + int64_t(p) * strides[c]) * sizeof(float), sizeof value);
                target[size_t(y + int(p) / width) * image.width + size_t(x + int(p) % width)] = value;
            }
        }
        ++image.updates;
        ++totalUpdates_;
    }

    void closeAll() {
        for (Connection& connection : open_)
            if (connection.socket >= 0) close(connection.socket);
        open_.clear();
        if (listening_ >= 0) close(listening_);
        listening_ = -1;
    }

    int listening_ = -1, port_ = 0;
    int closeAfterUpdates_, totalUpdates_ = 0;
    std::atomic<int> connections_{0};
    std::atomic<bool> draining_{false};
    std::vector<Connection> open_; // the serving thread's
    std::mutex mutex_;
    std::map<std::string, ViewerImage> images_;
    std::vector<std::string> errors_;
    std::thread thread_;
};

} // namespace ppmcl::testing
