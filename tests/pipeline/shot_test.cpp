#include "multirig/pipeline/shot.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "multirig/base/error.h"
#include "multirig/pipeline/frame_outputs.h"
#include "multirig/stereo/rig_config.h"
#include "support/test_support.h"

namespace multirig {
using nlohmann::json;

namespace {
json example() {
    return json::parse(R"({
      "camera": {"width": 2048, "height": 858, "focal_px": 1800},
      "depth": "planar",
      "rigs": [
        {"name": "fg", "interaxial": 0.2, "convergence": 10.0,
         "left": "renders/fg.left.####.exr",
         "right": ["renders/fg.right.####.exr", "renders/fx.right.####.exr"]},
        {"name": "bg", "interaxial": 1.0, "hit_px": 60.0, "views": "renders/bg.####.exr"}
      ],
      "blends": [{"start": 20.0, "end": 60.0, "shape": "bezier", "ratio": 1.0, "tension": 0.6667,
                  "weights": "linear", "alpha": "mix"}],
      "engine": "auto",
      "output": {"left": "comp/left.####.exr", "right": "comp/right.####.exr",
                 "stereo": "comp/stereo.####.exr", "deep": false, "parallax": false,
                 "preview": "comp/preview.####"}
    })");
}

std::string error_of(const json& j) {
    try {
        parse_shot(j, "/shots/a/shot.json");
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}
}  // namespace

// The issue's example, key for key.
TEST(Shot, ParsesTheDocumentedExample) {
    Shot s = parse_shot(example(), "/shots/a/shot.json");
    ASSERT_TRUE(s.camera);
    EXPECT_EQ(s.camera->width, 2048);
    ASSERT_EQ(s.rigs.size(), 2u);
    EXPECT_DOUBLE_EQ(s.rigs[0].rig.hit_px, 1800 * 0.2 / 10.0);
    EXPECT_EQ(s.rigs[0].convergence, 10.0);
    EXPECT_DOUBLE_EQ(s.rigs[1].rig.hit_px, 60.0);
    EXPECT_FALSE(s.rigs[1].convergence);
    EXPECT_EQ(s.rigs[0].eyes[0].passes, std::vector<std::string>{"/shots/a/renders/fg.left.####.exr"});
    EXPECT_EQ(s.rigs[0].eyes[1].passes.size(), 2u);
    EXPECT_EQ(s.rigs[1].eyes[1].passes, std::vector<std::string>{"/shots/a/renders/bg.####.exr"});
    EXPECT_EQ(s.rigs[1].eyes[1].view, "right");
    ASSERT_EQ(s.blends.size(), 1u);
    EXPECT_EQ(s.blends[0].shape, RayShape::Bezier);
    EXPECT_DOUBLE_EQ(s.blends[0].tension, 0.6667);
    EXPECT_EQ(s.engine, EngineKind::Auto);
    EXPECT_EQ(s.output.stereo, "/shots/a/comp/stereo.####.exr");
    EXPECT_TRUE(s.has_frame_patterns());
}

TEST(Shot, ErrorsNameTheFileAndJsonPath) {
    json j = example();
    j["blends"][0]["shape"] = "curvy";
    EXPECT_EQ(error_of(j),
              "/shots/a/shot.json: blends[0].shape: must be one of linear, bezier, hard");
    j = example();
    j["rigs"][1]["interaxial"] = 0;
    EXPECT_EQ(error_of(j), "/shots/a/shot.json: rigs[1].interaxial: must be > 0");
    j = example();
    j["blends"].push_back(j["blends"][0]);
    EXPECT_EQ(error_of(j), "/shots/a/shot.json: blends: has 2 blends for 2 rigs (needs one per "
                           "neighbouring pair)");
    j = example();
    j["rigs"][0].erase("left");
    EXPECT_EQ(error_of(j), "/shots/a/shot.json: rigs[0].left: missing");
    j = example();
    j["rigs"][1]["left"] = "x.exr";
    EXPECT_EQ(error_of(j), "/shots/a/shot.json: rigs[1]: give either \"left\" and \"right\", or "
                           "\"views\" (a multi-view file)");
    j = example();
    j["output"] = json::object();
    EXPECT_EQ(error_of(j), "/shots/a/shot.json: output: names no output (give left/right, stereo "
                           "or preview)");
    j = example();
    j["engine"] = "gpu";
    EXPECT_EQ(error_of(j), "/shots/a/shot.json: engine: unknown engine 'gpu' (expected auto, "
                           "reference, march, quadtree or splat)");
    j = example();
    j["rigs"] = json::array({j["rigs"][0]});
    EXPECT_EQ(error_of(j), "/shots/a/shot.json: rigs: needs at least two rigs");
    j = example();
    j["extra"] = 1;
    EXPECT_EQ(error_of(j), "/shots/a/shot.json: extra: unknown key");
}

// The stereo QC's keys (docs/qc.md): the presets' numbers, and each bad value one message.
TEST(Shot, QcLimitsAndFloatingWindow) {
    json j = example();
    Shot s = parse_shot(j, "/shots/a/shot.json");
    EXPECT_EQ(s.qc.preset, "tv");
    EXPECT_EQ(s.qc.min_pct, -1.0);
    EXPECT_EQ(s.qc.max_pct, 2.0);
    EXPECT_EQ(s.qc.excursion_min_pct, -2.5);
    EXPECT_EQ(s.qc.excursion_max_pct, 4.0);
    EXPECT_FALSE(s.output.floating_window.on());
    j["qc"] = {{"limits", "cinema"}, {"screen_width_m", 9.144}};  // 30 ft
    j["output"]["floating_window"] = "auto";
    s = parse_shot(j, "/shots/a/shot.json");
    EXPECT_NEAR(s.qc.max_pct, 100 * 0.065 / 9.144, 1e-12);  // 0.71 %
    EXPECT_NEAR(s.qc.min_pct, -2.5 * 100 * 0.065 / 9.144, 1e-12);
    EXPECT_FALSE(s.qc.has_excursions());
    EXPECT_EQ(s.output.floating_window.mode, FloatingWindowSetting::Mode::Auto);
    j["qc"] = {{"min_pct", -1.5}, {"max_pct", 2.5}};
    j["output"]["floating_window"] = 1024;  // half of 2048
    s = parse_shot(j, "/shots/a/shot.json");
    EXPECT_EQ(s.qc.preset, "numbers");
    EXPECT_EQ(s.qc.max_pct, 2.5);
    EXPECT_EQ(s.output.floating_window.px, 1024);
    const std::vector<std::pair<json, std::string>> bad = {
        {{{"limits", "imax"}}, "qc.limits: 'imax' is not one of tv, cinema, numbers"},
        {{{"min_pct", 1}, {"max_pct", 1}}, "qc.min_pct: must be below max_pct (1 >= 1)"},
        {{{"min_pct", 1}}, "qc.max_pct: missing"},
        {{{"limits", "cinema"}}, "qc.screen_width_m: missing"},
        {{{"limits", "cinema"}, {"screen_width_m", 0}}, "qc.screen_width_m: must be > 0 (metres)"},
        {{{"limits", "cinema"}, {"screen_width_m", 9}, {"negative_factor", -1}},
         "qc.negative_factor: must be > 0"},
        {{{"limits", "tv"}, {"max_pct", 1}}, "qc.max_pct: is only for \"limits\": \"numbers\""},
        {"tv", "qc: must be an object"},
        {{{"limit", "tv"}}, "qc.limit: unknown key"},
    };
    for (const auto& [qc, message] : bad) {
        json k = example();
        k["qc"] = qc;
        EXPECT_EQ(error_of(k), "/shots/a/shot.json: " + message) << qc.dump();
    }
    for (const auto& [window, message] : std::vector<std::pair<json, std::string>>{
             {1025, "output.floating_window: 1025 px is wider than half the image (1024 px)"},
             {-1,
              "output.floating_window: must be a width in whole pixels (0 or more) or \"auto\""},
             {2.5,
              "output.floating_window: must be a width in whole pixels (0 or more) or \"auto\""}}) {
        json k = example();
        k["output"]["floating_window"] = window;
        EXPECT_EQ(error_of(k), "/shots/a/shot.json: " + message) << window.dump();
    }
}

// The rules every output name obeys (docs/shot-file.md, "Outputs"), each an error naming the
// output's JSON path.
TEST(Shot, OutputNamesFollowTheRules) {
    const std::string f = "/shots/a/shot.json: ";
    auto with_output = [](const char* key, const std::string& name) {
        json j = example();
        j["output"][key] = name;
        return j;
    };
    EXPECT_EQ(error_of(with_output("left", "")), f + "output.left: must not be empty");
    EXPECT_EQ(error_of(with_output("preview", "")), f + "output.preview: must not be empty");
    EXPECT_EQ(error_of(with_output("left", std::string("comp/a\0b.exr", 12))),
              f + "output.left: 'comp/a\\x00b.exr' holds a control character");
    EXPECT_EQ(error_of(with_output("right", "comp/\x1b[2Jr.exr")),
              f + "output.right: 'comp/\\x1b[2Jr.exr' holds a control character");
    EXPECT_EQ(error_of(with_output("left", "comp/left.txt")),
              f + "output.left: 'comp/left.txt' must end in .exr");
    EXPECT_EQ(error_of(with_output("stereo", "comp/stereo.png")),
              f + "output.stereo: 'comp/stereo.png' must end in .exr");
    EXPECT_EQ(error_of(with_output("left", "comp/LEFT.####.EXR")), "");  // case-insensitive
    json j = example();
    j["output"]["left"] = 5;
    EXPECT_EQ(error_of(j), f + "output.left: must be a string");
}

TEST(Shot, TwoOutputsOfOneFileAreAnError) {
    const std::string f = "/shots/a/shot.json: ";
    json j = example();
    j["output"]["right"] = j["output"]["left"];
    EXPECT_EQ(error_of(j), f + "output.right: '/shots/a/comp/left.####.exr' is the same file as "
                               "output.left ('/shots/a/comp/left.####.exr'): one output would "
                               "replace the other");
    j["output"]["right"] = "comp/../comp/./left.%04d.exr";  // another spelling of the same names
    EXPECT_NE(error_of(j).find("is the same file as output.left"), std::string::npos) << error_of(j);
    j = example();
    j["output"]["deep"] = true;
    j["output"]["stereo"] = "comp/left.####.deep.exr";
    EXPECT_NE(error_of(j).find("output.stereo: '/shots/a/comp/left.####.deep.exr' is the same "
                               "file as output.left (its deep file)"),
              std::string::npos)
        << error_of(j);
    j = example();
    j["output"]["left"] = "renders/fg.left.####.exr";
    EXPECT_EQ(error_of(j), f + "output.left: '/shots/a/renders/fg.left.####.exr' is the input "
                               "rigs[0].left: an output never replaces an input");
    j = example();
    j["output"]["stereo"] = "renders/bg.####.exr";
    EXPECT_NE(error_of(j).find("is the input rigs[1].views"), std::string::npos) << error_of(j);
}

// A NUL in a name would cut it short where the file is opened: names with control characters
// are refused.
TEST(Shot, NamesWithControlCharactersAreAnError) {
    json j = example();
    j["rigs"][0]["left"] = std::string("renders/fg.left.exr\0junk", 24);
    EXPECT_EQ(error_of(j), "/shots/a/shot.json: rigs[0].left: 'renders/fg.left.exr\\x00junk' "
                           "holds a control character");
    j = example();
    j["rigs"][0]["right"][1] = "renders/fx\n.exr";
    EXPECT_EQ(error_of(j), "/shots/a/shot.json: rigs[0].right[1]: 'renders/fx\\x0a.exr' holds a "
                           "control character");
}

std::string range_error_of(const json& j, const std::vector<int>& frames) {
    try {
        check_frame_range_files(parse_shot(j, "/shots/a/shot.json"), frames);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

// Each frame's files are checked at the frame; a run of frames must also keep one frame's
// outputs off the other frames' inputs and outputs.
TEST(Shot, OneFramesOutputIsNoOtherFramesFile) {
    const std::string f = "/shots/a/shot.json: ";
    json j = example();
    EXPECT_EQ(range_error_of(j, {1001, 1002, 1003}), "");
    j["output"]["left"] = "comp/left.exr";  // every frame would write it
    EXPECT_EQ(range_error_of(j, {1001}), "");
    EXPECT_EQ(range_error_of(j, {1001, 1002, 1003}),
              f + "output.left: '/shots/a/comp/left.exr' has no frame pattern (#### or %04d), "
                  "and each of the 3 frames would replace the one before");
    j = example();
    j["output"]["left"] = "renders/fg.left.1###.exr";  // frame 1's is frame 1001's input
    EXPECT_EQ(range_error_of(j, {1, 2}), "");
    EXPECT_EQ(range_error_of(j, {1, 1001}),
              f + "output.left of frame 1: '/shots/a/renders/fg.left.1001.exr' is the input "
                  "rigs[0].left of frame 1001: an output never replaces an input");
    j = example();
    j["output"]["right"] = "comp/../comp/left.1%03d.exr";  // frame 1's is frame 1001's left
    EXPECT_EQ(range_error_of(j, {1, 1001}),
              f + "output.left of frame 1001: '/shots/a/comp/left.1001.exr' is also "
                  "output.right of frame 1: one output would replace the other");
}

// composite's --stats is written once for the run: it may be no frame's output or input.
TEST(Shot, AFileOfTheWholeRunIsNoFramesFile) {
    const Shot shot = parse_shot(example(), "/shots/a/shot.json");
    auto error_of_stats = [&](const std::string& path) -> std::string {
        try {
            check_range_side_file(shot, {1001, 1002}, {"--stats", path, path});
        } catch (const Error& e) {
            return e.what();
        }
        return "";
    };
    EXPECT_EQ(error_of_stats("/shots/a/stats.json"), "");
    EXPECT_EQ(error_of_stats("/shots/a/comp/left.1003.exr"), "");  // not a frame of the run
    EXPECT_EQ(error_of_stats("/shots/a/comp/./left.1002.exr"),
              "--stats: '/shots/a/comp/./left.1002.exr' is output.left of frame 1002: one output "
              "would replace the other");
    EXPECT_EQ(error_of_stats("/shots/a/renders/fg.left.1001.exr"),
              "--stats: '/shots/a/renders/fg.left.1001.exr' is the input rigs[0].left of frame "
              "1001: an output never replaces an input");
    EXPECT_NE(error_of_stats("/shots/a/shot.json").find("is the input /shots/a/shot.json"),
              std::string::npos);
}

// Through a symlinked folder: the names differ, the file is one.
TEST(Shot, OutputsMeetingThroughASymlinkAreAnError) {
    test::TempDir dir;
    std::filesystem::create_directories(dir / "comp");
    std::filesystem::create_directory_symlink(dir / "comp", dir / "link");
    json j = example();
    j["output"]["right"] = "link/left.####.exr";
    const std::string file = (dir / "shot.json").string();
    try {
        parse_shot(j, file);
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.where(), file + ": output.right");
        EXPECT_NE(e.problem().find("is the same file as output.left"), std::string::npos)
            << e.what();
    }
}

TEST(Shot, RigCountIsBounded) {
    json j = example();
    j["rigs"] = json::array();
    j["blends"] = json::array();
    for (size_t k = 0; k <= kRigsMax; ++k) {
        j["rigs"].push_back({{"name", std::to_string(k)}, {"interaxial", 1}, {"hit_px", 0},
                             {"views", "r.exr"}});
        if (k > 0) j["blends"].push_back({{"start", 10.0 * double(k)}, {"end", 10.0 * double(k) + 5}});
    }
    EXPECT_EQ(error_of(j), "/shots/a/shot.json: rigs: has 65 rigs, more than 64");
}

}  // namespace multirig
