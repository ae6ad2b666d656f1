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

// Nesting is bounded: each level's JSON path holds its parents', so 100,000 nested arrays took
// minutes and gigabytes before the parse failed.
TEST(RigConfig, DeepNestingIsRefusedAtOnce) {
    auto error_of_depth = [](size_t depth) -> std::string {
        try {
            parse_json_text(std::string(depth, '[') + std::string(depth, ']'), "shot.json:");
        } catch (const Error& e) {
            return e.what();
        }
        return "(no error)";
    };
    EXPECT_EQ(error_of_depth(64), "(no error)");
    const std::string refused =
        "shot.json: nested deeper than 64 levels (no shot, scene or rigs file needs that)";
    EXPECT_EQ(error_of_depth(65), refused);
    EXPECT_EQ(error_of_depth(100000), refused);
}

// A key given twice is refused with its JSON path (nlohmann would keep the last silently).
TEST(RigConfig, DuplicateKeysAreAnErrorNamingTheirPath) {
    auto error_of_text = [](const std::string& text) -> std::string {
        try {
            parse_json_text(text, "shot.json:");
        } catch (const Error& e) {
            return e.what();
        }
        return "(no error)";
    };
    EXPECT_EQ(error_of_text(R"({"rigs": [], "rigs": []})"), "shot.json: rigs: duplicate key");
    EXPECT_EQ(error_of_text(R"({"rigs": [{"name": "a"}, {"name": "b", "x": 1, "x": 2}]})"),
              "shot.json: rigs[1].x: duplicate key");
    EXPECT_EQ(error_of_text(R"({"a": [[1, 2], [3, {"k": 1, "k": 2}]]})"),
              "shot.json: a[1][1].k: duplicate key");
    EXPECT_EQ(error_of_text(R"({"o": {"left": 1}, "p": {"left": 2}})"), "(no error)");
    // A key's bytes are escaped: no terminal escape reaches the message.
    EXPECT_EQ(error_of_text("{\"\\u001b[2J\": 1, \"\\u001b[2J\": 2}"),
              "shot.json: \\x1b[2J: duplicate key");
    // Through a file too (shot, scene and rigs files are all read by load_json_file).
    test::TempDir dir;
    std::ofstream(dir / "rigs.json") << R"({"camera": {"width": 8, "width": 9}})";
    try {
        load_rig_set((dir / "rigs.json").string());
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()), (dir / "rigs.json").string() + ": camera.width: duplicate key");
    }
}

// A file over 64 MiB is refused before it is read whole (a 100 MB shot cost 2.2 GB to refuse).
TEST(RigConfig, FileOverTheCapIsRefusedBeforeParsing) {
    test::TempDir dir;
    const auto path = dir / "big.json";
    {
        std::ofstream f(path, std::ios::binary);
        f << "{\"pad\": \"";
        const std::string mib(size_t(1) << 20, 'x');
        for (int i = 0; i < 65; ++i) f << mib;
        f << "\"}";
    }
    try {
        load_json_file(path.string());
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()),
                  path.string() + ": larger than 64 MiB, the most a shot, scene or rigs file may be");
    }
}

TEST(RigConfig, AbsurdCameraValuesAreRefusedWithTheirPath) {
    const json cam{{"width", 64}, {"height", 32}, {"focal_px", 50}};
    auto error_of_camera = [](const json& c) -> std::string {
        try {
            parse_camera(c, "shot.json: camera");
        } catch (const Error& e) {
            return e.what();
        }
        return "(no error)";
    };
    json c = cam;
    c["cx"] = 1e308;
    EXPECT_EQ(error_of_camera(c), "shot.json: camera.cx: must be in [-64, 128] (pixels), got 1e+308");
    c = cam;
    c["cy"] = -33;
    EXPECT_EQ(error_of_camera(c), "shot.json: camera.cy: must be in [-32, 64] (pixels), got -33");
    c = cam;
    c["cx"] = -64;  // the bounds themselves are allowed
    c["cy"] = 64;
    EXPECT_EQ(error_of_camera(c), "(no error)");
    c = cam;
    c["focal_px"] = 1e308;
    EXPECT_EQ(error_of_camera(c), "shot.json: camera: focal length 1e+308 px is more than 1e+07 px");
    c = cam;
    c.erase("focal_px");
    c["hfov_deg"] = 1e-300;
    EXPECT_EQ(error_of_camera(c).rfind("shot.json: camera: focal length ", 0), 0u);
}

TEST(RigConfig, RigCountIsBounded) {
    json j{{"camera", {{"width", 64}, {"height", 32}, {"focal_px", 50}}}, {"rigs", json::array()}};
    for (size_t k = 0; k <= kRigsMax; ++k)
        j["rigs"].push_back({{"name", std::to_string(k)}, {"interaxial", 1}, {"hit_px", 0}});
    EXPECT_EQ(error_of(j), "rigs.json: rigs: has 65 rigs, more than 64");
    j["rigs"].erase(0);
    EXPECT_EQ(error_of(j), "");
}

}  // namespace multirig
