// design.md 7, coverage: the opaque ground of `castle`, seen by both rigs through the whole blend,
// keeps alpha >= 0.999 in `mix` mode and shows the paper's dip to 1 - w(1-w) = 0.75 at mid-blend
// in `paper` mode. Oracle: the ground plane's analytic depth (y = -1.5, so row y sees it at
// z = -1.5 / row_slope(y)) picks the pixels where nothing but ground is visible, and the
// closed-form coverage 1 - w(1-w) of two "over"-composited samples with weights w and 1 - w.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "multirig/pipeline/compositor.h"
#include "multirig/render/builtin_scenes.h"
#include "multirig/render/deep_renderer.h"

namespace multirig {
namespace {

struct Renders {
    std::vector<std::array<DeepRows, 2>> rows{2};
    std::vector<std::array<const DeepRows*, 2>> inputs{2};
};

constexpr double kGroundY = -1.5;  // scenes/castle.json: "ground", point [0, -1.5, 0], normal +y

// Ground pixels of row y, where nothing but ground is visible: (1) the composite's Z is the
// ground's analytic depth at the row to within the depth span of the row (the renders' ground
// sample is the mean depth of the pixel's rays); (2) in every render (both rigs, both eyes) the
// deep pixels within kReach columns hold one opaque sample at that depth and nothing else. (2)
// keeps out the pixels next to the rock and the post: there a curved ray can pass beside an
// object that hides the ground from one rig, which gets no ground sample in that column, a hole
// that is real (docs/quality.md) but not the coverage property asserted here. kReach covers the
// largest shift |delta| between ray and column in the blend (about 3 px at this size).
// Columns within W/8 of the frame edges are left out: there one rig's column leaves the frame and
// the other gets weight 1 (design.md 3.3), which is no dip.
constexpr int kReach = 6;

struct GroundPixels {
    std::vector<std::pair<int, int>> xy;
};

bool ground_span(const Camera& cam, int y, double& lo, double& hi) {
    if (!(cam.row_slope(y + 1) < 0)) return false;
    const double a = kGroundY / cam.row_slope(y), b = kGroundY / cam.row_slope(y + 1);
    lo = std::min(a, b);
    hi = std::max(a, b);
    if (!(cam.row_slope(y) < 0)) hi = INFINITY;
    return true;
}

bool pure_ground(const DeepRows& r, int x, int y, double lo, double hi) {
    if (r.sample_count(x, y) != 1) return false;
    const uint64_t s = r.first_sample(x, y);
    const double z = r.channels[size_t(r.find("Z"))].values[s];
    const double a = r.channels[size_t(r.find("A"))].values[s];
    return z >= lo && z <= hi && a >= 0.999;
}

Renders render_castle(const RigSet& rs, const RenderOptions& ro) {
    const Scene scene = builtin_scene("castle");
    Renders r;
    const Bounds frame{0, 0, rs.camera.width, rs.camera.height};
    for (int k = 0; k < 2; ++k)
        for (int e = 0; e < 2; ++e) {
            r.rows[size_t(k)][size_t(e)] =
                render_deep(scene, rs.camera, rs.rigs[size_t(k)], eye_at(e), frame, ro);
            r.inputs[size_t(k)][size_t(e)] = &r.rows[size_t(k)][size_t(e)];
        }
    return r;
}

// With `beside_occluders`, condition (2) is dropped: every pixel whose composite Z is the
// ground's, including those beside the rock and the post where one rig's column holds no ground.
GroundPixels ground_pixels(const Camera& cam, const FlatImage& img, const Renders& renders,
                           double z_lo, double z_hi, bool beside_occluders = false) {
    GroundPixels g;
    const int zc = img.find("Z");
    for (int y = 0; y < cam.height; ++y) {
        double lo, hi;
        if (!ground_span(cam, y, lo, hi)) continue;
        const double z_row = kGroundY / cam.row_slope(y + 0.5);
        if (z_row < z_lo || z_row > z_hi) continue;
        for (int x = cam.width / 8; x < cam.width - cam.width / 8; ++x) {
            const double z = img.at(zc, x, y);
            if (!(z >= lo && z <= hi)) continue;
            bool pure = true;
            for (const auto& rig : renders.rows)
                for (const auto& eye : rig)
                    for (int c = x - kReach; c <= x + kReach && pure && !beside_occluders; ++c)
                        pure = pure_ground(eye, c, y, lo, hi);
            if (pure) g.xy.emplace_back(x, y);
        }
    }
    return g;
}

// resample / visibility: design.md 3.6; nearest without visibility is the paper's taking (3.2).
std::array<Compositor::EyeRows, 2> composite(const RigSet& rs, const Renders& r, AlphaMode alpha,
                                             Resample resample, bool visibility) {
    BlendSettings b;
    b.start = kBuiltinBlendZa;
    b.end = kBuiltinBlendZb;
    b.alpha = alpha;
    b.resample = resample;
    b.visibility = visibility;
    Compositor comp(rs.camera, rs.rigs, {b}, {});
    std::array<Compositor::EyeRows, 2> out;
    CompositeStats stats;
    comp.composite_rows(r.inputs, 0, rs.camera.height, out, stats);
    return out;
}
// The two takings every mix coverage test runs: the paper's (nearest, no visibility) and
// design.md 3.6's defaults (linear, visibility), whose slots keep one transmittance each so that
// an opaque surface in both neighbouring columns keeps coverage 1.
struct Taking {
    Resample resample;
    bool visibility;
    const char* name;
};
constexpr Taking kTakings[] = {{Resample::Nearest, false, "nearest, no visibility"},
                               {Resample::Linear, true, "linear, visibility"}};

// Renders on a regular grid of rays (2x2): both rigs' ground samples of a row then have exactly
// the same depth (the mean of the same rays' depths, which depend on the row only), so `mix` must
// give coverage 1 up to float rounding. (With jittered renders the two rigs' ground depths differ
// by a fraction of the row's depth span dz, and `mix` coverage may drop by dz/(zb - za), a few
// thousandths: the next test measures it, docs/quality.md reports it.)
TEST(CompositeCoverage, MixKeepsTheGroundOpaqueAndPaperDips) {
    const RigSet rs = scale_rig_set(builtin_rigs("castle"), 512, 215);
    RenderOptions ro;
    ro.spp = 4;
    ro.jitter = false;
    const Renders r = render_castle(rs, ro);
    // The paper's dip is a property of its taking: one sample per rig with weight w (with linear
    // taps paper overs up to four views' samples and dips lower).
    const auto paper = composite(rs, r, AlphaMode::Paper, Resample::Nearest, false);
    for (const Taking& taking : kTakings) {
        const auto mix = composite(rs, r, AlphaMode::Mix, taking.resample, taking.visibility);
        const double za = kBuiltinBlendZa, zb = kBuiltinBlendZb, zm = 0.5 * (za + zb);
        for (int e = 0; e < 2; ++e) {
            const FlatImage& m = mix[size_t(e)].flat;
            const FlatImage& p = paper[size_t(e)].flat;
            const int am = m.find("A"), ap = p.find("A");
            // Mix: through the whole blend.
            const GroundPixels all = ground_pixels(rs.camera, m, r, za, zb);
            ASSERT_GT(all.xy.size(), 1000u);
            double min_a = 1;
            for (auto [x, y] : all.xy) min_a = std::min(min_a, double(m.at(am, x, y)));
            std::cout << to_string(eye_at(e)) << ": mix (" << taking.name << "), " << all.xy.size()
                      << " ground pixels in the blend, min alpha " << min_a << "\n";
            EXPECT_GE(min_a, 0.999);
            // Paper: the rows at mid-blend (|z - 40| <= 2, so u = 0.5 +- 0.05 and
            // 1 - w(1-w) = 0.75 + (u - 0.5)^2 in [0.75, 0.7525]).
            const GroundPixels mid = ground_pixels(rs.camera, p, r, zm - 2, zm + 2);
            ASSERT_GT(mid.xy.size(), 100u);
            double lo = 1, hi = 0, sum = 0;
            for (auto [x, y] : mid.xy) {
                const double a = p.at(ap, x, y);
                lo = std::min(lo, a);
                hi = std::max(hi, a);
                sum += a;
            }
            std::cout << to_string(eye_at(e)) << ": paper, " << mid.xy.size()
                      << " ground pixels at mid-blend, alpha in [" << lo << ", " << hi << "], mean "
                      << sum / double(mid.xy.size()) << "\n";
            EXPECT_NEAR(lo, 0.75, 0.02);
            EXPECT_NEAR(hi, 0.75, 0.02);
            // And mix at the same pixels is opaque (the same pixels, not just some others).
            for (auto [x, y] : mid.xy) EXPECT_GE(m.at(am, x, y), 0.999) << x << "," << y;
            RecordProperty(std::string("mix_min_alpha_") + to_string(eye_at(e)) + "_" +
                               to_string(taking.resample),
                           std::to_string(min_a));
            RecordProperty(std::string("paper_mid_alpha_mean_") + to_string(eye_at(e)),
                           std::to_string(sum / double(mid.xy.size())));
        }
    }
}

// Jittered renders (what `multirig render` writes): the two rigs' ground samples of one pixel are
// at slightly different mean depths, and `mix` loses at most dz/(zb - za) of coverage (design.md
// 3.3). Bound: the row's depth span at mid-blend is about z^2 / (f * 1.5) = 2.4 scene units here,
// the rigs' mean depths differ by well under half of it, so coverage >= 1 - 1.2/40 = 0.97; the
// mean over the ground pixels must stay >= 0.997 (measured: min 0.983, mean 0.9990 at 4 rays per
// pixel with the paper's taking; min 1 with both options on, asserted >= 0.999).
TEST(CompositeCoverage, MixWithJitteredRendersLosesAtMostTheDepthMismatch) {
    const RigSet rs = scale_rig_set(builtin_rigs("castle"), 512, 215);
    RenderOptions ro;
    ro.spp = 4;
    const Renders r = render_castle(rs, ro);
    for (const Taking& taking : kTakings) {
        const auto mix = composite(rs, r, AlphaMode::Mix, taking.resample, taking.visibility);
        for (int e = 0; e < 2; ++e) {
            const FlatImage& m = mix[size_t(e)].flat;
            const int am = m.find("A");
            const GroundPixels all =
                ground_pixels(rs.camera, m, r, kBuiltinBlendZa, kBuiltinBlendZb);
            ASSERT_GT(all.xy.size(), 1000u);
            double min_a = 1, sum = 0;
            for (auto [x, y] : all.xy) {
                min_a = std::min(min_a, double(m.at(am, x, y)));
                sum += m.at(am, x, y);
            }
            std::cout << to_string(eye_at(e)) << ": mix (jittered renders, " << taking.name
                      << "), min alpha " << min_a << ", mean " << sum / double(all.xy.size())
                      << "\n";
            EXPECT_GE(min_a, 0.97);
            EXPECT_GE(sum / double(all.xy.size()), 0.997);
            // With visibility a view whose opaque ground sample lies in front of a depth does not
            // know that depth, so the other view's sample behind it is taken whole: no mismatch
            // loss (measured: min 1).
            if (taking.visibility) {
                EXPECT_GE(min_a, 0.999);
            }
        }
    }
}

// The ground beside the rock and the post (design.md 3.6): a curved ray passing beside an
// occluder reads, at the ground's depth, a column of one rig whose straight ray ended on the
// occluder. Without visibility that rig's weight is lost there (a hole: the ground's alpha drops
// to the other rig's weight); with it the ground is taken whole from the rig that saw it.
// Regular-grid renders as in the first test, so that the only loss is the holes'.
TEST(CompositeCoverage, VisibilityKeepsTheGroundBesideOccluders) {
    const RigSet rs = scale_rig_set(builtin_rigs("castle"), 512, 215);
    RenderOptions ro;
    ro.spp = 4;
    ro.jitter = false;
    const Renders r = render_castle(rs, ro);
    size_t low[2] = {0, 0};  // ground pixels with alpha < 0.999, left eye, per taking
    for (size_t t = 0; t < 2; ++t) {
        const auto mix =
            composite(rs, r, AlphaMode::Mix, kTakings[t].resample, kTakings[t].visibility);
        for (int e = 0; e < 2; ++e) {
            const FlatImage& m = mix[size_t(e)].flat;
            const int am = m.find("A");
            const GroundPixels all =
                ground_pixels(rs.camera, m, r, kBuiltinBlendZa, kBuiltinBlendZb, true);
            ASSERT_GT(all.xy.size(), 1000u);
            double min_a = 1;
            size_t n_low = 0;
            for (auto [x, y] : all.xy) {
                min_a = std::min(min_a, double(m.at(am, x, y)));
                n_low += m.at(am, x, y) < 0.999f;
            }
            std::cout << to_string(eye_at(e)) << ": mix (" << kTakings[t].name << "), "
                      << all.xy.size() << " ground pixels in the blend (beside occluders too), min "
                      << "alpha " << min_a << ", " << n_low << " below 0.999\n";
            if (e == 0) low[t] = n_low;
            // Both options on: the ground stays opaque beside the occluders too (measured: 1).
            if (kTakings[t].visibility) {
                EXPECT_GE(min_a, 0.999) << to_string(eye_at(e));
            }
        }
    }
    // Not vacuous: the paper's taking has holes on this ground.
    // (measured: 198 of 6952 pixels below 0.999, min alpha 0.09; with both options none).
    EXPECT_GT(low[0], 100u);
    EXPECT_LE(10 * low[1], low[0]);
}

}  // namespace
}  // namespace multirig
