#include "util/tcp_connection.h"

#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace ppmcl {

namespace {

using Clock = std::chrono::steady_clock;

int millisecondsLeft(Clock::time_point deadline) {
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    return left > 0 ? int(left) : 0;
}

// Waits until `socket` can take `events`, retrying a wait a signal cut short (SIGINT asks the
// render to stop; it must not read as a broken connection). False at the deadline.
bool waitFor(int socket, short events, Clock::time_point deadline) {
    for (;;) {
        pollfd entry{socket, events, 0};
        int ready = poll(&entry, 1, millisecondsLeft(deadline));
        if (ready > 0) return true;
        if (ready == 0) return false;
        if (errno != EINTR) return false;
    }
}

// A connection to a local port where nothing listens can succeed with itself: when the
// port is in the ephemeral range, the kernel may pick it as the source port too, and TCP's
// simultaneous open joins the socket to itself. Nothing listens there, so it is a refusal.
bool connectedToItself(int socket) {
    sockaddr_storage local{}, peer{};
    socklen_t localLength = sizeof local, peerLength = sizeof peer;
    if (getsockname(socket, (sockaddr*)&local, &localLength) != 0 || getpeername(socket, (sockaddr*)&peer, &peerLength) != 0)
        return false;
    return localLength == peerLength && std::memcmp(&local, &peer, localLength) == 0;
}

// One address, without blocking past the deadline: a non-blocking connect, then a wait for
// the socket to become writable, then its own error. Returns the socket, or -1 and *reason.
int connectOne(const addrinfo& address, Clock::time_point deadline, std::string* reason) {
    int socket = ::socket(address.ai_family, address.ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, address.ai_protocol);
    if (socket < 0) {
        *reason = std::strerror(errno);
        return -1;
    }
    auto fail = [&](const std::string& why) {
        *reason = why;
        ::close(socket);
        return -1;
    };
    if (::connect(socket, address.ai_addr, address.ai_addrlen) != 0 && errno != EINPROGRESS) return fail(std::strerror(errno));
    if (!waitFor(socket, POLLOUT, deadline)) return fail("no answer (timed out)");
    int error = 0;
    socklen_t length = sizeof error;
    if (getsockopt(socket, SOL_SOCKET, SO_ERROR, &error, &length) != 0) error = errno;
    if (error != 0) return fail(std::strerror(error));
    if (connectedToItself(socket)) return fail(std::strerror(ECONNREFUSED));
    return socket;
}

} // namespace

std::string TcpConnection::connect(const std::string& host, const std::string& port, std::chrono::milliseconds timeout) {
    close();
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    addrinfo* addresses = nullptr;
    if (int error = getaddrinfo(host.c_str(), port.c_str(), &hints, &addresses); error != 0)
        return error == EAI_SYSTEM ? std::strerror(errno) : gai_strerror(error);
    Clock::time_point deadline = Clock::now() + timeout;
    std::string reason = "no address";
    for (addrinfo* address = addresses; address && socket_ < 0; address = address->ai_next)
        socket_ = connectOne(*address, deadline, &reason);
    freeaddrinfo(addresses);
    return socket_ >= 0 ? "" : reason;
}

std::string TcpConnection::send(const uint8_t* data, size_t size, std::chrono::milliseconds stall) {
    if (socket_ < 0) return "not connected";
    while (size > 0) {
        // MSG_NOSIGNAL: a peer gone is EPIPE here, not a SIGPIPE that would end ppmcl.
        ssize_t sent = ::send(socket_, data, size, MSG_NOSIGNAL);
        if (sent > 0) {
            data += sent;
            size -= size_t(sent);
            continue;
        }
        if (sent < 0 && errno == EINTR) continue;
        if (sent < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
            if (waitFor(socket_, POLLOUT, Clock::now() + stall)) continue;
            close();
            char reason[64];
            std::snprintf(reason, sizeof reason, "it took no data for %.1f s", stall.count() / 1000.0);
            return reason;
        }
        std::string reason = std::strerror(errno);
        close();
        return reason;
    }
    return "";
}

void TcpConnection::close() {
    if (socket_ >= 0) ::close(socket_);
    socket_ = -1;
}

} // namespace ppmcl
