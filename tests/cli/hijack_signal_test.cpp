// Issue 35: temporaries that cannot be hijacked, and no temporary left by a second signal.
// - A symlink, a FIFO and a file planted at the temporary names the old code would use (through
//   `exec`, so the pid is known) are left as they were; the victim behind the link is untouched
//   and the run neither hangs nor fails (the temporaries are created exclusively, with a random
//   part: io/output_file.h).
// - SIGINT then SIGTERM 50 ms apart: the second ends the process at once, but after unlinking
//   every temporary (composite, render, flatten, demo).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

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
    // Renders big enough that a frame takes longer than the signals' 50 ms.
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

    // Runs `multirig <args>` in the background from dir_, sends SIGINT after `after` seconds and
    // SIGTERM 50 ms later; returns its exit status.
    int two_signals(const std::string& args, const std::string& after = "1") const {
        const std::string script = "cd " + dir_.path().string() + " && " +
                                   std::string(MULTIRIG_CLI) + " " + args +
                                   " 2>/dev/null & p=$!; sleep " + after +
                                   "; kill -INT $p; sleep 0.05; kill -TERM $p; wait $p; "
                                   "exit $?";
        return test::run_shell(script, kTimeout).exit_code;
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
    const int rc = two_signals("composite " + shot + " --frames 1-100000 --stats stats.json");
    EXPECT_TRUE(rc == 130 || rc == 143) << rc;
    EXPECT_EQ(temporaries(dir_.path()), std::vector<std::string>{});
}

TEST_F(TempHardening, RenderLeavesNoTemporaryOnASecondSignal) {
    const int rc = two_signals("render --scene castle --size 4096x1716 --spp 2 -o out", "0.5");
    EXPECT_TRUE(rc == 130 || rc == 143) << rc;
    EXPECT_EQ(temporaries(dir_.path()), std::vector<std::string>{});
}

TEST_F(TempHardening, FlattenLeavesNoTemporaryOnASecondSignal) {
    // Many inputs (the same passes again) make one flatten long enough.
    std::string inputs;
    for (int i = 0; i < 40; ++i)
        inputs += render("fg.left.exr") + " " + render("bg.left.exr") + " ";
    const int rc = two_signals("flatten " + inputs + "-o flat.exr --threads 1", "0.3");
    EXPECT_TRUE(rc == 130 || rc == 143 || rc == 0) << rc;
    EXPECT_EQ(temporaries(dir_.path()), std::vector<std::string>{});
}

TEST_F(TempHardening, DemoStopsOnASignalAndLeavesNoTemporary) {
    const int rc = two_signals("demo -o demo --size 1024x429 --spp 2", "0.5");
    EXPECT_TRUE(rc == 130 || rc == 143) << rc;
    EXPECT_EQ(temporaries(dir_.path()), std::vector<std::string>{});
}

// One signal: the demo (which had no handling: SIGTERM left .linear.left.tmp-...exr) stops at
// the next block of rows with the CLI's line.
TEST_F(TempHardening, DemoStopsCleanlyOnSigterm) {
    const std::string script = "cd " + dir_.path().string() + " && " + std::string(MULTIRIG_CLI) +
                               " demo -o demo --size 1024x429 --spp 2 & p=$!; sleep 0.5; "
                               "kill -TERM $p; wait $p";
    const test::RunResult r = test::run_shell(script, kTimeout);
    EXPECT_EQ(r.exit_code, 143) << r.err;
    EXPECT_NE(r.err.find("multirig: stopped by SIGTERM"), std::string::npos) << r.err;
    EXPECT_EQ(temporaries(dir_.path()), std::vector<std::string>{});
}

}  // namespace multirig
