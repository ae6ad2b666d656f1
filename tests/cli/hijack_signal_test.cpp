// Issue 35: temporaries that cannot be hijacked, and no temporary left by a second signal.
// - A symlink, a FIFO and a file planted at the temporary names the old code would use (through
//   `exec`, so the pid is known) are left as they were; the victim behind the link is untouched
//   and the run neither hangs nor fails (the temporaries are created exclusively, with a random
//   part: io/output_file.h).
// - SIGINT then SIGTERM, together once it writes: the second ends the process at once, with its
//   own line, but after unlinking every temporary (composite, render, flatten, demo).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/child_run.h"
#include "support/frame_sequence.h"
#include "support/test_support.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kTimeout = 120;

// Every temporary (".<stem>.tmp-...") under `dir`.
std::vector<std::string> temporaries(const fs::path& dir) {
    std::vector<std::string> t;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
        const std::string name = e.path().filename().string();
        if (name.rfind(".", 0) == 0 && name.find(".tmp-") != std::string::npos)
            t.push_back(e.path().string());
    }
    return t;
}

class TempHardening : public ::testing::Test {
  protected:
    // Renders big enough that writing a frame's outputs takes more than a moment.
    static void SetUpTestSuite() {
        renders_ = new test::TempDir;
        const auto r = test::run_cli(
            "render --scene castle --size 1024x429 --spp 1 -o " + (renders_->path() / "r").string(),
            kTimeout);
        ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    static void TearDownTestSuite() {
        delete renders_;
        renders_ = nullptr;
    }
    static std::string render(const std::string& name) {
        return (renders_->path() / "r" / name).string();
    }

    std::string write_shot(const json& output) const {
        const json j = {{"rigs",
                         {{{"name", "fg"},
                           {"interaxial", 0.2},
                           {"convergence", 10.0},
                           {"left", render("fg.left.exr")},
                           {"right", render("fg.right.exr")}},
                          {{"name", "bg"},
                           {"interaxial", 1.0},
                           {"convergence", 30.0},
                           {"left", render("bg.left.exr")},
                           {"right", render("bg.right.exr")}}}},
                        {"blends", {{{"start", 20.0}, {"end", 60.0}}}},
                        {"output", output}};
        const fs::path p = dir_ / "shot.json";
        std::ofstream(p) << j.dump(2);
        return p.string();
    }

    // Runs `multirig <args>` from dir_ and, once it writes, sends SIGINT and SIGTERM together:
    // the second signal is the one that ends it. Its exit and stderr.
    test::ChildRun two_signals(const std::vector<std::string>& args) const {
        test::ChildRun r =
            test::run_signalled_while_writing(args, dir_.path(), {SIGINT, SIGTERM}, kTimeout);
        EXPECT_TRUE(r.signalled) << r.err;
        return r;
    }

    // The second signal's exit: 128 + the later of the two, and its one line (the first one
    // asked for a stop at the next block, which never came).
    static void expect_stopped_at_once(const test::ChildRun& r) {
        EXPECT_TRUE(r.exit_code == 130 || r.exit_code == 143) << r.exit_code;
        const std::string name = r.exit_code == 130 ? "SIGINT" : "SIGTERM";
        EXPECT_NE(r.err.find("multirig: stopped at once by a second signal (" + name +
                             "); the unfinished output's temporary files are removed\n"),
                  std::string::npos)
            << r.err;
    }

    test::TempDir dir_;
    static test::TempDir* renders_;
};
test::TempDir* TempHardening::renders_ = nullptr;

}  // namespace

// The issue's repro: `ln -s victim.txt .left.tmp-$(hostname)-$$-0.exr; exec multirig composite`
// wrote the EXR into victim.txt; a FIFO there hung the run. The same at the stamp's temporary.
TEST_F(TempHardening, PlantedTemporariesAtThePredictableNamesAreUntouched) {
    const std::string shot = write_shot({{"left", "comp/left.exr"}, {"right", "comp/right.exr"}});
    fs::create_directories(dir_ / "comp");
    fs::create_directories(dir_ / "shot.stamps");
    std::ofstream(dir_ / "victim.txt") << "precious";
    const std::string host = "$(hostname | tr -- -/ __)";
    const std::string script =
        "cd " + dir_.path().string() + " && exec sh -c '" + "h=" + host + "; t=tmp-$h-$$; " +
        "for n in 0 1 2 3; do ln -s ../victim.txt comp/.left.$t-$n.exr; "
        "mkfifo comp/.right.$t-$n.exr; echo planted > comp/.left.$t-1$n.exr; "
        "ln -s ../victim.txt shot.stamps/.0000.$t-$n.json; done; "
        "exec " +
        std::string(MULTIRIG_CLI) + " composite " + shot + "'";
    const test::RunResult r = test::run_shell(script, kTimeout);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(test::file_bytes(dir_ / "victim.txt"), "precious");
    // All 16 are still there as planted: not followed, not replaced, not removed (not ours).
    const auto planted = temporaries(dir_.path());
    EXPECT_EQ(planted.size(), 16u);
    for (const fs::path p : planted) {
        const auto type = fs::symlink_status(p).type();
        if (p.filename().string().rfind(".right.", 0) == 0)
            EXPECT_EQ(type, fs::file_type::fifo) << p;
        else if (type == fs::file_type::regular)
            EXPECT_EQ(test::file_bytes(p), "planted\n") << p;
        else
            EXPECT_EQ(fs::read_symlink(p), "../victim.txt") << p;
    }
    EXPECT_FALSE(fs::is_symlink(dir_ / "comp" / "left.exr"));
    EXPECT_TRUE(fs::is_regular_file(dir_ / "comp" / "left.exr"));
    EXPECT_TRUE(fs::is_regular_file(dir_ / "shot.stamps" / "0000.json"));
}

TEST_F(TempHardening, CompositeLeavesNoTemporaryOnASecondSignal) {
    const std::string shot = write_shot({{"left", "comp/left.####.exr"},
                                         {"right", "comp/right.####.exr"},
                                         {"preview", "comp/preview.####"}});
    expect_stopped_at_once(
        two_signals({"composite", shot, "--frames", "1-100000", "--stats", "stats.json"}));
    EXPECT_EQ(temporaries(dir_.path()), std::vector<std::string>{});
}

TEST_F(TempHardening, RenderLeavesNoTemporaryOnASecondSignal) {
    expect_stopped_at_once(
        two_signals({"render", "--scene", "castle", "--size", "4096x1716", "--spp", "2", "-o", "out"}));
    EXPECT_EQ(temporaries(dir_.path()), std::vector<std::string>{});
}

TEST_F(TempHardening, FlattenLeavesNoTemporaryOnASecondSignal) {
    // Many inputs (the same passes again) make one flatten long enough.
    std::vector<std::string> args{"flatten"};
    for (int i = 0; i < 40; ++i) {
        args.push_back(render("fg.left.exr"));
        args.push_back(render("bg.left.exr"));
    }
    for (const char* a : {"-o", "flat.exr", "--threads", "1"}) args.push_back(a);
    expect_stopped_at_once(two_signals(args));
    EXPECT_EQ(temporaries(dir_.path()), std::vector<std::string>{});
}

TEST_F(TempHardening, DemoStopsOnASignalAndLeavesNoTemporary) {
    expect_stopped_at_once(
        two_signals({"demo", "-o", "demo", "--size", "1024x429", "--spp", "2"}));
    EXPECT_EQ(temporaries(dir_.path()), std::vector<std::string>{});
}

// One signal: the demo (which had no handling: SIGTERM left .linear.left.tmp-...exr) stops at
// the next block of rows with the CLI's line.
TEST_F(TempHardening, DemoStopsCleanlyOnSigterm) {
    const test::ChildRun r = test::run_signalled_while_writing(
        {"demo", "-o", "demo", "--size", "1024x429", "--spp", "2"}, dir_.path(), {SIGTERM}, kTimeout);
    ASSERT_TRUE(r.signalled) << r.err;
    EXPECT_EQ(r.exit_code, 143) << r.err;
    EXPECT_NE(r.err.find("multirig: stopped by SIGTERM"), std::string::npos) << r.err;
    EXPECT_EQ(temporaries(dir_.path()), std::vector<std::string>{});
}

}  // namespace multirig
