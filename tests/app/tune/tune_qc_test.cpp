// The QC chart of the tune page over the frames (app/tune/tune_qc.h): a frame's QC comes from
// this session's last whole frame there, else from its stamp when current (not when stale), and
// each frame carries the blends at it, keys evaluated.
#include "multirig/app/tune/tune_qc.h"

#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "multirig/app/tune/tune_session.h"
#include "multirig/pipeline/frame_job.h"
#include "support/frame_sequence.h"
#include "support/test_support.h"

namespace multirig {
namespace {

using nlohmann::json;

TEST(TuneQc, EachFramesQcFromTheSessionElseItsCurrentStamp) {
    test::TempDir dir;
    const test::FrameSequence seq = test::make_frame_sequence(dir.path(), 1, 3);
    FrameJobOptions o;
    o.threads = 2;
    // Frame 1 composited by the frame job, with its stamp.
    const Shot shot = load_shot(seq.shot.string(), 1);
    FrameJobOptions stamped = o;
    stamped.stamp = true;
    const FrameResult written = run_frame(shot, 1, stamped);
    ASSERT_TRUE(written.qc);

    TuneSession session(seq.shot.string(), {1, 2, 3}, 2, o);  // composites frame 2
    std::vector<BlendSettings> blends = session.saved();
    std::vector<ShotKey> keys = {
        {KeyOwner::Blend, 0, "start", KeyCurve({{1, 20.0}, {3, 30.0}}, KeyInterp::Linear)}};
    const std::vector<TuneQcFrame> frames = session.qc_frames(blends, keys);
    ASSERT_EQ(frames.size(), 3u);
    EXPECT_EQ(frames[0].source, "stamp");
    ASSERT_TRUE(frames[0].qc);
    EXPECT_EQ(frames[0].qc->to_json()["parallax_pct"], written.qc->to_json()["parallax_pct"]);
    EXPECT_EQ(frames[1].source, "measured");
    ASSERT_TRUE(frames[1].qc);
    EXPECT_EQ(frames[2].source, "");
    EXPECT_FALSE(frames[2].qc);
    for (size_t k = 0; k < 3; ++k) {
        ASSERT_EQ(frames[k].blends.size(), 1u);
        EXPECT_DOUBLE_EQ(frames[k].blends[0].start, 20.0 + 5.0 * double(k));  // the keys
        EXPECT_EQ(frames[k].blends[0].end, 60.0);
        EXPECT_LT(frames[k].blends[0].p_start_pct, frames[k].blends[0].p_end_pct);  // consistent
    }
    const json j = tune_qc_json(frames, shot.qc);
    EXPECT_EQ(j["frames"].size(), 3u);
    EXPECT_FALSE(j["frames"][0]["qc"].contains("histogram"));
    EXPECT_TRUE(j["frames"][2]["qc"].is_null());

    // A frame composited here becomes its point; a stamp gone stale (the shot changed) is none.
    session.composite(3, blends, {}, nullptr);
    EXPECT_EQ(session.qc_frames(blends, {})[2].source, "measured");
    json changed = json::parse(test::file_bytes(seq.shot));
    changed["blends"][0]["end"] = 61.0;
    std::ofstream(seq.shot) << changed.dump(2);
    TuneSession later(seq.shot.string(), {1, 2, 3}, 3, o);
    EXPECT_EQ(later.qc_frames(later.saved(), {})[0].source, "");
}

}  // namespace
}  // namespace multirig
