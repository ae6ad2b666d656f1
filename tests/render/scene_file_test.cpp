#include "multirig/render/scene_file.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "multirig/render/builtin_scenes.h"
#include "multirig/base/error.h"
#include "support/test_support.h"

namespace multirig {
namespace {

std::string error_of(const std::string& text) {
    try {
        parse_scene_text(text, "s.json:");
    } catch (const Error& e) {
        return e.what();
    }
    return "(no error)";
}

TEST(SceneFile, ParsesEveryObjectAndTextureType) {
    Scene s = parse_scene_text(R"({"name": "demo", "objects": [
        {"type": "plane", "point": [0, -1, 0], "normal": [0, 2, 0],
         "texture": {"type": "checker", "colors": [[1, 0, 0], [0, 1, 0]], "size": 2}},
        {"type": "plane", "point": [0, 0, 50], "normal": [0, 0, -1], "opacity": 0.5,
         "texture": {"type": "stripes", "colors": [[1, 1, 1], [0, 0, 0]], "size": 1, "axis": "v"}},
        {"type": "plane", "point": [3, 0, 0], "normal": [-1, 0, 0],
         "texture": {"type": "lines", "color": [1, 1, 1], "line_color": [0, 0, 0], "width": 0.2,
                     "segments": [[0, 0, 10, 0]]}},
        {"type": "sphere", "name": "s", "center": [1, 2, 3], "radius": 0.5, "color": [0.1, 0.2, 0.3],
         "opacity": 0.25},
        {"type": "box", "min": [0, 0, 0], "max": [1, 1, 1], "color": [1, 1, 1]},
        {"type": "volume", "z0": 10, "z1": 20, "density": 0.1, "color": [1, 1, 1]},
        {"type": "volume", "min": [0, 0, 5], "max": [1, 1, 6], "density": 0, "color": [1, 1, 1]}
    ]})",
                               "t:");
    ASSERT_EQ(s.objects.size(), 7u);
    EXPECT_EQ(s.name, "demo");
    EXPECT_TRUE(s.has_volumes());
    // Ground: normal normalised, u = x, v = z (the documented default axes).
    const auto& g = s.objects[0];
    EXPECT_EQ(g.normal, Imath::V3d(0, 1, 0));
    EXPECT_EQ(g.u_axis, Imath::V3d(1, 0, 0));
    EXPECT_EQ(g.v_axis, Imath::V3d(0, 0, 1));
    // Checker of size 2: (u, v) = (0.5, 0.5) is square (0, 0) -> first colour; (2.5, 0.5) second;
    // (-0.5, 0.5) is square (-1, 0) -> second.
    EXPECT_EQ(g.surface_color({0.5, -1, 0.5}), Imath::V3f(1, 0, 0));
    EXPECT_EQ(g.surface_color({2.5, -1, 0.5}), Imath::V3f(0, 1, 0));
    EXPECT_EQ(g.surface_color({-0.5, -1, 0.5}), Imath::V3f(0, 1, 0));
    // Wall facing the camera: u = x, v = y; stripes along v of width 1.
    const auto& w = s.objects[1];
    EXPECT_EQ(w.u_axis, Imath::V3d(1, 0, 0));
    EXPECT_EQ(w.v_axis, Imath::V3d(0, 1, 0));
    EXPECT_FLOAT_EQ(w.opacity, 0.5f);
    EXPECT_EQ(w.surface_color({7, 0.5, 50}), Imath::V3f(1, 1, 1));
    EXPECT_EQ(w.surface_color({7, 1.5, 50}), Imath::V3f(0, 0, 0));
    // Side wall (normal along x): u = z, v = y. Segment from (0,0) to (10,0), width 0.2: a point
    // at v = 0.09 is on the line, v = 0.11 is not, nor u = 10.2 beyond its end.
    const auto& l = s.objects[2];
    EXPECT_EQ(l.u_axis, Imath::V3d(0, 0, 1));
    EXPECT_EQ(l.surface_color({3, 0.09, 5}), Imath::V3f(0, 0, 0));
    EXPECT_EQ(l.surface_color({3, 0.11, 5}), Imath::V3f(1, 1, 1));
    EXPECT_EQ(l.surface_color({3, 0.0, 10.2}), Imath::V3f(1, 1, 1));
    EXPECT_DOUBLE_EQ(s.objects[3].radius, 0.5);
    EXPECT_FLOAT_EQ(s.objects[3].opacity, 0.25f);
    EXPECT_EQ(s.objects[3].name, "s");
    EXPECT_EQ(s.objects[5].kind, SceneObject::Kind::Volume);
    EXPECT_TRUE(std::isinf(s.objects[5].min.x));
    EXPECT_DOUBLE_EQ(s.objects[5].max.z, 20);
}

TEST(SceneFile, ErrorsNameTheJsonPath) {
    const std::string sphere0 =
        R"({"type": "sphere", "center": [0, 0, 5], "radius": 1, "color": [1, 1, 1]})";
    auto with = [&](const std::string& obj) {
        return "{\"objects\": [" + sphere0 + ", " + sphere0 + ", " + obj + "]}";
    };
    EXPECT_EQ(error_of(with(
                  R"({"type": "sphere", "center": [0, 0, 5], "radius": -1, "color": [1, 1, 1]})")),
              "s.json: objects[2].radius: must be > 0");
    EXPECT_EQ(
        error_of(with(R"({"type": "sphere", "center": [0, 0], "radius": 1, "color": [1, 1, 1]})")),
        "s.json: objects[2].center: must be an array of 3 numbers");
    EXPECT_EQ(
        error_of(with(
            R"({"type": "sphere", "center": [0, 0, 1], "radius": 1, "color": [1, 1, 1], "opacity": 2})")),
        "s.json: objects[2].opacity: must be in [0, 1]");
    EXPECT_EQ(error_of(with(
                  R"({"type": "sphere", "center": [0, 0, 1], "radius": 1, "colour": [1, 1, 1]})")),
              "s.json: objects[2].colour: unknown key");
    EXPECT_EQ(error_of(with(R"({"type": "cone"})")),
              "s.json: objects[2].type: unknown object type 'cone' (plane, sphere, box, volume)");
    EXPECT_EQ(error_of(with(
                  R"({"type": "box", "min": [0, 0, 0], "max": [1, 0, 1], "color": [1, 1, 1]})")),
              "s.json: objects[2].max: must be > min in every component");
    EXPECT_EQ(
        error_of(with(R"({"type": "volume", "z0": 5, "z1": 4, "density": 1, "color": [1, 1, 1]})")),
        "s.json: objects[2].z1: must be > z0");
    EXPECT_EQ(error_of(with(
                  R"({"type": "volume", "z0": 1, "z1": 4, "density": -1, "color": [1, 1, 1]})")),
              "s.json: objects[2].density: must be >= 0");
    EXPECT_EQ(
        error_of(with(
            R"({"type": "plane", "point": [0, 0, 0], "normal": [0, 0, 0], "color": [1, 1, 1]})")),
        "s.json: objects[2].normal: must not be zero");
    EXPECT_EQ(error_of(with(R"({"type": "plane", "point": [0, 0, 0], "normal": [0, 1, 0]})")),
              "s.json: objects[2]: give exactly one of texture or color");
    EXPECT_EQ(error_of(with(R"({"type": "plane", "point": [0, 0, 0], "normal": [0, 1, 0],
                               "texture": {"type": "checker", "colors": [[1, 1, 1]], "size": 1}})")),
              "s.json: objects[2].texture.colors: must be an array of 2 colours");
    EXPECT_EQ(error_of(with(R"({"type": "plane", "point": [0, 0, 0], "normal": [0, 1, 0],
                               "texture": {"type": "lines", "color": [1, 1, 1], "line_color": [0, 0, 0],
                                           "width": 0.1, "segments": [[0, 0, 1, 1], [0, 0, 1]]}})")),
              "s.json: objects[2].texture.segments[1]: must be [u0, v0, u1, v1]");
    EXPECT_EQ(error_of(with(
                  R"({"type": "sphere", "center": [0, 0, 1], "radius": 1, "color": [1, -1, 1]})")),
              "s.json: objects[2].color: colour components must be >= 0");
    EXPECT_EQ(error_of(R"({"objects": {}})"), "s.json: objects: must be an array");
    EXPECT_EQ(error_of(R"({"things": []})"), "s.json: things: unknown key");
    EXPECT_EQ(error_of("{\"objects\": [}").rfind("s.json: invalid JSON", 0), 0u);
}

// Found by fuzz/scene_fuzzer.cpp: out_of_range.406 escaped parse_scene_text as a non-Error.
TEST(SceneFile, NumberBeyondDoubleIsAnError) {
    EXPECT_EQ(error_of(R"({"objects": [{"type": "sphere", "center": [0, 0, 1], "radius": 0.1e30812,
                                         "color": [1, 1, 1]}]})"),
              "s.json: invalid JSON: number overflow parsing '0.1e30812'");
}

TEST(SceneFile, MissingFileIsAnErrorNamingIt) {
    try {
        load_scene("/nonexistent/scene.json");
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.where(), "/nonexistent/scene.json");
    }
}

std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    EXPECT_TRUE(in.good()) << p;
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// The embedded built-ins are byte-identical to scenes/*.json, parse, and their rigs are the
// documented ones; the suggested blend is disparity-consistent: p_fg(za) < p_bg(zb)
// (hand values with f = 1800: p_fg(20) = 36 - 360/20 = 18 px, p_bg(60) = 60 - 1800/60 = 30 px).
TEST(BuiltinScenes, EmbeddedTextMatchesScenesFolderAndBlendIsConsistent) {
    std::filesystem::path dir = std::filesystem::path(MULTIRIG_SOURCE_DIR) / "scenes";
    ASSERT_EQ(builtin_scenes().size(), 4u);
    for (const auto& b : builtin_scenes()) {
        std::string n(b.name);
        EXPECT_EQ(slurp(dir / (n + ".json")), b.scene_json) << n;
        EXPECT_EQ(slurp(dir / (n + ".rigs.json")), b.rigs_json) << n;
        Scene s = builtin_scene(n);
        EXPECT_EQ(s.name, n);
        EXPECT_GE(s.objects.size(), 2u);
        // The file in the folder parses to the same scene.
        EXPECT_EQ(load_scene((dir / (n + ".json")).string()).objects.size(), s.objects.size());
        RigSet r = builtin_rigs(n);
        ASSERT_EQ(r.rigs.size(), 2u);
        EXPECT_EQ(r.camera.width, 2048);
        EXPECT_EQ(r.camera.height, 858);
        EXPECT_DOUBLE_EQ(r.camera.focal_px, 1800);
        EXPECT_EQ(r.rigs[0].name, "fg");
        EXPECT_EQ(r.rigs[1].name, "bg");
        EXPECT_EQ(b.blend_za, kBuiltinBlendZa);
        EXPECT_EQ(b.blend_zb, kBuiltinBlendZb);
        double p1 = r.rigs[0].parallax(r.camera, b.blend_za);
        double p2 = r.rigs[1].parallax(r.camera, b.blend_zb);
        EXPECT_NEAR(p1, 18.0, 1e-9);
        EXPECT_NEAR(p2, 30.0, 1e-9);
        EXPECT_LT(p1, p2) << n;
    }
    EXPECT_EQ(find_builtin_scene("nope"), nullptr);
    EXPECT_THROW(builtin_scene("nope"), Error);
    // The fog straddles both ends of the blend (so volume splitting at za and zb gets exercised).
    Scene fog = builtin_scene("fog");
    bool straddles = false;
    for (const auto& o : fog.objects)
        straddles =
            straddles || (o.is_volume() && o.min.z < kBuiltinBlendZa && o.max.z > kBuiltinBlendZb);
    EXPECT_TRUE(straddles);
    // smoke: overlapping slabs with 30 distinct ends inside the blend (21.25, 22.5, ..., 58.75
    // without 57.5: a cut every 1.25 or 2.5), and a semi-transparent sphere spanning the blend.
    Scene smoke = builtin_scene("smoke");
    std::vector<double> cuts;
    int slabs = 0, crossing_spheres = 0;
    for (const auto& o : smoke.objects) {
        if (o.is_volume()) {
            ++slabs;
            for (double z : {o.min.z, o.max.z})
                if (z > kBuiltinBlendZa && z < kBuiltinBlendZb) cuts.push_back(z);
        }
        crossing_spheres += o.kind == SceneObject::Kind::Sphere && o.opacity < 1 &&
                            o.center.z - o.radius < kBuiltinBlendZa &&
                            o.center.z + o.radius > kBuiltinBlendZb;
    }
    EXPECT_EQ(slabs, 19);
    EXPECT_EQ(crossing_spheres, 1);
    std::sort(cuts.begin(), cuts.end());
    ASSERT_EQ(std::unique(cuts.begin(), cuts.end()) - cuts.begin(), 30);
    EXPECT_EQ(cuts.front(), 21.25);
    EXPECT_EQ(cuts.back(), 58.75);
    for (size_t k = 1; k < cuts.size(); ++k) EXPECT_LE(cuts[k] - cuts[k - 1], 2.5);
    try {
        builtin_scene("nope");
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("castle, lines, fog, smoke"), std::string::npos);
    }
}

// Checker and stripe parity far from the plane's point: beyond 2^63 plane units a cast of the
// square's index to an integer was undefined (found by fuzz_scene); every double now has a parity
// (past 2^53 a double is even), and an infinite or NaN coordinate takes the second colour.
TEST(SceneFile, TextureParityIsDefinedForEveryCoordinate) {
    Texture t;
    t.kind = Texture::Kind::Checker;
    t.color = Imath::V3f(1, 0, 0);
    t.color2 = Imath::V3f(0, 1, 0);
    t.size = 1;
    EXPECT_EQ(t.at(-1.5, 0.5), t.color);   // squares (-2, 0)
    EXPECT_EQ(t.at(-0.5, 0.5), t.color2);  // squares (-1, 0)
    EXPECT_EQ(t.at(1e67, 0.5), t.color);   // even square, far off
    EXPECT_EQ(t.at(1e67, 1.5), t.color2);
    EXPECT_EQ(t.at(std::numeric_limits<double>::infinity(), 0.5), t.color2);
    t.kind = Texture::Kind::Stripes;
    EXPECT_EQ(t.at(-9.75833e+66, 0), t.color);
    EXPECT_EQ(t.at(3.5, 0), t.color2);
    EXPECT_EQ(t.at(std::nan(""), 0), t.color2);
}

}  // namespace
}  // namespace multirig
