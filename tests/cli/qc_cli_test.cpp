// `multirig qc` end to end on a rendered castle frame: the table, the JSON, the exit code that
// follows the limits (0 within, 1 outside, 2 bad input), the stamps it reads, and every bad QC key
// of a shot (one line naming the JSON path, exit 2, for `qc` and `composite` alike).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/test_support.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;
using test::run_cli;
using test::TempDir;

namespace {

constexpr int kWidth = 80;

class QcCli : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        renders_ = new TempDir;
        const auto r = run_cli("render --scene castle --size 80x40 --spp 1 -o " +
                               (renders_->path() / "r").string());
        ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    static void TearDownTestSuite() {
        delete renders_;
        renders_ = nullptr;
    }
    json shot() const {
        return test::castle_shot((renders_->path() / "r").string(),
                                 {{"left", "comp/left.exr"}, {"right", "comp/right.exr"}});
    }
    std::string write_shot(const json& j, const std::string& name = "shot.json") {
        const fs::path p = dir_ / name;
        std::ofstream(p) << j.dump(2);
        return p.string();
    }
    json qc_json(const std::string& shot, int expect_exit) {
        const auto r = run_cli("qc " + shot + " --json --threads 2", 120);
        EXPECT_EQ(r.exit_code, expect_exit) << r.err;
        return json::parse(r.out);
    }
    static TempDir* renders_;
    TempDir dir_;
};
TempDir* QcCli::renders_ = nullptr;

// Limits the frame exceeds: exit 1; the same frame with limits around its extremes and a
// floating window that fixes its violations: exit 0.
TEST_F(QcCli, ExitCodeFollowsTheLimits) {
    json j = shot();
    j["qc"] = {{"min_pct", -0.01}, {"max_pct", 0.01}};
    const json narrow = qc_json(write_shot(j), 1);
    ASSERT_EQ(narrow["frames"].size(), 1u);
    const json& q = narrow["frames"][0]["qc"];
    EXPECT_EQ(narrow["frames"][0]["from"], "composite");
    EXPECT_FALSE(q["budget_ok"]);
    EXPECT_FALSE(fs::exists(dir_ / "comp" / "left.exr"));  // nothing written
    const double lo = q["parallax_pct"]["min"], hi = q["parallax_pct"]["max"];
    j["qc"] = {{"min_pct", lo - 0.5}, {"max_pct", hi + 0.5}};
    j["output"]["floating_window"] = "auto";
    const json wide = qc_json(write_shot(j), 0);
    EXPECT_TRUE(wide["within_limits"]) << wide.dump();
    // The table says the same, one row for the frame and a summary.
    const auto table = run_cli("qc " + write_shot(j) + " --threads 2", 120);
    EXPECT_EQ(table.exit_code, 0) << table.err;
    EXPECT_NE(table.out.find("every frame within the limits"), std::string::npos) << table.out;
}

// After composite, qc reads the stamp: the same figures, no composite.
TEST_F(QcCli, ReadsTheStampOfAComposite) {
    const std::string s = write_shot(shot());
    const auto first = run_cli("qc " + s + " --json --threads 2", 120);
    ASSERT_TRUE(first.exit_code == 0 || first.exit_code == 1) << first.err;
    const json before = json::parse(first.out);
    EXPECT_EQ(first.exit_code, before["within_limits"] ? 0 : 1);
    ASSERT_EQ(
        run_cli("composite " + s + " --threads 2 --stats " + (dir_ / "stats.json").string(), 120)
            .exit_code,
        0);
    const json after = qc_json(s, before["within_limits"] ? 0 : 1);
    EXPECT_EQ(after["frames"][0]["from"], "stamp");
    EXPECT_EQ(after["frames"][0]["qc"], before["frames"][0]["qc"]);
    std::ifstream in(dir_ / "stats.json");
    const json stats = json::parse(in);
    EXPECT_EQ(stats[0]["qc"], before["frames"][0]["qc"]);
}

// Bad QC keys: one line naming the JSON path and what is wrong, exit 2, for qc and composite.
TEST_F(QcCli, BadLimitsAndWindowsAreOneLine) {
    struct Case {
        json qc;
        json window;
        std::string message;
    };
    const std::vector<Case> cases = {
        {{{"limits", "imax"}}, nullptr, "qc.limits: 'imax' is not one of tv, cinema, numbers"},
        {{{"min_pct", 2}, {"max_pct", 2}}, nullptr, "qc.min_pct: must be below max_pct (2 >= 2)"},
        {{{"min_pct", 3}, {"max_pct", -1}}, nullptr, "qc.min_pct: must be below max_pct"},
        {{{"limits", "cinema"}, {"screen_width_m", 0}},
         nullptr,
         "qc.screen_width_m: must be > 0 (metres)"},
        {{{"limits", "cinema"}, {"screen_width_m", -12}},
         nullptr,
         "qc.screen_width_m: must be > 0 (metres)"},
        {{{"limits", "tv"}, {"screen_width_m", 12}},
         nullptr,
         "qc.screen_width_m: is only for \"limits\": \"cinema\""},
        {nullptr, kWidth / 2 + 1,
         "output.floating_window: 41 px is wider than half the image (40 px)"},
        {nullptr, "wide", "output.floating_window: must be a width in whole pixels"},
    };
    for (const Case& c : cases) {
        json j = shot();
        if (!c.qc.is_null()) j["qc"] = c.qc;
        if (!c.window.is_null()) j["output"]["floating_window"] = c.window;
        const std::string s = write_shot(j);
        for (const char* command : {"qc ", "composite "}) {
            const auto r = run_cli(std::string(command) + s, 120);
            EXPECT_EQ(r.exit_code, 2) << command << c.message << "\n" << r.err;
            EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
            EXPECT_NE(r.err.find(s + ": " + c.message), std::string::npos) << r.err;
        }
        EXPECT_FALSE(fs::exists(dir_ / "comp" / "left.exr"));
    }
}

}  // namespace
}  // namespace multirig
