// Each frame's camera and rigs read from its renders' headers (pipeline/frame_rigs.h), against
// independent oracles: headers stamped by oiiotool (not by multirig) with matrices computed here
// from known rig values by OpenEXR's definitions (ImfStandardAttributes.h: worldToCamera and
// worldToNDC for row vectors, camera space x right, y up, +z the view, NDC (0, 0) the display
// window's upper-left corner, (1, 1) its lower-right), without the project's code.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "multirig/io/flat_exr_reader.h"
#include "multirig/pipeline/frame_rigs.h"
#include "multirig/pipeline/shot.h"
#include "multirig/render/builtin_scenes.h"
#include "multirig/render/deep_renderer.h"
#include "support/test_support.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;
using test::run_cli;
using test::run_shell;
using test::TempDir;

namespace {

using M44 = std::array<std::array<double, 4>, 4>;

M44 mul(const M44& a, const M44& b) {
    M44 c{};
    for (int r = 0; r < 4; ++r)
        for (int k = 0; k < 4; ++k)
            for (int j = 0; j < 4; ++j) c[r][j] += a[r][k] * b[k][j];
    return c;
}

// A rig's world placement: rows of `axes` are the camera's x, y, z (view) in world space, `centre`
// the rig centre.
struct Pose {
    std::array<std::array<double, 3>, 3> axes{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
    std::array<double, 3> centre{0, 0, 0};
};

// Yaw about world y, then pitch about the camera's x (degrees).
Pose turned(double yaw_deg, double pitch_deg, std::array<double, 3> centre) {
    const double y = yaw_deg * std::numbers::pi / 180, p = pitch_deg * std::numbers::pi / 180;
    Pose pose;
    const std::array<double, 3> x{std::cos(y), 0, -std::sin(y)};
    const std::array<double, 3> z0{std::sin(y), 0, std::cos(y)};
    const std::array<double, 3> up{0, 1, 0};
    for (int i = 0; i < 3; ++i) {
        pose.axes[0][size_t(i)] = x[size_t(i)];
        pose.axes[1][size_t(i)] = std::cos(p) * up[size_t(i)] - std::sin(p) * z0[size_t(i)];
        pose.axes[2][size_t(i)] = std::sin(p) * up[size_t(i)] + std::cos(p) * z0[size_t(i)];
    }
    pose.centre = centre;
    return pose;
}

// OpenEXR's worldToCamera of the eye at offset `dx` along the camera's x from the rig centre:
// p_camera = (p_world - C) * R^T, for row vectors.
M44 world_to_camera(const Pose& pose, double dx) {
    std::array<double, 3> c{};
    for (int i = 0; i < 3; ++i) c[size_t(i)] = pose.centre[size_t(i)] + dx * pose.axes[0][size_t(i)];
    M44 m{};
    for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) m[size_t(r)][size_t(k)] = pose.axes[size_t(k)][size_t(r)];
    for (int k = 0; k < 3; ++k) {
        double t = 0;
        for (int i = 0; i < 3; ++i) t -= c[size_t(i)] * pose.axes[size_t(k)][size_t(i)];
        m[3][size_t(k)] = t;
    }
    m[3][3] = 1;
    return m;
}

// Camera -> NDC of a pinhole: pixel x = cx + f X/Z in [0, W) maps to NDC x/W, y down.
M44 camera_to_ndc(double f, double cx, double cy, int W, int H) {
    M44 k{};
    k[0][0] = f / W;
    k[1][1] = -f / H;
    k[2][0] = cx / W;
    k[2][1] = cy / H;
    k[2][3] = 1;
    k[3][2] = 1;
    return k;
}

std::string csv(const M44& m) {
    std::ostringstream s;
    s.precision(9);
    for (int k = 0; k < 16; ++k) s << (k ? "," : "") << m[size_t(k / 4)][size_t(k % 4)];
    return s.str();
}

struct RigValues {
    double interaxial, hit_px;
};
struct CameraValues {
    double focal_px, cx, cy;
};
constexpr int kW = 64, kH = 28;

// oiiotool: the render without multirig's camera attributes, with the matrices of eye `e` of a
// rig (b, h) given (extra: more oiiotool arguments, e.g. a wrong type).
std::string stamp_args(const Pose& pose, RigValues rig, CameraValues cam, int e) {
    const M44 w2c = world_to_camera(pose, e * rig.interaxial / 2);
    const M44 w2n = mul(w2c, camera_to_ndc(cam.focal_px, cam.cx + e * rig.hit_px / 2, cam.cy, kW, kH));
    return " --attrib:type=matrix worldToCamera " + csv(w2c) + " --attrib:type=matrix worldToNDC " +
           csv(w2n);
}

void oiiotool(const fs::path& in, const fs::path& out, const std::string& attributes) {
    const auto r = run_shell("oiiotool " + in.string() +
                             " --eraseattrib 'multirig:.*' --eraseattrib worldToCamera --eraseattrib worldToNDC "
                             "--attrib:type=float screenWindowWidth 1 " +
                             attributes + " -o " + out.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
}

class FrameRigsTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        renders_ = new TempDir;
        const auto r = run_cli("render --scene castle --size 64x28 --spp 1 --no-clip -o " +
                               (renders_->path() / "r").string());
        ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    static void TearDownTestSuite() {
        delete renders_;
        renders_ = nullptr;
    }
    static fs::path render(const std::string& rig, const std::string& eye) {
        return renders_->path() / "r" / (rig + "." + eye + ".exr");
    }

    // Stamps both rigs' renders as `<rig>.<eye><suffix>.exr` in dir_/r.
    void stamp_frame(const std::string& suffix, const Pose& pose, RigValues fg, RigValues bg,
                     CameraValues cam) {
        fs::create_directories(dir_ / "r");
        for (const auto& [name, rig] : {std::pair{"fg", fg}, {"bg", bg}})
            for (int e : {-1, 1}) {
                const std::string eye = e < 0 ? "left" : "right";
                oiiotool(render(name, eye), dir_ / "r" / (std::string(name) + "." + eye + suffix + ".exr"),
                         stamp_args(pose, rig, cam, e));
            }
    }

    // A shot over dir_/r/<rig>.<eye><suffix>.exr; rigs typed when given.
    json shot(const std::string& suffix, const json& fg = json(), const json& bg = json(),
              const std::string& out = "comp/left.exr") const {
        json rigs = json::array();
        for (const auto& [name, values] : {std::pair{"fg", fg}, {"bg", bg}}) {
            json r = {{"name", name},
                      {"left", "r/" + std::string(name) + ".left" + suffix + ".exr"},
                      {"right", "r/" + std::string(name) + ".right" + suffix + ".exr"}};
            if (values.is_object()) r.update(values);
            rigs.push_back(r);
        }
        return {{"rigs", rigs},
                {"blends", {{{"start", 20.0}, {"end", 60.0}}}},
                {"output", {{"left", out}, {"right", "comp/right" + out.substr(9)}}}};
    }

    fs::path write_shot(const json& j, const std::string& name) const {
        const fs::path p = dir_ / name;
        std::ofstream(p) << j.dump(1);
        return p;
    }

    TempDir tmp_;
    fs::path dir_ = tmp_.path();
    static TempDir* renders_;
};
TempDir* FrameRigsTest::renders_ = nullptr;

// The narrow lens keeps a 2 % error in an interaxial above 0.05 px at the blend ends.
constexpr CameraValues kLens{2000, 32, 14};
constexpr RigValues kFg{0.2, 40}, kBg{1.0, 2000.0 / 30};

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

// A float matrix rounds its entries to 6e-8: the principal points to about W * 6e-8 px, which a
// HIT of half the image keeps within 1e-6 of itself.
TEST_F(FrameRigsTest, RecoversRotatedRigsWithinOneMillionth) {
    const Pose pose = turned(20, -5, {0.25, 0.125, -0.5});
    const CameraValues lens{64, 32, 14};
    const RigValues fg{0.5, 24}, bg{1.0, 32};
    stamp_frame("", pose, fg, bg, lens);
    const Shot s = load_shot(write_shot(shot(""), "shot.json").string());
    ASSERT_TRUE(s.needs_headers());
    const FrameRigs fr = resolve_frame_rigs(s, 0);
    EXPECT_LT(rel(fr.camera.focal_px, lens.focal_px), 1e-6) << fr.to_json().dump();
    EXPECT_LT(rel(fr.camera.cx, lens.cx), 1e-6);
    EXPECT_LT(rel(fr.camera.cy, lens.cy), 1e-6);
    EXPECT_LT(rel(fr.rigs[0].interaxial, fg.interaxial), 1e-6) << fr.to_json().dump();
    EXPECT_LT(rel(fr.rigs[0].hit_px, fg.hit_px), 1e-6);
    EXPECT_LT(rel(fr.rigs[1].interaxial, bg.interaxial), 1e-6);
    EXPECT_LT(rel(fr.rigs[1].hit_px, bg.hit_px), 1e-6);
    EXPECT_EQ(fr.rig_sources[0].rfind("worldToCamera of fg.left.exr, fg.right.exr", 0), 0u)
        << fr.rig_sources[0];
}

// Values a float matrix holds exactly: the composite without typed values is the typed one's.
TEST_F(FrameRigsTest, UntypedShotCompositesAsTypedBitForBit) {
    const CameraValues lens{2000, 32, 14};
    const RigValues fg{0.25, 50}, bg{1.0, 80};
    stamp_frame("", Pose{}, fg, bg, lens);
    json typed = shot("", {{"interaxial", 0.25}, {"hit_px", 50.0}},
                      {{"interaxial", 1.0}, {"hit_px", 80.0}}, "comp/left.t.exr");
    typed["camera"] = {{"width", kW}, {"height", kH}, {"focal_px", 2000.0}};
    const json untyped = shot("", json(), json(), "comp/left.u.exr");
    for (const auto& [j, name] : {std::pair{typed, "typed.json"}, {untyped, "untyped.json"}}) {
        const auto r = run_cli("composite " + write_shot(j, name).string());
        ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    for (const char* eye : {"left", "right"}) {
        const FlatImage a = read_flat_exr((dir_ / "comp" / (std::string(eye) + ".t.exr")).string());
        const FlatImage b = read_flat_exr((dir_ / "comp" / (std::string(eye) + ".u.exr")).string());
        ASSERT_EQ(a.channels.size(), b.channels.size());
        for (size_t c = 0; c < a.channels.size(); ++c)
            EXPECT_EQ(a.channels[c].values, b.channels[c].values) << eye << " " << c;
    }
}

// Each refusal: one line naming the rig, the frame and the figure; exit 2; nothing written.
TEST_F(FrameRigsTest, RefusesRigsTheMethodIsNotDefinedFor) {
    struct Case {
        const char* name;
        std::string left_fg, right_fg;  // oiiotool attributes of rig fg's renders
        const char* expect;
    };
    const Pose straight{};
    const std::string left = stamp_args(straight, kFg, kLens, -1);
    Pose far_away;
    far_away.centre = {1e30, 0, 0};
    const std::vector<Case> cases = {
        {"toe-in", left, stamp_args(turned(0.05, 0, {0, 0, 0}), kFg, kLens, 1), "toe-in"},
        {"same point", stamp_args(straight, {0.0, 40}, kLens, -1),
         stamp_args(straight, {0.0, 40}, kLens, 1), "one point"},
        {"nan", left, " --attrib:type=matrix worldToCamera 1,0,0,0,0,1,0,0,0,0,1,0,nan,0,0,1",
         "not finite"},
        {"singular", left,
         " --attrib:type=matrix worldToCamera 0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0", "singular"},
        {"translation 1e30", stamp_args(far_away, kFg, kLens, -1),
         stamp_args(far_away, kFg, kLens, 1), "frame 0"},
        // (OpenImageIO writes the standard names only with their own types.)
        {"wrong type", left, " --attrib:type=float nuke/camera/matrix 3",
         "nuke/camera/matrix: is of type float"},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.name);
        const TempDir tmp;
        const fs::path d = tmp.path();
        fs::create_directories(d / "r");
        for (const char* rig : {"fg", "bg"})
            for (int e : {-1, 1}) {
                const std::string eye = e < 0 ? "left" : "right";
                std::string attrs = stamp_args(straight, kBg, kLens, e);
                if (std::string(rig) == "fg") attrs = e < 0 ? c.left_fg : c.right_fg;
                oiiotool(render(rig, eye), d / "r" / (std::string(rig) + "." + eye + ".exr"), attrs);
            }
        const fs::path p = d / "shot.json";
        std::ofstream(p) << shot("").dump();
        const auto r = run_cli("composite " + p.string());
        EXPECT_EQ(r.exit_code, 2) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
        EXPECT_NE(r.err.find("fg"), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(d / "comp")) << r.err;
    }
}

TEST_F(FrameRigsTest, RefusesATypedValueTwoPercentOff) {
    stamp_frame("", Pose{}, kFg, kBg, kLens);
    json j = shot("", {{"interaxial", kFg.interaxial * 1.02}, {"hit_px", kFg.hit_px}});
    const auto r = run_cli("composite " + write_shot(j, "shot.json").string());
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find("rigs[0].interaxial: 0.204 but the renders of frame 0 say 0.2 "
                         "(worldToCamera of fg.left.exr, fg.right.exr"),
              std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "comp"));
    // The explicit shot key takes the shot's values, with one warning.
    j["header_cameras"] = "override";
    const auto o = run_cli("composite " + write_shot(j, "shot.json").string());
    EXPECT_EQ(o.exit_code, 0) << o.err;
    EXPECT_NE(o.err.find("header_cameras: override"), std::string::npos) << o.err;
    // Within the agreement: accepted.
    j.erase("header_cameras");
    j["rigs"][0]["interaxial"] = kFg.interaxial * (1 + 1e-7);
    EXPECT_EQ(run_cli("composite " + write_shot(j, "shot.json").string()).exit_code, 0);
}

// Frames whose renders carry different cameras: each is composited with its own, equal to a still
// shot of that frame's values; a frame whose renders changed camera is redone by --skip-done.
TEST_F(FrameRigsTest, FramesCompositeEachWithItsOwnCamera) {
    const RigValues fg1{0.25, 50}, fg2{0.375, 60};
    stamp_frame(".0001", Pose{}, fg1, {1.0, 80}, kLens);
    stamp_frame(".0002", Pose{}, fg2, {1.0, 80}, kLens);
    const fs::path seq = write_shot(shot(".####", json(), json(), "comp/left.####.exr"), "seq.json");
    auto r = run_cli("composite " + seq.string() + " --frames 1-2 --stats " +
                     (dir_ / "stats.json").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    json stats;
    std::ifstream(dir_ / "stats.json") >> stats;
    EXPECT_DOUBLE_EQ(stats[0]["rigs"]["rigs"][0]["interaxial"].get<double>(), 0.25);
    EXPECT_DOUBLE_EQ(stats[1]["rigs"]["rigs"][0]["interaxial"].get<double>(), 0.375);
    for (const auto& [frame, fg] : {std::pair{1, fg1}, {2, fg2}}) {
        const std::string f = ".000" + std::to_string(frame);
        json still = shot(f, {{"interaxial", fg.interaxial}, {"hit_px", fg.hit_px}},
                          {{"interaxial", 1.0}, {"hit_px", 80.0}}, "comp/left.still" + f + ".exr");
        still["camera"] = {{"width", kW}, {"height", kH}, {"focal_px", kLens.focal_px}};
        r = run_cli("composite " + write_shot(still, "still.json").string());
        ASSERT_EQ(r.exit_code, 0) << r.err;
        for (const char* eye : {"left", "right"}) {
            const auto a = read_flat_exr((dir_ / "comp" / (std::string(eye) + f + ".exr")).string());
            const auto b =
                read_flat_exr((dir_ / "comp" / (std::string(eye) + ".still" + f + ".exr")).string());
            for (size_t c = 0; c < a.channels.size(); ++c)
                EXPECT_EQ(a.channels[c].values, b.channels[c].values) << frame << eye;
        }
    }
    // analyze --frame N analyzes that frame's rigs: fg's parallax at the blend start differs.
    r = run_cli("analyze " + seq.string() + " --frame 1 --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::string one = r.out;
    r = run_cli("analyze " + seq.string() + " --frame 2 --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(one, r.out) << "frames 1 and 2 have different rigs";
    // Frame 2's renders get frame 1's camera: --skip-done keeps frame 1 and redoes frame 2.
    stamp_frame(".0002", Pose{}, fg1, {1.0, 80}, kLens);
    r = run_cli("composite " + seq.string() + " --frames 1-2 --skip-done --stats " +
                (dir_ / "stats.json").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::ifstream(dir_ / "stats.json") >> stats;
    EXPECT_TRUE(stats[0].value("skipped", false));
    EXPECT_FALSE(stats[1].value("skipped", false));
    EXPECT_DOUBLE_EQ(stats[1]["rigs"]["rigs"][0]["interaxial"].get<double>(), 0.25);
}

// `inspect` shows a render's camera as multirig reads it, and a pair's rig given both eyes.
TEST_F(FrameRigsTest, InspectShowsThePairsRig) {
    const auto r = run_cli("inspect " + render("fg", "left").string() + " --right " +
                           render("fg", "right").string() + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json cam = json::parse(r.out)["camera"];
    EXPECT_EQ(cam["parts"][0]["pose"], "worldToCamera") << cam.dump();
    // The castle's fg rig at 64 px wide: b 0.2, f 1800 * 64 / 2048, h = f b / 10.
    const double f = 1800.0 * 64 / 2048;
    EXPECT_LT(rel(cam["pair"]["interaxial"].get<double>(), 0.2), 1e-6) << cam.dump();
    EXPECT_LT(rel(cam["pair"]["focal_px"].get<double>(), f), 1e-6) << cam.dump();
    EXPECT_LT(rel(cam["pair"]["hit_px"].get<double>(), f * 0.2 / 10), 1e-6) << cam.dump();
}

// multirig's own renders: their headers give back the rigs they were rendered with.
TEST(FrameRigsOwnRender, EveryBuiltinSceneGivesBackItsRigs) {
    for (const BuiltinScene& scene : builtin_scenes()) {
        SCOPED_TRACE(scene.name);
        const TempDir tmp;
        const auto r = run_cli("render --scene " + std::string(scene.name) +
                               " --size 48x20 --spp 1 -o " + (tmp.path() / "r").string());
        ASSERT_EQ(r.exit_code, 0) << r.err;
        const RigSet rigs = scale_rig_set(builtin_rigs(scene.name), 48, 20);
        json j = {{"rigs", json::array()}, {"blends", json::array()},
                  {"output", {{"left", "comp/left.exr"}}}};
        for (const Rig& rig : rigs.rigs)
            j["rigs"].push_back({{"name", rig.name},
                                 {"left", (tmp.path() / "r" / (rig.name + ".left.exr")).string()},
                                 {"right", (tmp.path() / "r" / (rig.name + ".right.exr")).string()}});
        for (size_t m = 0; m + 1 < rigs.rigs.size(); ++m)
            j["blends"].push_back({{"start", 20.0 * double(m + 1)}, {"end", 20.0 * double(m + 2)}});
        const Shot s = parse_shot(j, (tmp.path() / "shot.json").string());
        const FrameRigs fr = resolve_frame_rigs(s, 0);
        EXPECT_LT(rel(fr.camera.focal_px, rigs.camera.focal_px), 1e-6);
        EXPECT_LT(std::abs(fr.camera.cx - rigs.camera.cx), 1e-6 * 48);
        ASSERT_EQ(fr.rigs.size(), rigs.rigs.size());
        for (size_t k = 0; k < rigs.rigs.size(); ++k) {
            EXPECT_LT(rel(fr.rigs[k].interaxial, rigs.rigs[k].interaxial), 1e-6) << k;
            EXPECT_LT(std::abs(fr.rigs[k].hit_px - rigs.rigs[k].hit_px),
                      1e-6 * std::max(1.0, std::abs(rigs.rigs[k].hit_px)))
                << k;
        }
    }
}

}  // namespace
}  // namespace multirig
