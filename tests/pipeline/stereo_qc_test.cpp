// The stereo QC of a composite (design.md 11, docs/qc.md) against answers worked out here from
// the rig geometry (design.md 2: p(z) = h - f b / z) and a sphere and a wall traced by the test
// itself, not from the implementation's own formulas.
#include "multirig/pipeline/stereo_qc.h"

#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>

#include "multirig/base/error.h"
#include "multirig/io/exr_writer.h"
#include "multirig/io/flat_exr_reader.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/frame_session.h"
#include "support/synthetic_deep.h"
#include "support/test_support.h"

namespace multirig {
namespace {
using nlohmann::json;

// The frame: 96 x 48 px, f = 60 px; rig "near" b = 1 converged at 20, rig "far" b = 2 converged
// at 30, blended over [12, 40). A sphere (radius 2) in front of the blend, a wall at 100 behind.
constexpr int W = 96, H = 48;
constexpr double F = 60, CX = W / 2.0, CY = H / 2.0;
constexpr double kWallZ = 100, kRadius = 2;
struct TestRig {
    double b, zc;
    double h() const { return F * b / zc; }
    double p(double z) const { return h() - F * b / z; }  // design.md 2, worked out here
};
constexpr TestRig kNear{1.0, 20.0}, kFar{2.0, 30.0};

// The planar depth at which pixel (i, y) of eye e (-1, +1) of `rig` meets the sphere centred at
// (sx, 0, sz), if it does: the ray o + z d, o = (e b/2, 0, 0), d = ((x - cx - e h/2)/f,
// (cy - y)/f, 1).
std::optional<double> sphere_depth(const TestRig& rig, int e, int i, int y, double sx, double sz) {
    const double ox = e * rig.b / 2;
    const double dx = (i + 0.5 - CX - e * rig.h() / 2) / F, dy = (CY - (y + 0.5)) / F;
    const double cx = sx - ox, cz = sz;  // centre relative to the camera
    const double a = dx * dx + dy * dy + 1, bq = dx * cx + cz,
                 c = cx * cx + cz * cz - kRadius * kRadius;
    const double disc = bq * bq - a * c;
    if (disc < 0) return std::nullopt;
    return (bq - std::sqrt(disc)) / a;
}

class StereoQc : public ::testing::Test {
  protected:
    // Writes the four renders of a sphere at (sx, 0, sz) before the wall (every render holds
    // both: the compositor takes each rig's depths) and a shot over them.
    std::string scene(double sx, double sz, const json& output_extra = json::object(),
                      const json& qc = nullptr) {
        sx_ = sx;
        sz_ = sz;
        json rigs = json::array();
        for (int k = 0; k < 2; ++k) {
            const TestRig& rig = k == 0 ? kNear : kFar;
            json r = {
                {"name", k == 0 ? "near" : "far"}, {"interaxial", rig.b}, {"convergence", rig.zc}};
            for (int e : {-1, 1}) {
                const DeepRows rows = test::make_deep_rows(
                    {0, 0, W, H}, {"R"}, false,
                    [&](int i, int y, std::vector<test::SyntheticSample>& out) {
                        if (auto z = sphere_depth(rig, e, i, y, sx, sz))
                            out.push_back({float(*z), float(*z), 1.0f, {0.5f}});
                        out.push_back({float(kWallZ), float(kWallZ), 1.0f, {0.2f}});
                    });
                const std::string name =
                    std::string(k == 0 ? "near" : "far") + (e < 0 ? ".left" : ".right") + ".exr";
                write_deep_exr((dir_ / name).string(), rows, {0, 0, W, H});
                r[e < 0 ? "left" : "right"] = name;
            }
            rigs.push_back(r);
        }
        json output = {{"left", "out/left.exr"}, {"right", "out/right.exr"}, {"parallax", true}};
        output.update(output_extra);
        json shot = {{"camera", {{"width", W}, {"height", H}, {"focal_px", F}}},
                     {"rigs", rigs},
                     {"blends", {{{"start", 12.0}, {"end", 40.0}}}},
                     {"output", output}};
        if (!qc.is_null()) shot["qc"] = qc;
        const std::string path = (dir_ / "shot.json").string();
        std::ofstream(path) << shot.dump(1);
        return path;
    }
    FrameResult run(const std::string& shot_file, int threads = 1) {
        FrameJobOptions o;
        o.threads = threads;
        o.block_rows = 5;  // blocks that do not divide the height
        return run_frame(load_shot(shot_file), 0, o);
    }
    // What pixel (i, y) of eye e shows, worked out here: the sphere (near rig's curve) or the
    // wall (far rig's).
    double expected_parallax(int e, int i, int y) const {
        if (auto z = sphere_depth(kNear, e, i, y, sx_, sz_)) return kNear.p(*z);
        return kFar.p(kWallZ);
    }
    double sx_ = 0, sz_ = 0;
    test::TempDir dir_;
};

// Min and max are p(z) at the sphere's nearest visible point and at the wall; the percentiles
// are the nearest-rank values of every pixel of both eyes; the percentages follow from W.
TEST_F(StereoQc, SphereAndWallGiveTheAnalyticBudget) {
    const FrameResult r = run(scene(0.0, 8.0));
    ASSERT_TRUE(r.qc);
    const FrameQc& q = *r.qc;
    // The nearest point (z = 6) projects within half a pixel of a pixel centre, where the
    // sphere's depth differs from 6 by under (0.5 * 6 / 60)^2 / (2 * 2) = 6e-4: 3e-4 px.
    EXPECT_NEAR(q.px.min, kNear.p(8.0 - kRadius), 0.05);
    EXPECT_NEAR(q.px.max, kFar.p(kWallZ), 0.05);
    std::vector<double> all;
    for (int e : {-1, 1})
        for (int y = 0; y < H; ++y)
            for (int i = 0; i < W; ++i) all.push_back(expected_parallax(e, i, y));
    std::sort(all.begin(), all.end());
    ASSERT_EQ(q.pixels, all.size());  // every pixel is opaque: all counted
    const size_t rank = (all.size() - 1) / 1000;
    EXPECT_NEAR(q.px.min, all.front(), 1e-3);
    EXPECT_NEAR(q.px.p001, all[rank], 1e-3);
    EXPECT_NEAR(q.px.p999, all[all.size() - 1 - rank], 1e-3);
    for (const auto& [px, pct] : {std::pair{q.px.min, q.pct.min},
                                  {q.px.max, q.pct.max},
                                  {q.px.p001, q.pct.p001},
                                  {q.px.p999, q.pct.p999}})
        EXPECT_NEAR(pct, 100.0 * px / W, 1e-9);
    EXPECT_TRUE(q.window_violations.empty()) << q.to_json().dump();
    // Content per rig: the sphere is the near rig's segment, the wall the far rig's.
    ASSERT_EQ(q.content.size(), 2u) << q.to_json().dump();
    EXPECT_EQ(q.content[0].name, "rig near");
    EXPECT_EQ(q.content[0].source, Compositor::segment_source(0));
    EXPECT_NEAR(q.content[0].depth_min, 8.0 - kRadius, 1e-3);
    EXPECT_NEAR(q.content[0].parallax_min_px, kNear.p(q.content[0].depth_min), 1e-3);
    EXPECT_NEAR(q.content[0].parallax_max_px, kNear.p(q.content[0].depth_max), 1e-3);
    EXPECT_EQ(q.content[1].name, "rig far");
    EXPECT_NEAR(q.content[1].parallax_min_px, kFar.p(kWallZ), 1e-4);
    EXPECT_NEAR(q.content[1].share + q.content[0].share, 1.0, 1e-12);
    // tv: +2 % at most; the wall is at 2.8 / 96 = 2.9 %.
    EXPECT_FALSE(q.budget_ok);
    EXPECT_EQ(q.above_max, uint64_t(std::count_if(all.begin(), all.end(),
                                                  [](double p) { return 100.0 * p / W > 2.0; })));
    // The histogram's bins of 0.1 % hold every pixel; the wall's 2.9 % is in bin 29.
    uint64_t total = 0;
    for (uint64_t c : q.counts) total += c;
    EXPECT_EQ(total, q.pixels);
    const int wall_bin = int(std::floor(100.0 * kFar.p(kWallZ) / W / 0.1));
    EXPECT_EQ(q.first_bin + int(q.counts.size()) - 1, wall_bin);
}

// The sphere across the left edge: the left-eye pixels whose point the right eye sees left of
// its frame (i + 0.5 + p < 0), worked out from the traced sphere, are the violation.
TEST_F(StereoQc, SphereAcrossTheLeftEdgeViolatesIt) {
    const double sx = -(CX / F) * 8.0;  // the frame's left edge at depth 8
    const FrameResult r = run(scene(sx, 8.0, json::object(), {{"min_pct", -20}, {"max_pct", 5}}));
    const FrameQc& q = *r.qc;
    std::vector<char> rows(H, 0);
    int window = 0;
    double worst = 0;
    for (int y = 0; y < H; ++y)
        for (int i = 0; i < W; ++i) {
            const double p = expected_parallax(-1, i, y);
            if (i + 0.5 + p < 0) {
                rows[size_t(y)] = 1;
                window = std::max(window, i + 1);
                worst = std::min(worst, p);
            }
        }
    ASSERT_GT(window, 0);
    std::vector<std::array<int, 2>> want_rows;
    for (int y = 0; y < H; ++y)
        if (rows[size_t(y)]) {
            if (!want_rows.empty() && want_rows.back()[1] == y)
                want_rows.back()[1] = y + 1;
            else
                want_rows.push_back({y, y + 1});
        }
    ASSERT_FALSE(q.window_violations.empty()) << q.to_json().dump();
    const WindowViolation& v = q.window_violations[0];
    EXPECT_EQ(v.edge, "left");
    EXPECT_EQ(v.rows, want_rows);
    EXPECT_EQ(v.window_px, window);
    EXPECT_NEAR(v.worst_px, worst, 1e-3);
    EXPECT_LE(v.window_px, int(std::ceil(-v.worst_px)));
    for (const WindowViolation& other : q.window_violations) EXPECT_NE(other.edge, "right");
    EXPECT_FALSE(q.window_ok);
    EXPECT_FALSE(q.within_limits());
    // The stats entry's names, which scripts depend on.
    const json j = q.to_json();
    EXPECT_EQ(j["window_violations"][0]["edge"], "left");
    EXPECT_EQ(j["window_violations"][0]["window_px"], window);
    EXPECT_TRUE(j["parallax_px"]["p001"].is_number());
    EXPECT_TRUE(j["parallax_pct"]["p999"].is_number());
    // Moved inside the frame (its nearest point 7 px in front, 15 px from the edge): none.
    const FrameResult inside = run(scene(sx + 4.0, 8.0));
    for (const WindowViolation& other : inside.qc->window_violations)
        EXPECT_EQ(other.severity, "low") << inside.qc->to_json().dump();
    EXPECT_TRUE(inside.qc->window_ok);
}

// Mirrored: across the right edge, the right-eye pixels whose point the left eye sees right of
// its frame (i + 0.5 - p > W) violate it, and "auto" masks the right eye's last columns.
TEST_F(StereoQc, SphereAcrossTheRightEdgeViolatesIt) {
    const double sx = (CX / F) * 8.0;
    const FrameResult r = run(scene(sx, 8.0, {{"floating_window", "auto"}}));
    int window = 0;
    double worst = 0;
    for (int y = 0; y < H; ++y)
        for (int i = 0; i < W; ++i) {
            const double p = expected_parallax(1, i, y);
            if (i + 0.5 - p > W) {
                window = std::max(window, W - i);
                worst = std::min(worst, p);
            }
        }
    ASSERT_GT(window, 0);
    // The output is masked: its QC has no right violation, and the masks are the measured ones.
    EXPECT_EQ(r.qc->window.right_px, window);
    EXPECT_EQ(r.qc->window.left_px, 0);
    for (const WindowViolation& v : r.qc->window_violations) EXPECT_NE(v.edge, "right");
    const FlatImage right = read_flat_exr((dir_ / "out/right.exr").string());
    const int A = right.find("A"), R = right.find("R");
    for (int y = 0; y < H; ++y) {
        EXPECT_EQ(right.at(A, W - window, y), 1.0f);
        EXPECT_EQ(right.at(R, W - window, y), 0.0f);
        EXPECT_NE(right.at(R, W - window - 1, y), 0.0f);  // the sphere or the wall
    }
    // Unmasked, the measure is the analytic one.
    const FrameResult plain = run(scene(sx, 8.0));
    ASSERT_FALSE(plain.qc->window_violations.empty());
    EXPECT_EQ(plain.qc->window_violations[0].edge, "right");
    EXPECT_EQ(plain.qc->window_violations[0].window_px, window);
    EXPECT_NEAR(plain.qc->window_violations[0].worst_px, worst, 1e-3);
}

// "auto" masks exactly the violation's columns of the left eye (black, opaque, no depth), leaves
// the rest and the right eye as they were, and the output's QC no longer finds the violation.
TEST_F(StereoQc, AutoFloatingWindowMasksExactlyTheViolation) {
    const double sx = -(CX / F) * 8.0;
    const FrameResult plain = run(scene(sx, 8.0));
    const int window = plain.qc->fix_widths().left_px;
    ASSERT_GT(window, 0);
    EXPECT_EQ(plain.qc->fix_widths().right_px, 0);
    const FlatImage left0 = read_flat_exr((dir_ / "out/left.exr").string());
    const FlatImage right0 = read_flat_exr((dir_ / "out/right.exr").string());

    const FrameResult masked = run(scene(sx, 8.0, {{"floating_window", "auto"}}));
    const FlatImage left = read_flat_exr((dir_ / "out/left.exr").string());
    const FlatImage right = read_flat_exr((dir_ / "out/right.exr").string());
    const int R = left.find("R"), A = left.find("A"), Z = left.find("Z");
    for (int y = 0; y < H; ++y)
        for (int i = 0; i < W; ++i) {
            if (i < window) {
                EXPECT_EQ(left.at(R, i, y), 0.0f) << i << "," << y;
                EXPECT_EQ(left.at(A, i, y), 1.0f) << i << "," << y;
                EXPECT_TRUE(std::isinf(left.at(Z, i, y))) << i << "," << y;
            } else {
                EXPECT_EQ(left.at(R, i, y), left0.at(R, i, y)) << i << "," << y;
            }
            EXPECT_EQ(right.at(R, i, y), right0.at(R, i, y)) << i << "," << y;
        }
    ASSERT_TRUE(masked.qc);
    EXPECT_EQ(masked.qc->window.left_px, window);
    for (const WindowViolation& v : masked.qc->window_violations)
        EXPECT_NE(v.edge, "left") << masked.qc->to_json().dump();
    // The masked columns are not counted.
    EXPECT_EQ(masked.qc->pixels, plain.qc->pixels - uint64_t(window) * H);

    // The headers: the window and the QC of the pixels as written.
    Imf::InputFile file((dir_ / "out/left.exr").string().c_str());
    const Imf::Header& h = file.header();
    EXPECT_EQ(h.typedAttribute<Imf::DoubleAttribute>("multirig:masked_left_px").value(), window);
    EXPECT_EQ(h.typedAttribute<Imf::DoubleAttribute>("multirig:qc.window_left_px").value(), 0.0);
    EXPECT_FLOAT_EQ(
        float(h.typedAttribute<Imf::DoubleAttribute>("multirig:qc.parallax_px.min").value()),
        float(masked.qc->px.min));
    EXPECT_EQ(h.typedAttribute<Imf::StringAttribute>("multirig:floating_window").value(), "auto");
}

// The QC does not depend on the thread count or the block size, and the outputs' headers carry
// the stats' figures.
TEST_F(StereoQc, FiguresDoNotDependOnThreadsAndReachTheHeaders) {
    const std::string shot = scene(-3.0, 8.0, {{"deep", true}, {"stereo", "out/stereo.exr"}});
    const FrameResult one = run(shot, 1);
    const FrameResult four = run(shot, 4);
    EXPECT_EQ(one.qc->to_json(), four.qc->to_json());
    for (const char* file : {"out/left.exr", "out/right.exr", "out/left.deep.exr"}) {
        Imf::InputFile in((dir_ / file).string().c_str());
        for (const auto& [name, value] : four.qc->header_numbers()) {
            const auto* a = in.header().findTypedAttribute<Imf::DoubleAttribute>(name);
            ASSERT_TRUE(a) << file << " " << name;
            EXPECT_EQ(a->value(), value) << file << " " << name;
        }
    }
    Imf::MultiPartInputFile stereo((dir_ / "out/stereo.exr").string().c_str());
    ASSERT_EQ(stereo.parts(), 2);
    for (int part = 0; part < 2; ++part)
        for (const auto& [name, value] : four.qc->header_numbers()) {
            const auto* a = stereo.header(part).findTypedAttribute<Imf::DoubleAttribute>(name);
            ASSERT_TRUE(a) << "stereo part " << part << " " << name;
            EXPECT_EQ(a->value(), value) << "stereo part " << part << " " << name;
        }
    // Every pixel is opaque: the parallax channel (at Z) is the QC's parallax (at alpha 0.5),
    // so its extremes over both eyes are the QC's.
    float lo = 1e30f, hi = -1e30f;
    for (const char* eye : {"out/left.exr", "out/right.exr"}) {
        const FlatImage img = read_flat_exr((dir_ / eye).string());
        const int P = img.find("parallax");
        ASSERT_GE(P, 0);
        for (float v : img.channels[size_t(P)].values) lo = std::min(lo, v), hi = std::max(hi, v);
    }
    EXPECT_EQ(lo, float(four.qc->px.min));
    EXPECT_EQ(hi, float(four.qc->px.max));
    Imf::InputFile deep((dir_ / "out/left.deep.exr").string().c_str());
    EXPECT_EQ(
        deep.header().typedAttribute<Imf::StringAttribute>("multirig:floating_window").value(),
        "not applied: the deep output is left as it is");
}

// A stamp's "qc" read back: the figures round-trip, and any field of the wrong type anywhere is
// an Error naming it (the qc command and the report then measure again or say so), never another
// exception.
TEST_F(StereoQc, StampFiguresReadBackOrAreRefused) {
    const FrameResult r = run(scene(-(CX / F) * 8.0, 8.0));
    const json good = r.qc->to_json();
    EXPECT_EQ(frame_qc_from_json(good, "qc").to_json(), good);
    std::vector<json::json_pointer> paths;
    const std::function<void(const json&, const json::json_pointer&)> walk =
        [&](const json& j, const json::json_pointer& at) {
            paths.push_back(at);
            if (j.is_object())
                for (const auto& [k, v] : j.items()) walk(v, at / k);
            if (j.is_array())
                for (size_t k = 0; k < j.size() && k < 3; ++k) walk(j[k], at / k);
        };
    walk(good, json::json_pointer());
    for (const json::json_pointer& at : paths)
        for (const json& wrong : {json("x"), json::array(), json::object(), json(-1.5)}) {
            json bad = good;
            bad[at] = wrong;
            try {
                frame_qc_from_json(bad, "qc");
            } catch (const Error&) {
            } catch (const std::exception& e) {
                ADD_FAILURE() << at.to_string() << " = " << wrong.dump() << ": " << e.what();
            }
        }
}

// The accumulator tests' frame: 100x30, rigs a and b, one blend [10, 20). Only its camera and
// blend matter: the blocks are written by hand.
Compositor small_compositor() {
    Camera cam;
    cam.width = 100;
    cam.height = 30;
    cam.focal_px = 100;
    cam.cx = 50;
    cam.cy = 15;
    BlendSettings blend;
    blend.start = 10;
    blend.end = 20;
    return Compositor(cam, {{"a", 1.0, 0.0}, {"b", 2.0, 20.0}}, {blend}, CompositorOptions{});
}

// The percentiles are the nearest-rank values (one pass, exact), whatever the order the pixels
// come in.
TEST(QcAccumulator, PercentilesAreNearestRank) {
    const Compositor comp = small_compositor();
    const Camera& cam = comp.camera();
    for (const int visible : {1, 999, 1001, 6000}) {
        QcAccumulator acc(comp, QcLimits::tv());
        std::vector<float> values;
        std::array<Compositor::EyeRows, 2> block;
        for (auto& eye : block) {
            eye.flat.data_window = {0, 0, cam.width, cam.height};
            eye.visible_parallax.assign(size_t(cam.width * cam.height), Compositor::kNotVisible);
            eye.visible_depth.assign(eye.visible_parallax.size(), 10.0f);
            eye.visible_source.assign(eye.visible_parallax.size(), 0);
        }
        for (int k = 0; k < visible; ++k) {
            // A permutation of 0..visible-1, spread over both eyes' pixels, all inside the frame
            // (parallax 0..visible-1 is no violation: p >= 0).
            const float p = float((k * 7919) % visible);
            values.push_back(p);
            block[size_t(k % 2)].visible_parallax[size_t(k / 2)] = p;
        }
        acc.add(block);
        const FrameQc q = acc.finish();
        std::sort(values.begin(), values.end());
        const size_t r = (values.size() - 1) / 1000;
        EXPECT_EQ(q.pixels, values.size());
        EXPECT_EQ(q.px.p001, values[r]) << visible;
        EXPECT_EQ(q.px.p999, values[values.size() - 1 - r]) << visible;
        EXPECT_EQ(q.px.min, values.front());
        EXPECT_EQ(q.px.max, values.back());
    }
}

// The eyes fed to two accumulators and merged (FrameSession's QC runs one per eye, on two
// threads) give the figures of one accumulator fed both, exactly: counts, extremes, percentiles
// (the tails trimmed many times), the histogram, the edges' marks and the content per source.
TEST(QcAccumulator, EyesMergedAreOneAccumulator) {
    const Compositor comp = small_compositor();
    const Camera& cam = comp.camera();
    const FloatingWidths window{3, 5};
    QcAccumulator both(comp, QcLimits::tv(), window);
    std::array<QcAccumulator, 2> eyes{QcAccumulator(comp, QcLimits::tv(), window),
                                      QcAccumulator(comp, QcLimits::tv(), window)};
    uint32_t seed = 12345;
    const auto next = [&] { return seed = seed * 1664525u + 1013904223u; };
    for (int y0 = 0; y0 < cam.height; y0 += 10) {
        std::array<Compositor::EyeRows, 2> block;
        for (auto& eye : block) {
            eye.flat.data_window = {0, y0, cam.width, y0 + 10};
            const size_t n = size_t(cam.width) * 10;
            eye.visible_parallax.resize(n);
            eye.visible_depth.resize(n);
            eye.visible_source.resize(n);
            for (size_t k = 0; k < n; ++k) {
                const uint32_t r = next();
                // Parallax -6 .. +6 px (both side edges violated), every 8th pixel not visible.
                eye.visible_parallax[k] =
                    r % 8 == 0 ? Compositor::kNotVisible : float(int(r >> 8) % 1201 - 600) / 100;
                eye.visible_depth[k] = float((r >> 4) % 1000) / 10;
                eye.visible_source[k] = int16_t((r >> 12) % 3);
            }
        }
        both.add(block);
        eyes[0].add_eye(block, 0);
        eyes[1].add_eye(block, 1);
    }
    eyes[0].merge(eyes[1]);
    const json expected = both.finish().to_json(), merged = eyes[0].finish().to_json();
    EXPECT_EQ(merged, expected);
    EXPECT_FALSE(expected["window_violations"].empty()) << expected;  // the edges were exercised
    EXPECT_GT(expected["pixels"].get<uint64_t>(), 2000u) << expected;
}

}  // namespace
}  // namespace multirig
