// Every file ppmcl writes (images, stats JSON, bench CSV and plot, tuning and program caches)
// is replaced whole or not at all: the bytes go to a temporary file beside the target, each
// write is checked, the file is flushed to the disk and then renamed over the target. A full
// disk, an I/O error or a kill leave the previous file as it was.
#pragma once
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "util/errors.h"

namespace ppmcl {


// One file being written. The temporary is ".ppmcl-HHHHHHHH-PID-XXXXXX" in the target's
// directory: short and of fixed length, so any name the filesystem allows for the target
// works; HHHHHHHH hashes the target's name and PID is the writer's, so that the next writer
// of the same target finds the temporaries of writers that were killed and removes those
// (their process gone and their lock released), never one still being written.
class AtomicFile {
public:
    explicit AtomicFile(const std::string& path); // throws OutputError
    ~AtomicFile(); // not committed: the temporary is removed, the target left as it was
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    void write(const void* data, size_t size); // throws OutputError
    void write(std::string_view bytes) { write(bytes.data(), bytes.size()); }
    // Flushes to the disk and renames over the target; throws OutputError.
    void commit();
    const std::string& temporaryPath() const { return temporary_; }

private:
    std::string path_;     // as the user gave it, for messages
    std::string target_;   // what is replaced: a symlink's target, not the link
    std::string temporary_;
    int fd_ = -1;
    bool committed_ = false;
};

void writeFileAtomically(const std::string& path, std::string_view bytes);

// Writes all `size` bytes to `fd` through short writes and interrupted calls; throws
// OutputError naming `name` and the system's reason (ENOSPC, EIO, ...).
void writeAll(int fd, const void* data, size_t size, const std::string& name);

// Checked before the work starts, so a render or benchmark is not wasted on an output it
// cannot write: throws OutputError if `path` is a directory or another non-regular file, or
// its directory is missing or not writable.
void checkOutputFile(const std::string& path);

struct NamedPath {
    std::string what; // how the user gave it, e.g. "--stats-json"
    std::string path;
};
// Throws OutputError if two `outputs` are one file, or an output is one of the `inputs`.
// Compared as the directory's device and inode with the name (so "./a" and "/dir/a", or a
// symlink and its target, are one) or, where both exist, the files' device and inode.
void checkDistinctFiles(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs = {});

} // namespace ppmcl
