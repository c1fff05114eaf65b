#include "util/atomic_file.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace ppmcl {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what, int error) {
    throw OutputError(path + ": " + what + ": " + std::strerror(error));
}

// A symlink is followed, even one to a file not there yet, so the file it names is written
// and the link kept.
fs::path resolveTarget(const std::string& path) {
    fs::path target = path;
    std::error_code ec;
    for (int hops = 0; hops < 40 && fs::is_symlink(target, ec); ++hops) {
        fs::path next = fs::read_symlink(target, ec);
        if (ec) break;
        target = next.is_absolute() ? next : target.parent_path() / next;
    }
    return target;
}

fs::path directoryOf(const fs::path& target) {
    fs::path directory = target.parent_path();
    return directory.empty() ? fs::path(".") : directory;
}

// ".ppmcl-" and a 32-bit FNV-1a hash of the target's name: the temporaries of one target.
std::string temporaryPrefix(const std::string& name) {
    uint32_t hash = 0x811c9dc5u;
    for (unsigned char c : name) hash = (hash ^ c) * 0x01000193u;
    char text[24];
    std::snprintf(text, sizeof text, ".ppmcl-%08x-", hash);
    return text;
}

// Temporaries of this target left by a writer that was killed: its pid gone from this machine
// and its lock (released by the kernel at any death) free, which also protects a writer on
// another machine that shares the directory. Best effort: what cannot be checked is kept.
void removeAbandonedTemporaries(const fs::path& directory, const std::string& prefix) {
    DIR* listing = opendir(directory.c_str());
    if (!listing) return;
    while (dirent* entry = readdir(listing)) {
        const char* name = entry->d_name;
        if (std::strncmp(name, prefix.c_str(), prefix.size()) != 0) continue;
        char* end = nullptr;
        long pid = std::strtol(name + prefix.size(), &end, 10);
        if (pid <= 0 || *end != '-') continue;
        if (kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue; // alive, or not ours to ask
        int fd = openat(dirfd(listing), name, O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
        if (fd < 0) continue;
        if (flock(fd, LOCK_EX | LOCK_NB) == 0) unlinkat(dirfd(listing), name, 0);
        close(fd);
    }
    closedir(listing);
}

// What open(..., 0666) would give: mkstemp makes 0600, which would hide an image from others.
mode_t newFileMode() {
    static const mode_t mode = [] {
        // From /proc, because umask() can only be read by setting it, which races other threads.
        std::ifstream status("/proc/self/status");
        mode_t mask = 022;
        for (std::string line; std::getline(status, line);)
            if (line.rfind("Umask:", 0) == 0) mask = mode_t(std::strtol(line.c_str() + 6, nullptr, 8));
        return mode_t(0666 & ~mask);
    }();
    return mode;
}

} // namespace

void writeAll(int fd, const void* data, size_t size, const std::string& name) {
    const char* bytes = static_cast<const char*>(data);
    while (size > 0) {
        ssize_t written = ::write(fd, bytes, size);
        if (written < 0 && errno == EINTR) continue;
        if (written < 0) fail(name, "cannot write", errno);
        if (written == 0) fail(name, "cannot write", EIO); // no progress: would loop for ever
        bytes += written;
        size -= size_t(written);
    }
}

AtomicFile::AtomicFile(const std::string& path) : path_(path) {
    fs::path target = resolveTarget(path);
    target_ = target.string();
    fs::path directory = directoryOf(target);
    std::string prefix = temporaryPrefix(target.filename().string());
    removeAbandonedTemporaries(directory, prefix);
    std::string name = (directory / (prefix + std::to_string(getpid()) + "-XXXXXX")).string();
    fd_ = mkostemp(name.data(), O_CLOEXEC); // not inherited by gnuplot or other children
    if (fd_ < 0) fail(path, "cannot create a temporary file in " + directory.string(), errno);
    temporary_ = name;
    flock(fd_, LOCK_EX); // held until this process closes it or dies; see removeAbandonedTemporaries
    struct stat existing;
    fchmod(fd_, stat(target_.c_str(), &existing) == 0 ? existing.st_mode & 07777 : newFileMode());
}

AtomicFile::~AtomicFile() {
    if (fd_ >= 0) close(fd_);
    if (!committed_ && !temporary_.empty()) unlink(temporary_.c_str());
}

void AtomicFile::write(const void* data, size_t size) { writeAll(fd_, data, size, path_); }

void AtomicFile::commit() {
    // Without fsync a crash soon after the rename can leave an empty file under the old name.
    while (fsync(fd_) != 0)
        if (errno != EINTR) fail(path_, "cannot write", errno);
    int fd = fd_;
    fd_ = -1;
    // Some filesystems (NFS) report a failed write only here; EINTR still closes the file,
    // whose data fsync has already put on the disk.
    if (close(fd) != 0 && errno != EINTR) fail(path_, "cannot write", errno);
    if (rename(temporary_.c_str(), target_.c_str()) != 0) fail(path_, "cannot replace the file", errno);
    committed_ = true;
    int directory = open(directoryOf(target_).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (directory >= 0) {
        fsync(directory); // the rename itself on the disk; not every filesystem can, so unchecked
        close(directory);
    }
}

void writeFileAtomically(const std::string& path, std::string_view bytes) {
    AtomicFile file(path);
    file.write(bytes);
    file.commit();
}

void checkOutputFile(const std::string& path) {
    if (path.empty()) throw OutputError("expected an output file name, got \"\"");
    struct stat st;
    if (stat(path.c_str(), &st) == 0) {
        if (S_ISDIR(st.st_mode)) throw OutputError(path + ": is a directory; expected a file name");
        if (!S_ISREG(st.st_mode)) throw OutputError(path + ": is not a regular file; expected a file name");
    } else if (errno != ENOENT) {
        fail(path, "cannot write here", errno);
    }
    fs::path directory = directoryOf(resolveTarget(path));
    if (stat(directory.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
        throw OutputError(path + ": directory " + directory.string() + " does not exist");
    if (access(directory.c_str(), W_OK | X_OK) != 0)
        fail(path, "directory " + directory.string() + " is not writable", errno);
}

namespace {

struct FileIdentity {
    bool directoryKnown = false, exists = false;
    dev_t directoryDevice = 0, device = 0;
    ino_t directoryInode = 0, inode = 0;
    std::string name;
};

FileIdentity identify(const std::string& path) {
    FileIdentity id;
    fs::path target = resolveTarget(path);
    id.name = target.filename().string();
    struct stat st;
    if (stat(directoryOf(target).c_str(), &st) == 0) {
        id.directoryKnown = true;
        id.directoryDevice = st.st_dev;
        id.directoryInode = st.st_ino;
    }
    if (stat(target.c_str(), &st) == 0) {
        id.exists = true;
        id.device = st.st_dev;
        id.inode = st.st_ino;
    }
    return id;
}

bool sameFile(const FileIdentity& a, const FileIdentity& b) {
    if (a.exists && b.exists && a.device == b.device && a.inode == b.inode) return true;
    return a.directoryKnown && b.directoryKnown && a.directoryDevice == b.directoryDevice &&
           a.directoryInode == b.directoryInode && a.name == b.name;
}

} // namespace

void checkDistinctFiles(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
    std::vector<FileIdentity> seen;
    for (const NamedPath& output : outputs) {
        FileIdentity id = identify(output.path);
        for (size_t i = 0; i < seen.size(); ++i)
            if (sameFile(id, seen[i]))
                throw OutputError(output.what + " " + output.path + ": the same file as " + outputs[i].what + " " +
                                  outputs[i].path + "; expected a file of its own");
        for (const NamedPath& input : inputs)
            if (sameFile(id, identify(input.path)))
                throw OutputError(output.what + " " + output.path + ": the same file as " + input.what + " " + input.path +
                                  ", which it would overwrite; expected another file");
        seen.push_back(id);
    }
}

} // namespace ppmcl
