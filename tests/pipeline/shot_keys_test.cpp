// Keyed shots (pipeline/shot_keys.h): each frame of a keyed shot is, bit for bit, the still shot
// of that frame's values (the oracle: the still shot, typed by hand from shot_json_at, through
// the same composite), for linear, step and smooth keys on blends and on rigs; and a frame's
// values are checked, and named with the frame, before anything is composited.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "multirig/base/error.h"
#include "multirig/pipeline/camera_move.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/frame_rigs.h"
#include "multirig/pipeline/shot.h"
#include "multirig/render/builtin_scenes.h"
#include "multirig/render/deep_renderer.h"
#include "support/test_support.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The castle move's frames 1, 17, 33 and 49 at 256x108, rendered once for the suite.
class KeyedShotTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        dir_ = new test::TempDir();
        const CameraMove& move = *find_camera_move("castle");
        const Camera cam = scale_rig_set(builtin_rigs("castle"), 256, 108).camera;
        DeepRenderFilesOptions o;
        o.scene_label = "castle";
        o.render.spp = 2;
        shot_file_ = render_camera_move(move, builtin_scene("castle"), cam, frames(),
                                        dir_->path(), o);
    }
    static void TearDownTestSuite() { delete dir_; }
    static std::vector<int> frames() { return {1, 17, 33, 49}; }
    static json move_shot() { return load_json_file(shot_file_); }

    static FrameImages composite(const json& shot, int frame) {
        FrameJobOptions o;
        o.threads = 2;
        return composite_frame(parse_shot(shot, shot_file_), frame, o);
    }

    // Every frame of `keyed` against the still shot of its values, and (so that the check can
    // fail) against the still shot of the first frame where the values differ.
    static void expect_frames_are_their_still_shots(const json& keyed) {
        int differing = 0;
        for (int f : frames()) {
            SCOPED_TRACE("frame " + std::to_string(f));
            const json still = shot_json_at(keyed, f);
            EXPECT_TRUE(parse_shot(still, shot_file_).keys.empty());
            const FrameImages a = composite(keyed, f), b = composite(still, f);
            for (int e = 0; e < 2; ++e) {
                ASSERT_EQ(a.eyes[e].channels.size(), b.eyes[e].channels.size());
                for (size_t c = 0; c < a.eyes[e].channels.size(); ++c)
                    EXPECT_EQ(a.eyes[e].channels[c].values, b.eyes[e].channels[c].values);
            }
            if (still == shot_json_at(keyed, frames()[0])) continue;
            ++differing;
            json first_values = shot_json_at(keyed, frames()[0]);
            first_values["header_cameras"] = "override";  // not this frame's renders' values
            const FrameImages first = composite(first_values, f);
            EXPECT_NE(first.eyes[0].channels[0].values, a.eyes[0].channels[0].values);
        }
        EXPECT_GE(differing, 2);
    }

    static test::TempDir* dir_;
    static std::string shot_file_;
};
test::TempDir* KeyedShotTest::dir_ = nullptr;
std::string KeyedShotTest::shot_file_;

std::string refusal(const std::function<void()>& f) {
    try {
        f();
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

}  // namespace

// The move: smooth blend keys, linear interaxial keys, smooth convergence keys, checked against
// each frame's headers.
TEST_F(KeyedShotTest, TheMovesFramesAreTheirStillShots) {
    const json shot = move_shot();
    EXPECT_EQ(parse_shot(shot, shot_file_).keys.size(), 6u);
    expect_frames_are_their_still_shots(shot);
}

TEST_F(KeyedShotTest, StepAndLinearBlendKeysAreTheirStillShots) {
    json shot = move_shot();
    shot["blends"][0]["start"] = {{"keys", {{1, 20.0}, {20, 17.0}, {40, 16.5}}}, {"interp", "step"}};
    shot["blends"][0]["end"] = {{"keys", {{1, 60.0}, {49, 55.0}}}, {"interp", "linear"}};
    shot["blends"][0]["tension"] = {{"keys", {{1, 0.5}, {49, 0.9}}}, {"interp", "smooth"}};
    EXPECT_EQ(shot_json_at(shot, 33)["blends"][0]["start"], 17.0);
    EXPECT_EQ(shot_json_at(shot, 33)["blends"][0]["end"], 60.0 - 5.0 * 32 / 48);
    expect_frames_are_their_still_shots(shot);
}

// Rig keys that are not the renders' (step keys on fg, a keyed hit_px on bg): with
// header_cameras "override" the shot's values are used, each frame its own.
TEST_F(KeyedShotTest, StepRigKeysAreTheirStillShots) {
    json shot = move_shot();
    shot["header_cameras"] = "override";
    shot["rigs"][0]["interaxial"] = {{"keys", {{1, 0.1}, {30, 0.06}}}, {"interp", "step"}};
    shot["rigs"][1].erase("convergence");
    shot["rigs"][1]["hit_px"] = {{"keys", {{1, 10.0}, {49, 8.0}}}, {"interp", "linear"}};
    expect_frames_are_their_still_shots(shot);
}

TEST_F(KeyedShotTest, EachFramesStampAndFrameRigsHoldItsOwnValues) {
    const Shot shot = parse_shot(move_shot(), shot_file_);
    const FrameRigs at33 = resolve_frame_rigs(shot, 33);
    const auto key = std::find_if(shot.keys.begin(), shot.keys.end(), [](const ShotKey& k) {
        return k.path() == "blends[0].start";
    });
    ASSERT_NE(key, shot.keys.end());
    const KeyCurve& start = key->curve;
    EXPECT_EQ(at33.blends.at(0).start, start.at(33));
    EXPECT_EQ(at33.to_json()["blends"][0]["start"], start.at(33));
    EXPECT_NEAR(at33.rigs[0].interaxial, 0.1 - 0.06 * 32 / 47, 1e-12);
    EXPECT_NE(at33.rigs[0].interaxial, resolve_frame_rigs(shot, 1).rigs[0].interaxial);
}

// Every frame is checked before any is composited; the first failing one is named.
TEST_F(KeyedShotTest, AFramesBadValuesAreNamedWithTheFrame) {
    json shot = move_shot();
    shot["blends"][0]["end"] = {{"keys", {{1, 60.0}, {17, 58.0}, {33, 10.0}}}};
    const Shot s = parse_shot(shot, shot_file_);
    const std::string file = shot_file_;
    const std::string message = refusal([&] { validate_shot_frames(s, frames(), false); });
    EXPECT_EQ(message.rfind(file + ": blends[0]: frame 33: ", 0), 0u) << message;
    EXPECT_NE(message.find("(10)"), std::string::npos) << message;
    EXPECT_EQ(refusal([&] { validate_shot_frames(s, {1, 17}, false); }), "");

    shot = move_shot();
    shot["rigs"][0]["interaxial"] = {{"keys", {{1, 0.1}, {49, -0.1}}}};
    shot["header_cameras"] = "override";
    const Shot r = parse_shot(shot, shot_file_);
    EXPECT_EQ(refusal([&] { validate_shot_frames(r, frames(), false); }),
              file + ": rigs[0].interaxial: frame 33: must be > 0");
}

TEST(ShotKeys, OnlyNumericBlendAndRigValuesAreKeyable) {
    std::vector<std::string> blend(keyable_blend_values().begin(), keyable_blend_values().end());
    EXPECT_EQ(blend, (std::vector<std::string>{"start", "end", "ratio", "tension"}));
    json shot = test::castle_shot("r", {{"left", "out.exr"}});
    shot["blends"][0]["shape"] = {{"keys", {{1, 1}}}};
    EXPECT_EQ(refusal([&] { parse_shot(shot, "shot.json"); }),
              "shot.json: blends[0].shape: cannot be keyed (the keyable values are start, end, "
              "ratio, tension)");
    shot = test::castle_shot("r", {{"left", "out.exr"}});
    shot["rigs"][1]["name"] = {{"keys", {{1, 1}}}};
    EXPECT_EQ(refusal([&] { parse_shot(shot, "shot.json"); }),
              "shot.json: rigs[1].name: cannot be keyed (the keyable values are interaxial, "
              "convergence, hit_px)");
}

TEST(ShotKeys, SetShotKeyReplacesAddsAndRemoves) {
    json j = test::castle_shot("r", {{"left", "out.exr"}});
    j["blends"][0]["start"] = {{"keys", {{1, 20}, {9, 30}}}};
    Shot shot = parse_shot(j, "shot.json");
    ASSERT_EQ(shot.keys.size(), 1u);
    EXPECT_EQ(shot.blends[0].start, 20);  // the still shot holds the first key
    const KeyCurve end({{1, 50.0}, {5, 70.0}}, KeyInterp::Step);
    set_shot_key(shot, KeyOwner::Blend, 0, "end", &end);
    set_shot_key(shot, KeyOwner::Blend, 0, "start", &end);
    ASSERT_EQ(shot.keys.size(), 2u);
    EXPECT_EQ(shot_values_at(shot, 6).blends[0].end, 70.0);
    EXPECT_EQ(shot_values_at(shot, 6).blends[0].start, 70.0);
    set_shot_key(shot, KeyOwner::Blend, 0, "start", nullptr);
    ASSERT_EQ(shot.keys.size(), 1u);
    EXPECT_EQ(shot.keys[0].name, "end");
}

}  // namespace multirig
