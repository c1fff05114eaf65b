// The progressive image, streamed to the tev viewer (`render --display-server HOST:PORT`,
// as pbrt-v4's flag of that name): an image created once per connection, then whole frames
// of tiles (film/tev_protocol.h).
//
// A viewer is an extra: a render must neither fail nor slow down because it is absent, slow
// or gone. So the socket work happens on a sending thread of its own, the render thread only
// hands it a frame when it is idle (ready()), a lost or refused connection is said once and
// retried every few seconds, and nothing waits on the viewer for more than a few seconds.
#pragma once
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "film/image.h"

namespace ppmcl {

struct DisplayAddress {
    std::string host, port;
    std::string text; // as given, for messages
};

// "HOST:PORT", the host a name or an address ("[::1]:14158" for IPv6), the port 1 to 65535;
// nullopt for anything else (the caller names the flag).
std::optional<DisplayAddress> parseDisplayAddress(const std::string& text);

class DisplayServer {
public:
    // Starts connecting at once, creating `imageName` (width x height, R, G, B) in the viewer.
    DisplayServer(DisplayAddress address, std::string imageName, int width, int height);
    // Stops the sending thread without a final frame (finish() sends one); waits for it
    // briefly, then leaves it to end on its own.
    ~DisplayServer();
    DisplayServer(const DisplayServer&) = delete;
    DisplayServer& operator=(const DisplayServer&) = delete;

    // True when a frame given now would be sent at once: the thread is idle and connected, or
    // due to try connecting again. The caller takes a snapshot only then, so an absent viewer
    // costs the render no snapshots.
    bool ready() const;
    // Hands `frame` to the sending thread; dropped unless ready().
    void show(Image frame);
    // Sends the final frame (connecting once more if the viewer is not connected) and waits
    // until it has gone or failed, for kFinishWaitSeconds at most.
    void finish(Image frame);
    // What the sending thread has to say (a connection refused or lost, regained), one line
    // each, for stderr; the render thread prints them so they do not cut its progress line.
    std::vector<std::string> takeNotices();

    static constexpr double kRetrySeconds = 5;       // between attempts to connect
    static constexpr double kConnectSeconds = 1;     // one attempt's limit
    static constexpr double kStallSeconds = 3;       // a connected viewer taking no data
    static constexpr double kFinishWaitSeconds = 30; // the final frame of a large image on a slow link

private:
    struct Shared;
    std::shared_ptr<Shared> shared_; // also held by the thread, which may outlive this object
    std::thread thread_;
};

} // namespace ppmcl
