#include "multirig/stereo/rig_config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>

#include "multirig/base/error.h"
#include "support/test_support.h"

namespace multirig {
using nlohmann::json;

static std::string error_of(const json& j) {
    try {
        parse_rig_set(j, "rigs.json:");
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

TEST(RigConfig, FocalLengthFromEachForm) {
    EXPECT_DOUBLE_EQ(parse_camera(json{{"width", 2048}, {"height", 858}, {"focal_px", 1800}}, "c")
                         .focal_px,
                     1800);
    EXPECT_DOUBLE_EQ(parse_camera(json{{"width", 2048}, {"height", 858}, {"focal_mm", 35},
                                       {"aperture_mm", 24.576}},
                                  "c")
                         .focal_px,
                     35 / 24.576 * 2048);
    Camera c = parse_camera(json{{"width", 2000}, {"height", 1000}, {"hfov_deg", 90}}, "c");
    EXPECT_NEAR(c.focal_px, 1000, 1e-9);
    EXPECT_DOUBLE_EQ(c.cx, 1000);
    EXPECT_DOUBLE_EQ(c.cy, 500);
}

TEST(RigConfig, ConvergenceGivesHit) {
    RigSet s = parse_rig_set(json::parse(R"({"camera": {"width": 2048, "height": 858, "focal_px": 1800},
        "rigs": [{"name": "fg", "interaxial": 0.2, "convergence": 10},
                 {"name": "bg", "interaxial": 1.0, "hit_px": 60}]})"),
                             "rigs.json:");
    ASSERT_EQ(s.rigs.size(), 2u);
    EXPECT_DOUBLE_EQ(s.rigs[0].hit_px, 1800 * 0.2 / 10);
    EXPECT_DOUBLE_EQ(s.rigs[1].hit_px, 60);
}

TEST(RigConfig, ErrorsNameTheJsonPath) {
    json base = json::parse(R"({"camera": {"width": 64, "height": 32, "focal_px": 50},
        "rigs": [{"name": "a", "interaxial": 0.2, "convergence": 10},
                 {"name": "b", "interaxial": 1.0, "hit_px": 6}]})");
    json j = base;
    j["rigs"][1]["interaxial"] = -1;
    EXPECT_EQ(error_of(j), "rigs.json: rigs[1].interaxial: must be > 0");
    j = base;
    j["rigs"][0]["hit_px"] = 3;
    EXPECT_EQ(error_of(j), "rigs.json: rigs[0]: give exactly one of convergence or hit_px");
    j = base;
    j["camera"]["width"] = 0;
    EXPECT_EQ(error_of(j), "rigs.json: camera.width: must be a whole number in [1, 65536]");
    j = base;
    j["rigs"][1]["name"] = "a";
    EXPECT_EQ(error_of(j), "rigs.json: rigs[1].name: duplicate rig name 'a'");
    j = base;
    j["rigs"][0]["interaxal"] = 1;
    EXPECT_EQ(error_of(j), "rigs.json: rigs[0].interaxal: unknown key");
}

// Found by fuzz/shot_fuzzer.cpp: a number beyond double made nlohmann throw out_of_range.406,
// which is not a parse_error and escaped as a raw "[json.exception...]" message without a file.
TEST(RigConfig, NumberBeyondDoubleIsAnErrorNamingTheFile) {
    auto error_of_text = [](const std::string& text) -> std::string {
        try {
            parse_json_text(text, "shot.json:");
        } catch (const Error& e) {
            return e.what();
        }
        return "(no error)";
    };
    EXPECT_EQ(error_of_text(R"({"camera": {"width": 1e999}})"),
              "shot.json: invalid JSON: number overflow parsing '1e999'");
    const std::string syntax = error_of_text("{\"rigs\": [}");
    EXPECT_EQ(syntax.rfind("shot.json: invalid JSON: parse error at line 1, column 11: ", 0), 0u)
        << syntax;

    test::TempDir dir;
    std::ofstream(dir / "shot.json") << R"({"end": -1e400})";
    try {
        load_json_file((dir / "shot.json").string());
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()),
                  (dir / "shot.json").string() + ": invalid JSON: number overflow parsing '-1e400'");
    }
}

}  // namespace multirig
