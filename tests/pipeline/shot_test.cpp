#include "multirig/pipeline/shot.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "multirig/base/error.h"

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

}  // namespace multirig
