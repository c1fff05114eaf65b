// The one writer of every output file: whole or not at all, every failure reported with the
// system's reason, and no temporary left behind, not even by a writer that was killed.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "scratch_files.h"
#include "small_filesystem.h"
#include "util/atomic_file.h"

using namespace ppmcl;
using ppmcl::testing::contents;
using ppmcl::testing::freshDirectory;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> temporaries(const fs::path& directory) {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(directory))
        if (entry.path().filename().string().rfind(".ppmcl-", 0) == 0) names.push_back(entry.path().filename().string());
    return names;
}

// A writer that dies by SIGKILL in the middle of writing `path`, as a render killed by the
// OOM killer or `kill -9` does; returns the temporary it left.
std::string killedWriter(const fs::path& path) {
    int channel[2];
    EXPECT_EQ(pipe(channel), 0);
    pid_t child = fork();
    if (child == 0) {
        AtomicFile file(path.string());
        file.write("half of it");
        std::string name = file.temporaryPath();
        if (write(channel[1], name.data(), name.size()) != ssize_t(name.size())) _exit(1);
        close(channel[1]);
        raise(SIGKILL);
    }
    close(channel[1]);
    char buffer[4096];
    ssize_t n = read(channel[0], buffer, sizeof buffer);
    close(channel[0]);
    int status = 0;
    waitpid(child, &status, 0);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    return n > 0 ? std::string(buffer, size_t(n)) : std::string();
}

} // namespace

TEST(AtomicFile, ReplacesTheFileWholeAndLeavesNoTemporary) {
    fs::path directory = freshDirectory("atomic-whole"), target = directory / "figures.json";
    std::ofstream(target) << "old";
    writeFileAtomically(target.string(), "new contents");
    EXPECT_EQ(contents(target), "new contents");
    EXPECT_TRUE(temporaries(directory).empty());
}

TEST(AtomicFile, WritesToAFullDeviceFailWithItsReason) {
    // /dev/full accepts the open and refuses every write with ENOSPC, as a full disk does.
    int fd = open("/dev/full", O_WRONLY);
    ASSERT_GE(fd, 0);
    try {
        writeAll(fd, "bytes", 5, "out.png");
        ADD_FAILURE() << "a write to /dev/full succeeded";
    } catch (const OutputError& e) {
        EXPECT_STREQ(e.what(), "out.png: cannot write: No space left on device");
    }
    close(fd);
}

TEST(AtomicFile, AFullFilesystemKeepsTheOldFile) {
    ppmcl::testing::SmallFilesystem disk("atomic");
    if (!disk.mounted()) GTEST_SKIP() << disk.whyNot();
    fs::path target = disk.path() / "image.png";
    std::ofstream(target) << "the previous good image";
    ASSERT_TRUE(disk.fill());
    try {
        writeFileAtomically(target.string(), std::string(20000, 'x'));
        ADD_FAILURE() << "writing to a full filesystem succeeded";
    } catch (const OutputError& e) {
        EXPECT_EQ(std::string(e.what()), target.string() + ": cannot write: No space left on device");
    }
    EXPECT_EQ(contents(target), "the previous good image");
    EXPECT_TRUE(temporaries(disk.path()).empty());
}

TEST(AtomicFile, ReplacingADirectoryFailsWithItsReason) {
    fs::path directory = freshDirectory("atomic-directory"), target = directory / "out.exr";
    fs::create_directories(target);
    try {
        writeFileAtomically(target.string(), "image");
        ADD_FAILURE() << "a directory was replaced";
    } catch (const OutputError& e) {
        EXPECT_EQ(std::string(e.what()), target.string() + ": cannot replace the file: Is a directory");
    }
    EXPECT_TRUE(temporaries(directory).empty());
}

TEST(AtomicFile, TheLongestNameTheFilesystemAllowsWorks) {
    fs::path directory = freshDirectory("atomic-long"), target = directory / (std::string(251, 'n') + ".png");
    writeFileAtomically(target.string(), "image");
    EXPECT_EQ(contents(target), "image");
}

TEST(AtomicFile, AKilledWritersTemporaryIsRemovedByTheNextWriteOfTheSameFile) {
    fs::path directory = freshDirectory("atomic-killed"), target = directory / "render.exr", other = directory / "other.exr";
    std::string left = killedWriter(target), otherLeft = killedWriter(other);
    ASSERT_TRUE(fs::exists(left)) << "the killed writer left no temporary to clean up";
    writeFileAtomically(target.string(), "image");
    EXPECT_FALSE(fs::exists(left));
    EXPECT_TRUE(fs::exists(otherLeft)) << "only the same output's temporaries are cleaned up with it";
    writeFileAtomically(other.string(), "image");
    EXPECT_TRUE(temporaries(directory).empty());
}

TEST(AtomicFile, ATemporaryStillBeingWrittenIsKept) {
    fs::path directory = freshDirectory("atomic-live"), target = directory / "render.exr";
    AtomicFile snapshot(target.string());
    snapshot.write("snapshot");
    writeFileAtomically(target.string(), "final");
    ASSERT_TRUE(fs::exists(snapshot.temporaryPath()));
    snapshot.commit();
    EXPECT_EQ(contents(target), "snapshot");
}

TEST(AtomicFile, AnUncommittedFileLeavesTheTargetAlone) {
    fs::path directory = freshDirectory("atomic-abandoned"), target = directory / "out.csv";
    std::ofstream(target) << "old";
    {
        AtomicFile file(target.string());
        file.write("new, but the work failed");
    }
    EXPECT_EQ(contents(target), "old");
    EXPECT_TRUE(temporaries(directory).empty());
}

TEST(AtomicFile, KeepsTheModeOfTheFileItReplaces) {
    fs::path directory = freshDirectory("atomic-mode"), target = directory / "shared.png";
    std::ofstream(target) << "old";
    fs::permissions(target, fs::perms(0640));
    writeFileAtomically(target.string(), "new");
    EXPECT_EQ(fs::status(target).permissions() & fs::perms::all, fs::perms(0640));
    // A new file is readable as one from open(0666) would be, not mkstemp's 0600.
    mode_t mask = umask(022);
    umask(mask);
    writeFileAtomically((directory / "new.png").string(), "new");
    EXPECT_EQ(fs::status(directory / "new.png").permissions() & fs::perms::all, fs::perms(0666 & ~mask));
}

TEST(AtomicFile, ASymlinkedOutputReplacesTheFileItNames) {
    fs::path directory = freshDirectory("atomic-symlink"), real = directory / "real.png", link = directory / "link.png";
    std::ofstream(real) << "old";
    fs::create_symlink(real, link);
    writeFileAtomically(link.string(), "new");
    EXPECT_TRUE(fs::is_symlink(link));
    EXPECT_EQ(contents(real), "new");
    fs::create_symlink("later.png", directory / "ahead.png"); // its file does not exist yet
    writeFileAtomically((directory / "ahead.png").string(), "first");
    EXPECT_TRUE(fs::is_symlink(directory / "ahead.png"));
    EXPECT_EQ(contents(directory / "later.png"), "first");
}

TEST(OutputChecks, RefuseWhatCouldNotBeWritten) {
    fs::path directory = freshDirectory("atomic-checks");
    fs::create_directories(directory / "a-directory.exr");
    auto message = [](const std::string& path) {
        try {
            checkOutputFile(path);
        } catch (const OutputError& e) {
            return std::string(e.what());
        }
        return std::string("accepted");
    };
    EXPECT_EQ(message((directory / "a-directory.exr").string()), (directory / "a-directory.exr").string() + ": is a directory; expected a file name");
    EXPECT_EQ(message("/dev/null"), "/dev/null: is not a regular file; expected a file name");
    EXPECT_EQ(message((directory / "missing" / "x.csv").string()),
              (directory / "missing" / "x.csv").string() + ": directory " + (directory / "missing").string() + " does not exist");
    EXPECT_EQ(message((directory / "new.csv").string()), "accepted");
}

TEST(OutputChecks, TheSameFileTwiceIsRefusedHoweverItIsNamed) {
    fs::path directory = freshDirectory("atomic-distinct");
    std::ofstream(directory / "scene.json") << "{}";
    fs::create_symlink(directory / "out.png", directory / "alias.png");
    fs::path here = fs::current_path();
    fs::current_path(directory);
    auto refused = [](const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
        try {
            checkDistinctFiles(outputs, inputs);
        } catch (const OutputError&) {
            return true;
        }
        return false;
    };
    std::vector<NamedPath> scene = {{"the scene", (directory / "scene.json").string()}};
    EXPECT_TRUE(refused({{"-o", "out.png"}, {"--stats-json", "./out.png"}}, scene));
    EXPECT_TRUE(refused({{"-o", "out.png"}, {"--stats-json", (directory / "out.png").string()}}, scene));
    EXPECT_TRUE(refused({{"-o", "alias.png"}, {"-o", "out.png"}}, scene));
    EXPECT_TRUE(refused({{"--stats-json", "scene.json"}}, scene));
    EXPECT_FALSE(refused({{"-o", "out.png"}, {"-o", "out.exr"}, {"--stats-json", "out.json"}}, scene));
    fs::current_path(here);
}
