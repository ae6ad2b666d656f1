// `multirig analyze` on design.md 3.1's example rigs: the table, the JSON verdicts and the SVG.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/test_support.h"

namespace multirig {
using nlohmann::json;

namespace {
// W=2048, f=1800, rig 1 b=0.2 zc=10, rig 2 b=1.0 zc=30, blend [20, 60), ratio 1.
std::string write_shot(const test::TempDir& dir, double tension, const std::string& shape) {
    json j = {{"camera", {{"width", 2048}, {"height", 858}, {"focal_px", 1800}}},
              {"rigs",
               {{{"name", "fg"}, {"interaxial", 0.2}, {"convergence", 10}, {"left", "a.exr"},
                 {"right", "b.exr"}},
                {{"name", "bg"}, {"interaxial", 1.0}, {"convergence", 30}, {"left", "c.exr"},
                 {"right", "d.exr"}}}},
              {"blends", {{{"start", 20}, {"end", 60}, {"tension", tension}, {"shape", shape}}}},
              {"output", {{"left", "l.exr"}}}};
    std::string p = (dir.path() / "shot.json").string();
    std::ofstream(p) << j.dump();
    return p;
}
}  // namespace

TEST(AnalyzeCli, ReportsTheReversalOfTensionOneAndTheMonotoneDefault) {
    test::TempDir dir;
    auto r = test::run_cli("analyze " + write_shot(dir, 1.0, "bezier") + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    json j = json::parse(r.out);
    const json& b = j["blends"][0];
    EXPECT_FALSE(b["monotone"].get<bool>());
    ASSERT_EQ(b["reversals"].size(), 1u);
    // design.md: p_c falls from 22.59 px at z=31.9 to 22.50 at z=40. Those are two samples of
    // the curve; p_c's exact maximum and minimum (blend_analysis_test derives them) are at
    // z = 33.342 and 38.874, and the reported reversal is that range.
    EXPECT_NEAR(b["reversals"][0][0].get<double>(), 33.342, 0.01);
    EXPECT_NEAR(b["reversals"][0][1].get<double>(), 38.874, 0.01);
    EXPECT_LT(b["slope_jump_start"].get<double>(), 1e-6);  // bezier: C1
    // The blend's options are reported (design.md 3.6: the defaults, as the shot gives none).
    EXPECT_EQ(b["resample"], "linear");
    EXPECT_EQ(b["visibility"], true);
    // Each rig's clipping planes from the blend (design.md 2): fg [0, 60), bg [20, inf).
    EXPECT_EQ(j["rigs"], json::parse(R"([{"name": "fg", "near": 0.0, "far": 60.0},
                                         {"name": "bg", "near": 20.0, "far": null}])"));

    r = test::run_cli("analyze " + write_shot(dir, 2.0 / 3.0, "bezier") + " --svg " +
                      (dir.path() / "a.svg").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("monotone: yes"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("(C1)"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("clipping planes (design.md 2): fg [0, 60), bg [20, inf)\n"),
              std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find("resample linear, visibility true"), std::string::npos) << r.out;
    // The table's p_c at z = 40 is design.md's 24.0 px.
    EXPECT_NE(r.out.find("   40.000"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("24.000\n"), std::string::npos) << r.out;
    std::ifstream svg(dir.path() / "a.svg");
    std::string text((std::istreambuf_iterator<char>(svg)), {});
    EXPECT_EQ(text.rfind("<svg", 0), 0u);
    EXPECT_NE(text.find("polyline"), std::string::npos);

    r = test::run_cli("analyze " + write_shot(dir, 2.0 / 3.0, "linear"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("(not C1)"), std::string::npos) << r.out;
}

TEST(AnalyzeCli, BadShotExitsTwo) {
    test::TempDir dir;
    auto r = test::run_cli("analyze " + write_shot(dir, 0.0, "bezier"));
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("blends[0].tension"), std::string::npos) << r.err;
}

// The SVG is analyze's one output: never the shot file nor one of its renders.
TEST(AnalyzeCli, SvgReplacesNoFileOfTheShot) {
    test::TempDir dir;
    const std::string shot = write_shot(dir, 2.0 / 3.0, "bezier");
    const std::string render = (dir.path() / "a.exr").string();
    std::ofstream(render) << "a render";
    std::ifstream before(shot);
    const std::string text((std::istreambuf_iterator<char>(before)), {});
    auto r = test::run_cli("analyze " + shot + " --svg " + shot);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("--svg: '" + shot + "' must end in .svg"), std::string::npos) << r.err;
    r = test::run_cli("analyze " + shot + " --svg " + render);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("must end in .svg"), std::string::npos) << r.err;
    // An .svg that is an input all the same (a symlink to the shot).
    const auto link = dir.path() / "shot.svg";
    std::filesystem::create_symlink(shot, link);
    r = test::run_cli("analyze " + shot + " --svg " + link.string());
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("an output never replaces an input"), std::string::npos) << r.err;
    std::ifstream after(shot);
    EXPECT_EQ(std::string((std::istreambuf_iterator<char>(after)), {}), text);
    std::ifstream kept(render);
    EXPECT_EQ(std::string((std::istreambuf_iterator<char>(kept)), {}), "a render");
}

}  // namespace multirig
