// A real full disk for tests: a tmpfs of a few pages, mounted for the test's lifetime (as
// root; a test without the right to mount skips, saying why) and filled to the last byte.
#pragma once
#include <fcntl.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

namespace ppmcl::testing {

class SmallFilesystem {
public:
    // `name` makes the mount point unique to the test.
    SmallFilesystem(const std::string& name, const std::string& size = "64k")
        : path_(std::filesystem::temp_directory_path() / ("ppmcl-small-fs-" + name + "-" + std::to_string(getpid()))) {
        std::filesystem::create_directories(path_);
        if (mount("tmpfs", path_.c_str(), "tmpfs", 0, ("size=" + size).c_str()) == 0) mounted_ = true;
        else reason_ = std::string("cannot mount a tmpfs (needs root): ") + std::strerror(errno);
    }
    ~SmallFilesystem() {
        if (mounted_) umount2(path_.c_str(), MNT_DETACH);
        std::error_code ec;
        std::filesystem::remove(path_, ec);
    }
    SmallFilesystem(const SmallFilesystem&) = delete;
    SmallFilesystem& operator=(const SmallFilesystem&) = delete;

    bool mounted() const { return mounted_; }
    const std::string& whyNot() const { return reason_; }
    const std::filesystem::path& path() const { return path_; }

    // Takes every free byte; returns false if the filesystem never reported ENOSPC.
    bool fill() {
        int fd = open((path_ / "filler").c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
        if (fd < 0) return false;
        std::vector<char> block(4096, 'f');
        // Whole blocks, then single bytes into the last partly used page.
        for (size_t size : {block.size(), size_t(1)})
            while (write(fd, block.data(), size) > 0) {
            }
        bool full = errno == ENOSPC;
        close(fd);
        return full;
    }
    void empty() { std::filesystem::remove(path_ / "filler"); }

private:
    std::filesystem::path path_;
    bool mounted_ = false;
    std::string reason_;
};

} // namespace ppmcl::testing
