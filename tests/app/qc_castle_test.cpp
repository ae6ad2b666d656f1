// The stereo QC of the castle with the demo's rigs: the parallax of each source's content agrees
// with `analyze`'s curves (blend_analysis.h: p_c sampled over the blend) and with each rig's
// p(z) = h - f b / z, worked out here from the rig's numbers, at the content's depths; and the
// ground, reaching the camera, is in front of the screen at the bottom edge.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "multirig/app/analysis_report.h"
#include "multirig/pipeline/frame_session.h"
#include "support/test_support.h"

namespace multirig {
namespace {
using nlohmann::json;

// p_c by linear interpolation between analyze's samples.
double curve_at(const ParallaxCurve& c, double z) {
    size_t k = 1;
    while (k + 1 < c.z.size() && c.z[k] < z) ++k;
    const double t = (z - c.z[k - 1]) / (c.z[k] - c.z[k - 1]);
    return c.p_composite[k - 1] + t * (c.p_composite[k] - c.p_composite[k - 1]);
}

TEST(QcCastle, ContentPerRigAgreesWithAnalyze) {
    test::TempDir dir;
    const auto r = test::run_cli("render --scene castle --size 96x40 --spp 1 -o " +
                                 (dir / "renders").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    json j = test::castle_shot("renders", {{"left", "left.exr"}, {"right", "right.exr"}});
    j["blends"][0]["shape"] = "bezier";
    std::ofstream(dir / "shot.json") << j.dump();
    const Shot shot = load_shot((dir / "shot.json").string(), 0);
    FrameJobOptions o;
    o.threads = 2;
    FrameSession session(shot, 0, o, SessionRows::Stream);
    const FrameResult result = session.measure_qc();
    const FrameQc& q = *result.qc;
    const Camera& cam = shot_camera(shot);
    const ShotAnalysis an = analyze_shot(cam, shot.rig_list(), shot.blends);
    ASSERT_EQ(an.curves.size(), 1u);
    // Each rig's p(z) from its numbers: h = f b / zc.
    const auto p_rig = [&](double b, double zc, double z) {
        return cam.focal_px * b / zc - cam.focal_px * b / z;
    };
    ASSERT_EQ(q.content.size(), 3u) << q.to_json().dump(1);
    double share = 0;
    for (const QcContent& c : q.content) {
        share += c.share;
        SCOPED_TRACE(c.name);
        if (c.name == "rig fg") {
            EXPECT_LT(c.depth_max, 20.0);
            EXPECT_NEAR(c.parallax_min_px, p_rig(0.2, 10, c.depth_min), 1e-3);
            EXPECT_NEAR(c.parallax_max_px, p_rig(0.2, 10, c.depth_max), 1e-3);
        } else if (c.name == "blend fg-bg") {
            EXPECT_GE(c.depth_min, 20.0);
            EXPECT_LT(c.depth_max, 60.0);
            EXPECT_NEAR(c.parallax_min_px, curve_at(an.curves[0], c.depth_min), 0.01);
            EXPECT_NEAR(c.parallax_max_px, curve_at(an.curves[0], c.depth_max), 0.01);
        } else {
            EXPECT_EQ(c.name, "rig bg");
            EXPECT_GE(c.depth_min, 60.0);
            EXPECT_NEAR(c.parallax_min_px, p_rig(1.0, 30, c.depth_min), 1e-3);
            EXPECT_NEAR(c.parallax_max_px, p_rig(1.0, 30, c.depth_max), 1e-3);
        }
    }
    EXPECT_NEAR(share, 1.0, 1e-9);
    // The frame's extremes are its sources' extremes.
    EXPECT_EQ(q.px.min, q.content.front().parallax_min_px);
    // The ground reaches the camera: in front of the screen in the bottom row.
    bool bottom = false;
    for (const WindowViolation& v : q.window_violations) bottom |= v.edge == "bottom";
    EXPECT_TRUE(bottom) << q.to_json().dump(1);
}

}  // namespace
}  // namespace multirig
