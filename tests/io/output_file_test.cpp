// Temporary output files that cannot be hijacked (io/output_file.h, issue 35): each is created
// exclusively under a name with a random part and written through its own descriptor, so that a
// symlink, a FIFO or a file planted at a temporary name is never followed, blocked on or
// overwritten; a signal handler can unlink every live temporary. And reading: a FIFO given as a
// file the project reads is refused without blocking (base/regular_file.h).
#include "multirig/io/output_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <sstream>

#include "multirig/base/error.h"
#include "multirig/base/regular_file.h"
#include "support/frame_sequence.h"
#include "support/test_support.h"

namespace multirig {
namespace fs = std::filesystem;

namespace {
// The temporaries beside `final` (".<stem>.tmp-...").
std::vector<std::string> temporaries(const fs::path& dir) {
    std::vector<std::string> t;
    for (const std::string& name : test::list_dir(dir))
        if (name.rfind(".", 0) == 0 && name.find(".tmp-") != std::string::npos) t.push_back(name);
    return t;
}
}  // namespace

TEST(OutputFile, ExclusiveCreationRefusesALinkAFifoAndAFile) {
    test::TempDir dir;
    std::ofstream(dir / "victim.txt") << "precious";
    fs::create_symlink("victim.txt", dir / "link");
    fs::create_symlink("nowhere", dir / "dangling");
    ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0600), 0);
    std::ofstream(dir / "file") << "planted";
    for (const char* name : {"link", "dangling", "fifo", "file"}) {
        SCOPED_TRACE(name);
        errno = 0;
        EXPECT_EQ(create_exclusive(dir / name), -1);  // a FIFO: refused, not opened (no hang)
        EXPECT_EQ(errno, EEXIST);
    }
    EXPECT_EQ(test::file_bytes(dir / "victim.txt"), "precious");
    EXPECT_EQ(test::file_bytes(dir / "file"), "planted");
    EXPECT_FALSE(fs::exists(dir / "nowhere"));
    const int fd = create_exclusive(dir / "new");
    ASSERT_GE(fd, 0);
    ::close(fd);
    EXPECT_TRUE(fs::is_regular_file(dir / "new"));
}

// The names the old code used (".<stem>.tmp-<host>-<pid>-<n><ext>", n from 0) can be planted by
// anyone who knows the pid; the names now have 64 random bits, and whatever is planted at any
// ".<stem>.tmp-*" name is left as it was: the victim behind a symlink is never written.
TEST(OutputFile, PlantedTemporariesAreNeverFollowedOrReplaced) {
    test::TempDir dir;
    std::ofstream(dir / "victim.txt") << "precious";
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    std::string h(host);
    for (char& c : h)
        if (c == '-' || c == '/') c = '_';
    const std::string old = ".left.tmp-" + h + "-" + std::to_string(getpid()) + "-";
    fs::create_symlink("victim.txt", dir / (old + "0.json"));
    ASSERT_EQ(::mkfifo((dir / (old + "1.json")).c_str(), 0600), 0);
    std::ofstream(dir / (old + "2.json")) << "planted";
    const auto planted = temporaries(dir.path());
    for (int i = 0; i < 3; ++i) write_text_file(dir / "left.json", "{}\n");
    EXPECT_EQ(test::file_bytes(dir / "victim.txt"), "precious");
    EXPECT_EQ(test::file_bytes(dir / (old + "2.json")), "planted");
    EXPECT_TRUE(fs::is_symlink(dir / (old + "0.json")));
    EXPECT_EQ(temporaries(dir.path()), planted);
    EXPECT_EQ(test::file_bytes(dir / "left.json"), "{}\n");
    EXPECT_FALSE(fs::is_symlink(dir / "left.json"));
}

TEST(OutputFile, TemporaryNamesHaveARandomPart) {
    test::TempDir dir;
    OutputFile a(dir / "x.exr"), b(dir / "x.exr");
    EXPECT_NE(a.temp_path(), b.temp_path());
    const std::string name = a.temp_path().filename().string();
    const std::string random = name.substr(name.rfind('-') + 1, 16);  // "<random>.exr"
    EXPECT_EQ(random.size(), 16u) << name;
    EXPECT_EQ(random.find_first_not_of("0123456789abcdef"), std::string::npos) << name;
    struct stat st {};
    ASSERT_EQ(::fstat(a.fd(), &st), 0);
    EXPECT_TRUE(S_ISREG(st.st_mode));
}

// A symlink at the final name is replaced by the output; its target is not written.
TEST(OutputFile, AFinalNameThatIsASymlinkIsReplacedNotFollowed) {
    test::TempDir dir;
    std::ofstream(dir / "victim.txt") << "precious";
    fs::create_symlink("victim.txt", dir / "out.json");
    write_text_file(dir / "out.json", "new\n");
    EXPECT_EQ(test::file_bytes(dir / "victim.txt"), "precious");
    EXPECT_FALSE(fs::is_symlink(dir / "out.json"));
    EXPECT_EQ(test::file_bytes(dir / "out.json"), "new\n");
}

// What a signal handler calls before the process ends: every live temporary goes.
TEST(OutputFile, RemoveTemporariesNowUnlinksEveryLiveTemporary) {
    test::TempDir dir;
    {
        OutputFile a(dir / "a.exr"), b(dir / "b.exr");
        OutputFile c(dir / "c.exr");
        ASSERT_TRUE(write_all(c.fd(), "c", 1));
        c.commit();
        EXPECT_EQ(temporaries(dir.path()).size(), 2u);
        remove_temporaries_now();
        EXPECT_TRUE(temporaries(dir.path()).empty());
    }
    EXPECT_EQ(test::list_dir(dir.path()), std::vector<std::string>{"c.exr"});
}

TEST(RegularFile, AFifoAFolderAndAnUnreadableFileAreRefusedWithoutBlocking) {
    test::TempDir dir;
    const std::string fifo = (dir / "shot.json").string();
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    try {
        read_regular_file(fifo, 1 << 20, "a shot file");
        FAIL() << "a FIFO was read";
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()), fifo + ": not a regular file");
    }
    try {
        read_regular_file(dir.path().string(), 1 << 20, "a shot file");
        FAIL() << "a folder was read";
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()), dir.path().string() + ": is a folder, not a regular file");
    }
    fs::create_symlink("loop", dir / "loop");
    try {
        read_regular_file((dir / "loop").string(), 1 << 20, "a shot file");
        FAIL() << "a symlink loop was read";
    } catch (const Error& e) {
        EXPECT_EQ(
            std::string(e.what()),
            (dir / "loop").string() + ": cannot open file: Too many levels of symbolic links");
    }
    std::ofstream(dir / "ok.json") << "{}";
    EXPECT_EQ(read_regular_file((dir / "ok.json").string(), 1 << 20, "a shot file"), "{}");
}

}  // namespace multirig
