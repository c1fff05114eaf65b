#include "film/display_server.h"

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>

#include "film/tev_protocol.h"
#include "util/tcp_connection.h"

namespace ppmcl {

using Clock = std::chrono::steady_clock;

namespace {

std::chrono::milliseconds milliseconds(double seconds) { return std::chrono::milliseconds(int64_t(seconds * 1000)); }

} // namespace

std::optional<DisplayAddress> parseDisplayAddress(const std::string& text) {
    size_t colon = text.rfind(':');
    if (colon == std::string::npos) return std::nullopt;
    std::string host = text.substr(0, colon), port = text.substr(colon + 1);
    bool bracketed = host.size() >= 2 && host.front() == '[' && host.back() == ']';
    if (bracketed) host = host.substr(1, host.size() - 2);
    if (host.empty() || host.find_first_of("[] \t") != std::string::npos) return std::nullopt;
    // In a bare IPv6 address ("::1:14158") the port is not told from the address's last group.
    if (!bracketed && host.find(':') != std::string::npos) return std::nullopt;
    if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
    int number = std::stoi(port);
    if (number < 1 || number > 65535) return std::nullopt;
    return DisplayAddress{host, port, text};
}

struct DisplayServer::Shared {
    DisplayAddress address;
    std::string imageName;
    int width = 0, height = 0;

    std::mutex mutex;
    std::condition_variable changed;
    std::optional<Image> pending; // the frame handed over, not yet taken by the thread
    bool finalFrame = false;      // pending is finish()'s
    bool busy = true;             // connecting (from the start) or sending
    bool stop = false, finished = false, exited = false;
    bool connected = false;
    bool warned = false;          // a failure was said since the last connection
    Clock::time_point nextAttempt;
    std::vector<std::string> notices;

    TcpConnection connection; // the sending thread's alone

    // Called with the mutex held.
    bool ready() const { return !busy && !pending && !stop && !finished && (connected || Clock::now() >= nextAttempt); }
    void say(const std::string& what) { notices.push_back("ppmcl: --display-server " + address.text + ": " + what); }
    void failed(const std::string& what) {
        connected = false;
        nextAttempt = Clock::now() + milliseconds(kRetrySeconds);
        if (warned) return; // said once; the retries stay quiet
        char retry[64];
        std::snprintf(retry, sizeof retry, "; the render goes on, trying again every %.0f s", kRetrySeconds);
        say(what + retry);
        warned = true;
    }

    // The thread's: connects and creates the image, which a viewer needs before any update.
    void connect() {
        std::string reason = connection.connect(address.host, address.port, milliseconds(kConnectSeconds));
        if (reason.empty()) {
            TevPacket create = tevCreateImagePacket(imageName, width, height, true);
            reason = connection.send(create.data(), create.size(), milliseconds(kStallSeconds));
        }
        std::lock_guard<std::mutex> lock(mutex);
        if (!reason.empty()) return failed("cannot connect: " + reason);
        connected = true;
        if (warned) say("connected");
        warned = false;
    }

    void send(const Image& frame) {
        for (const TevPacket& packet : tevUpdateImagePackets(imageName, frame)) {
            std::string reason = connection.send(packet.data(), packet.size(), milliseconds(kStallSeconds));
            if (reason.empty()) continue;
            std::lock_guard<std::mutex> lock(mutex);
            return failed("connection lost: " + reason);
        }
    }

    void run() {
        connect();
        std::unique_lock<std::mutex> lock(mutex);
        busy = false;
        changed.notify_all();
        while (true) {
            changed.wait(lock, [&] { return pending || stop; });
            if (!pending) break;
            Image frame = std::move(*pending);
            pending.reset();
            bool last = finalFrame;
            lock.unlock();
            if (!connection.open()) connect();
            if (connection.open()) send(frame);
            lock.lock();
            busy = false;
            if (last) finished = true;
            changed.notify_all();
            if (last) break;
        }
        connection.close();
        exited = true;
        changed.notify_all();
    }
};

DisplayServer::DisplayServer(DisplayAddress address, std::string imageName, int width, int height)
    : shared_(std::make_shared<Shared>()) {
    shared_->address = std::move(address);
    shared_->imageName = std::move(imageName);
    shared_->width = width;
    shared_->height = height;
    thread_ = std::thread([shared = shared_] { shared->run(); });
}

DisplayServer::~DisplayServer() {
    std::unique_lock<std::mutex> lock(shared_->mutex);
    shared_->stop = true;
    shared_->changed.notify_all();
    // A thread stuck in a name lookup or a stalled send is left to end by itself: it holds
    // its own reference to the shared state.
    bool exited = shared_->changed.wait_for(lock, std::chrono::seconds(2), [&] { return shared_->exited; });
    lock.unlock();
    if (exited) thread_.join();
    else thread_.detach();
}

bool DisplayServer::ready() const {
    std::lock_guard<std::mutex> lock(shared_->mutex);
    return shared_->ready();
}

void DisplayServer::show(Image frame) {
    std::lock_guard<std::mutex> lock(shared_->mutex);
    if (!shared_->ready()) return;
    shared_->pending = std::move(frame);
    shared_->busy = true;
    shared_->changed.notify_all();
}

void DisplayServer::finish(Image frame) {
    Clock::time_point deadline = Clock::now() + milliseconds(kFinishWaitSeconds);
    std::unique_lock<std::mutex> lock(shared_->mutex);
    Shared& s = *shared_;
    if (!s.changed.wait_until(lock, deadline, [&] { return !s.busy || s.exited; }) || s.exited) return;
    s.pending = std::move(frame);
    s.finalFrame = true;
    s.busy = true;
    s.changed.notify_all();
    s.changed.wait_until(lock, deadline, [&] { return s.finished; });
}

std::vector<std::string> DisplayServer::takeNotices() {
    std::lock_guard<std::mutex> lock(shared_->mutex);
    std::vector<std::string> notices;
    notices.swap(shared_->notices);
    return notices;
}

} // namespace ppmcl
