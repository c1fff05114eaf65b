// A TCP client connection over the POSIX socket API whose every call returns within a time
// bound: a peer that is absent, slow or gone costs its caller seconds at most, never a hang
// or a SIGPIPE. For streaming to a viewer (film/display_server.h), where the viewer is an
// extra that must not hold up the work.
#pragma once
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>

namespace ppmcl {

class TcpConnection {
public:
    TcpConnection() = default;
    ~TcpConnection() { close(); }
    TcpConnection(const TcpConnection&) = delete;
    TcpConnection& operator=(const TcpConnection&) = delete;

    // Connects to host:port (a name or a numeric IPv4 or IPv6 address), trying each address
    // the name resolves to for at most `timeout`. Returns "" once connected, else the reason
    // ("Connection refused", "timed out", the resolver's message). Resolving a name is the one
    // step the timeout does not bound (getaddrinfo has none).
    std::string connect(const std::string& host, const std::string& port, std::chrono::milliseconds timeout);

    // Sends all `size` bytes. The peer may take as long as it keeps accepting data, but if it
    // accepts none for `stall`, or the connection breaks, the connection is closed and the
    // reason returned; "" once all was sent.
    std::string send(const uint8_t* data, size_t size, std::chrono::milliseconds stall);

    bool open() const { return socket_ >= 0; }
    void close();

private:
    int socket_ = -1;
};

} // namespace ppmcl
