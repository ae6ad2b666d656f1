// design.md 7, ground truth: the mean absolute RGBA error of the composite of deep renders against
// the curved-ray ground truth (render_curved: the same cast rays traced against the analytic
// scene), per built-in scene, alpha mode and ray shape; printed (stdout and RecordProperty) and
// bounded. Bounds are the measured figures (384x161, 4 rays per pixel, seed 1) with a margin of
// about 1.5x, so that a regression of the compositor (or of the truth) shows; docs/quality.md
// gives the figures and where the residual comes from. `mix` runs with design.md 3.6's defaults
// (resample linear, visibility true), `paper` as the paper's method whole (nearest, no
// visibility).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>

#include "multirig/pipeline/compositor.h"
#include "multirig/render/builtin_scenes.h"
#include "multirig/render/curved_truth.h"
#include "multirig/render/deep_renderer.h"

namespace multirig {
namespace {

constexpr int kW = 384, kH = 161, kSpp = 4;

struct Case {
    const char* scene;
    AlphaMode alpha;
    RayShape shape;
    double bound;  // mean |d| over RGBA, both eyes
};

// What is rendered and composited: a scene, its rigs (at kW x kH), the sub-pixel rays.
struct Shot {
    Scene scene;
    RigSet rigs;
    int spp = kSpp;
    bool jitter = true;
    bool identical_rigs = false;  // rig 1 := rig 0 (camera and renders): the composite is rig 0's
};

// The built-in scene with its rigs clipped by the scene's own shot (what `multirig render`
// renders, design.md 2), or without clipping planes (the renders before issue 29).
Shot builtin_shot(const char* name, bool clip = true) {
    return {builtin_scene(name),
            scale_rig_set(clip ? builtin_clipped_rigs(name) : builtin_rigs(name), kW, kH)};
}

// Holes (truth A > 0.99, composite A < 0.9, left eye), classified two ways by depth: in front of
// the blend (z < za), inside it [za, zb) (what visibility fixes: a view that could not see z is
// reweighted away, design.md 3.6) and behind it (z >= zb: hidden from the far rig by its own
// occluders, so no render holds it).
// - by_first: z = the truth's Z, its first visible surface (the classification of the issue);
// - by_end: z = the farthest depth at which the truth's cast rays end (on an opaque surface or
//   the last piece of their path), over a 4x4 grid of rays in the pixel: the surface the hole
//   misses. A pixel at the trunk's edge has its first surface on the trunk (z 12, "in front") but
//   misses the ground beside it; a pixel of fog (which starts at z 16) misses what is behind it.
struct HoleCount {
    uint64_t in_front = 0, inside = 0, behind = 0;
    uint64_t total() const { return in_front + inside + behind; }
    void add(double z, const BlendSettings& b) {
        (z < b.start ? in_front : z < b.end ? inside : behind) += 1;
    }
};
struct Holes {
    HoleCount by_first, by_end;
    // By ray end behind zb with composite A < 0.5: the black patches, where the composite lacks
    // the surface behind the blend altogether (not an edge pixel's partial coverage).
    uint64_t dark_behind = 0;
    std::vector<std::pair<int, int>> at;  // every hole's (x, y), row by row
    uint64_t total() const { return by_first.total(); }
};

struct Measured {
    double mean_abs_rgba[2] = {0, 0};  // per eye
    Holes holes;                       // left eye
    Holes right_holes;                 // right eye
    double mean() const { return 0.5 * (mean_abs_rgba[0] + mean_abs_rgba[1]); }
};

// The deep renders of a shot (rig k, eye e): they do not depend on the blend settings, so one set
// serves every option combination.
struct Renders {
    std::vector<std::array<DeepRows, 2>> rows{2};
    std::vector<std::array<const DeepRows*, 2>> inputs{2};
    RigSet rigs;
};

Renders render_shot(const Shot& su) {
    Renders r;
    r.rigs = su.rigs;
    if (su.identical_rigs) {
        r.rigs.rigs[1] = r.rigs.rigs[0];
        r.rigs.rigs[1].name = r.rigs.rigs[0].name + "_copy";
        r.rigs.clips.clear();  // the same renders: rig 0's whole scene
    }
    RenderOptions ro;
    ro.spp = su.spp;
    ro.seed = 1;
    ro.jitter = su.jitter;
    for (int k = 0; k < 2; ++k)
        for (int e = 0; e < 2; ++e) {
            // Identical rigs: the same renders (rig 0's jitter) for both.
            const Rig& rig = r.rigs.rigs[su.identical_rigs ? 0 : size_t(k)];
            ro.clip = r.rigs.clip(size_t(k));
            r.rows[size_t(k)][size_t(e)] =
                render_deep(su.scene, r.rigs.camera, rig, eye_at(e), {0, 0, kW, kH}, ro);
            r.inputs[size_t(k)][size_t(e)] = &r.rows[size_t(k)][size_t(e)];
        }
    return r;
}

// The truth of both eyes: it depends on the blend's curve only (no weights, no resampling), so
// one pair serves every alpha mode and option of a shape.
std::array<FlatImage, 2> render_truth(const Shot& su, const Renders& r, const BlendSettings& b) {
    CurvedRenderOptions co;
    co.spp = su.spp;
    co.seed = 1;
    co.jitter = su.jitter;
    std::array<FlatImage, 2> t;
    for (int e = 0; e < 2; ++e)
        t[size_t(e)] =
            render_curved(su.scene, r.rigs.camera, r.rigs.rigs, {b}, eye_at(e), {0, 0, kW, kH}, co);
    return t;
}

std::string holes_text(const Holes& h) {
    char text[256];
    std::snprintf(text, sizeof text,
                  "holes (truth A > 0.99, composite A < 0.9) %llu px: by first surface %llu in "
                  "front of za / %llu inside / %llu behind zb, by ray end %llu / %llu / %llu",
                  (unsigned long long)h.total(), (unsigned long long)h.by_first.in_front,
                  (unsigned long long)h.by_first.inside, (unsigned long long)h.by_first.behind,
                  (unsigned long long)h.by_end.in_front, (unsigned long long)h.by_end.inside,
                  (unsigned long long)h.by_end.behind);
    return text;
}

double farthest_ray_end(const Shot& su, const RigSet& rs, const BlendGeometry& g, int points, int x,
                        int y, Eye eye) {
    double z_end = 0;
    for (int k = 0; k < 16; ++k) {
        const auto samples = trace_cast_ray(su.scene, rs.camera, rs.rigs, {g}, eye,
                                            x + (k % 4 + 0.5) / 4, y + (k / 4 + 0.5) / 4, points);
        if (!samples.empty()) z_end = std::max(z_end, samples.back().zback);
    }
    return z_end;
}

Holes count_holes(const Shot& su, const RigSet& rs, const BlendGeometry& g, const FlatImage& truth,
                  const FlatImage& comp, const BlendSettings& b, Eye eye) {
    Holes h;
    const int points = auto_points_per_blend({g}, 0.01);
    const int ta = truth.find("A"), tz = truth.find("Z"), ca = comp.find("A");
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            if (!(truth.at(ta, x, y) > 0.99f && comp.at(ca, x, y) < 0.9f)) continue;
            h.by_first.add(truth.at(tz, x, y), b);
            const double end = farthest_ray_end(su, rs, g, points, x, y, eye);
            h.by_end.add(end, b);
            if (end >= b.end && comp.at(ca, x, y) < 0.5f) ++h.dark_behind;
            h.at.push_back({x, y});
        }
    return h;
}

// Composites (auto engine) and compares with the truth; prints one line per eye.
Measured measure(const Shot& su, const Renders& r, const std::array<FlatImage, 2>& truths,
                 const BlendSettings& b, const std::string& label, bool print = true) {
    Compositor comp(r.rigs.camera, r.rigs.rigs, {b}, {});
    std::array<Compositor::EyeRows, 2> out;
    CompositeStats stats;
    comp.composite_rows(r.inputs, 0, kH, out, stats);
    Measured m;
    for (int e = 0; e < 2; ++e) {
        const FlatImage& truth = truths[size_t(e)];
        const FlatImage& comp_img = out[size_t(e)].flat;
        const ImageError err = compare_rgba(truth, comp_img);
        m.mean_abs_rgba[e] = err.mean_abs_rgba;
        (e == 0 ? m.holes : m.right_holes) =
            count_holes(su, r.rigs, comp.geometry(0), truth, comp_img, b, eye_at(e));
        if (!print) continue;
        // Where the error is: pixels whose first visible surface (truth Z) is in the blend.
        double in_blend = 0;
        uint64_t n_in = 0;
        for (int y = 0; y < kH; ++y)
            for (int x = 0; x < kW; ++x) {
                const double z = truth.at(truth.find("Z"), x, y);
                if (!(z >= b.start && z < b.end)) continue;
                ++n_in;
                for (const char* ch : {"R", "G", "B", "A"})
                    in_blend += std::abs(double(truth.at(truth.find(ch), x, y)) -
                                         double(comp_img.at(comp_img.find(ch), x, y)));
            }
        const std::string name = label + "_" + to_string(eye_at(e));
        std::printf(
            "%-28s mean |d| RGBA %.5f  alpha %.5f  max %.3f  pixels > 0.1: %.2f%%  share of the "
            "error at pixels whose first surface is in the blend (%.0f%% of the pixels): "
            "%.0f%%%s\n",
            name.c_str(), err.mean_abs_rgba, err.mean_abs_alpha, err.max_abs_rgba,
            100 * err.fraction_over_0_1, 100.0 * double(n_in) / double(err.pixels),
            100.0 * in_blend / (4.0 * err.mean_abs_rgba * double(err.pixels)),
            e == 0 ? ("; " + holes_text(m.holes)).c_str() : "");
    }
    return m;
}

Measured measure(const Shot& su, const BlendSettings& b, const std::string& label) {
    const Renders r = render_shot(su);
    return measure(su, r, render_truth(su, r, b), b, label);
}

BlendSettings shot_blend(RayShape shape = RayShape::Bezier, AlphaMode alpha = AlphaMode::Mix) {
    BlendSettings b;
    b.start = kBuiltinBlendZa;
    b.end = kBuiltinBlendZb;
    b.alpha = alpha;
    b.shape = shape;
    return b;
}

// design.md 3.6's defaults against the paper's taking (nearest, visibility off).
BlendSettings with_options(BlendSettings b, Resample resample, bool visibility) {
    b.resample = resample;
    b.visibility = visibility;
    return b;
}

double measure(const Case& c) {
    BlendSettings b = shot_blend(c.shape, c.alpha);
    // Paper is measured as the paper's method whole: nearest taps, no visibility (with visibility
    // its ground coverage recovers on jittered renders, see docs/quality.md).
    if (c.alpha == AlphaMode::Paper) b = with_options(b, Resample::Nearest, false);
    return measure(builtin_shot(c.scene), b,
                   std::string(c.scene) + "_" + to_string(c.shape) + "_" + to_string(c.alpha))
        .mean();
}

TEST(GroundTruth, CompositeErrorAgainstCurvedRays) {
    const Case cases[] = {
        // Measured (both eyes' mean) on clipped renders (design.md 2, the default since issue
        // 29): 0.00127, 0.00772, 0.00122, 0.00187, 0.02667, 0.00066, 0.01416 (the castle and fog
        // mix bounds tightened from 0.0035 and 0.0015 to hold that gain); on unclipped ones
        // (before): 0.0023, 0.0089, 0.0023, 0.0019, 0.0267, 0.0009, 0.0151.
        // Mix with nearest taps and no visibility (before design.md 3.6): 0.0027, 0.0027,
        // 0.0018, 0.0019; the castle and fog bounds were 0.0045 and 0.003 then, tightened to
        // 1.5x of the defaults' figures, since visibility fills the holes inside the blend that
        // carried much of that error (docs/quality.md). Lines (no holes) keeps its bound: linear
        // taps against a truth of 4 rays per pixel are no better there. (Fog before volume
        // pieces were weighted over their opacity: 0.0192, 0.0243.)
        {"castle", AlphaMode::Mix, RayShape::Bezier, 0.002},
        {"castle", AlphaMode::Paper, RayShape::Bezier, 0.0135},
        {"castle", AlphaMode::Mix, RayShape::Linear, 0.002},
        {"lines", AlphaMode::Mix, RayShape::Bezier, 0.003},
        {"lines", AlphaMode::Paper, RayShape::Bezier, 0.04},
        {"fog", AlphaMode::Mix, RayShape::Bezier, 0.001},
        {"fog", AlphaMode::Paper, RayShape::Bezier, 0.023},
    };
    std::map<std::string, double> means;
    for (const Case& c : cases) {
        const double m = measure(c);
        std::string key =
            std::string(c.scene) + "_" + to_string(c.shape) + "_" + to_string(c.alpha);
        means[key] = m;
        RecordProperty(key, std::to_string(m));
        EXPECT_LE(m, c.bound) << key;
        // Not vacuous: the composite differs from the truth somewhere (a zero would mean the
        // comparison compares an image with itself).
        EXPECT_GT(m, 1e-4) << key;
    }
    // The project's claim: mix is closer to the truth than the paper's alpha (design.md 3.3).
    EXPECT_LT(means["castle_bezier_mix"], 0.5 * means["castle_bezier_paper"]);
    EXPECT_LT(means["lines_bezier_mix"], 0.5 * means["lines_bezier_paper"]);
    EXPECT_LT(means["fog_bezier_mix"], 0.5 * means["fog_bezier_paper"]);
    for (const Case& c : cases) {
        std::string key =
            std::string(c.scene) + "_" + to_string(c.shape) + "_" + to_string(c.alpha);
        std::printf("%-22s %.5f\n", key.c_str(), means[key]);
    }
}

// Holes per cause (design.md 3.6, 7): with the defaults (linear, visibility) against the paper's
// taking (nearest, no visibility), from the same renders and truth. Visibility takes a surface
// one rig could not see whole from the other, so the holes inside the blend must fall by >= 90%
// on castle (the issue's target); the holes behind zb are unknowable (no render holds what the
// far rig's own occluders hide) and are only counted. Bounds on the remaining holes: the
// measured figures with a margin (docs/quality.md).
TEST(GroundTruth, HolesPerCause) {
    std::map<std::string, std::array<Holes, 2>> holes;  // [0] nearest/false, [1] defaults
    std::map<std::string, std::array<double, 2>> error;
    for (const char* scene : {"castle", "lines", "fog"}) {
        // Unclipped renders, as measured for design.md 3.6: visibility's work alone (the holes
        // behind zb are then the far rig's own occluders'; see
        // ClippedRendersHaveNoHolesBehindTheBlend).
        const Shot su = builtin_shot(scene, false);
        const Renders r = render_shot(su);
        const BlendSettings b = shot_blend();
        const auto truth = render_truth(su, r, b);
        const BlendSettings before = with_options(b, Resample::Nearest, false);
        const Measured m[2] = {
            measure(su, r, truth, before, std::string(scene) + "_nearest_novisibility"),
            measure(su, r, truth, b, std::string(scene) + "_linear_visibility")};
        for (int k = 0; k < 2; ++k) {
            holes[scene][size_t(k)] = m[k].holes;
            error[scene][size_t(k)] = m[k].mean();
        }
        for (int k = 0; k < 2; ++k) {
            const Holes& h = holes[scene][size_t(k)];
            std::printf("%-7s %-26s %s\n", scene,
                        k == 0 ? "nearest, visibility false" : "linear, visibility true",
                        holes_text(h).c_str());
            const std::string key = std::string(scene) + (k == 0 ? "_before" : "_after");
            RecordProperty(key + "_inside_by_first", std::to_string(h.by_first.inside));
            RecordProperty(key + "_inside_by_end", std::to_string(h.by_end.inside));
        }
    }
    const Holes &castle_before = holes["castle"][0], &castle_after = holes["castle"][1];
    // Not vacuous: the paper's taking has the holes the issue measured (403 on castle).
    EXPECT_GT(castle_before.by_first.inside, 100u);
    EXPECT_GT(castle_before.by_end.inside, 100u);
    EXPECT_LE(10 * castle_after.by_first.inside, castle_before.by_first.inside);
    EXPECT_LE(10 * castle_after.by_end.inside, castle_before.by_end.inside);
    // lines has no occluder: no hole with either taking.
    EXPECT_EQ(holes["lines"][0].total(), 0u);
    EXPECT_EQ(holes["lines"][1].total(), 0u);
    // Visibility never adds holes inside the blend. What is left of the holes is behind zb
    // (unknowable) and the few by_end counts in front of za (measured castle 7 in front, 1 inside,
    // 275 behind; fog 0, 0, 278).
    for (const char* scene : {"castle", "fog"}) {
        EXPECT_LE(holes[scene][1].by_end.inside, holes[scene][0].by_end.inside) << scene;
        EXPECT_LE(holes[scene][1].by_end.inside, 5u) << scene;
        EXPECT_LE(holes[scene][1].total(), holes[scene][0].total()) << scene;
        // Visibility lowers the error where there are holes (measured castle 0.0027 -> 0.0023,
        // fog 0.0019 -> 0.0009).
        EXPECT_LT(error[scene][1], 0.9 * error[scene][0]) << scene;
    }
}

// Clipping planes (design.md 2, issue 29): the far rig clipped at za holds what the near rig's
// objects hid from it, so the curved rays that pass beside them find it behind zb. With the
// defaults, per eye, unclipped against clipped renders of each built-in scene:
// - holes by ray end behind zb (the issue's count): castle 275 / 96 -> 27 / 17 (left / right),
//   fog 278 / 50 -> 17 / 16; every hole left was a hole before (by place), none is new. Those
//   left are edge pixels with partial coverage (A 0.65-0.86: the truth's sub-pixel rays are rig
//   0's, the renders behind zb bg's; the tent filter at the post's edge) and, on castle, 5 a eye
//   behind the rock, which lies inside bg's volume and hides the ground from its camera (what no
//   clipping can give: design.md 3.6, unknowable);
// - black holes behind zb (composite A < 0.5): castle 135 / 76 -> 5 / 5 (fog's holes lie under
//   the fog, A >= 0.5, so none is black either way);
// - the mean |d| RGBA against the truth (both eyes) falls on castle and fog (0.00231 -> 0.00127,
//   0.00092 -> 0.00066) and stays on lines and smoke (no occluder in front of za hides anything
//   there from bg: 0.00187, 0.00089 both ways).
// Bounds: the measured figures with a margin.
TEST(GroundTruth, ClippedRendersHaveNoHolesBehindTheBlend) {
    std::printf("| scene | renders | mean abs RGBA | holes behind zb (by ray end) left / right | "
                "black (A < 0.5) behind zb left / right | holes left / right |\n"
                "|---|---|---|---|---|---|\n");
    struct Bound {
        const char* scene;
        uint64_t behind_left, behind_right;  // clipped, holes by ray end behind zb
    };
    for (const Bound& bound :
         {Bound{"castle", 35, 25}, Bound{"lines", 0, 0}, Bound{"fog", 25, 25},
          Bound{"smoke", 100, 180}}) {
        const char* scene = bound.scene;
        Measured m[2];  // [0] unclipped, [1] clipped
        for (int clip = 0; clip < 2; ++clip) {
            const Shot su = builtin_shot(scene, clip == 1);
            const Renders r = render_shot(su);
            const BlendSettings b = shot_blend();
            m[clip] = measure(su, r, render_truth(su, r, b), b,
                              std::string(scene) + (clip ? "_clipped" : "_unclipped"), false);
            std::printf("| %s | %s | %.5f | %llu / %llu | %llu / %llu | %llu / %llu |\n", scene,
                        clip ? "clipped" : "unclipped", m[clip].mean(),
                        (unsigned long long)m[clip].holes.by_end.behind,
                        (unsigned long long)m[clip].right_holes.by_end.behind,
                        (unsigned long long)m[clip].holes.dark_behind,
                        (unsigned long long)m[clip].right_holes.dark_behind,
                        (unsigned long long)m[clip].holes.total(),
                        (unsigned long long)m[clip].right_holes.total());
            RecordProperty(std::string(scene) + (clip ? "_clipped" : "_unclipped"),
                           std::to_string(m[clip].mean()));
        }
        const std::string name = scene;
        if (name == "castle" || name == "fog") {
            // Not vacuous: the unclipped renders have the holes the issue measured.
            EXPECT_GT(m[0].holes.by_end.behind, 200u) << scene;
            EXPECT_LT(m[1].mean(), 0.8 * m[0].mean()) << scene;
        }
        if (name == "castle") {
            EXPECT_GT(m[0].holes.dark_behind, 90u);
        }
        EXPECT_LE(m[1].holes.by_end.behind, bound.behind_left) << scene;
        EXPECT_LE(m[1].right_holes.by_end.behind, bound.behind_right) << scene;
        EXPECT_LE(m[1].holes.dark_behind, 5u) << scene;
        EXPECT_LE(m[1].right_holes.dark_behind, 5u) << scene;
        // Clipping adds no hole: each one left is a hole of the unclipped renders, by place
        // (smoke: 3 new left, 1 right, at the edges of the bubble's shell behind zb).
        const uint64_t allowed_new = name == "smoke" ? 5 : 0;
        for (int e = 0; e < 2; ++e) {
            const Holes& before = e ? m[0].right_holes : m[0].holes;
            const Holes& after = e ? m[1].right_holes : m[1].holes;
            uint64_t fresh = 0;
            for (const auto& p : after.at)
                fresh += !std::binary_search(before.at.begin(), before.at.end(), p,
                                             [](const auto& a, const auto& b) {
                                                 return a.second != b.second ? a.second < b.second
                                                                             : a.first < b.first;
                                             });
            EXPECT_LE(fresh, allowed_new) << scene << " " << to_string(eye_at(e));
        }
        EXPECT_LE(m[1].mean(), m[0].mean() * 1.02) << scene;
    }
}

// The same bg columns, the same pixels: with the far rig clipped at za (near rig unclipped), every
// ray whose bg columns (the columns its blend curve can read, s + delta_bg(z) over [za, zb) with
// both taps, and its own column behind zb) hold the same samples in both renders composites to
// the same pixel, bit for bit, as with the unclipped renders; clipping changes the composite only
// through the samples it removes (or the cut faces it adds). Not vacuous: most rays are such
// rays and take blend samples, and the composite differs elsewhere (the holes it fills).
TEST(GroundTruth, FarRigClippedAtZaKeepsEveryPixelItDoesNotTouch) {
    const Shot su = builtin_shot("castle", false);
    Renders a = render_shot(su);
    Renders c = render_shot(su);
    const BlendSettings b = shot_blend();
    RenderOptions ro;
    ro.spp = su.spp;
    ro.seed = 1;
    ro.clip.near = b.start;
    for (int e = 0; e < 2; ++e)
        c.rows[1][size_t(e)] =
            render_deep(su.scene, c.rigs.camera, c.rigs.rigs[1], eye_at(e), {0, 0, kW, kH}, ro);
    Compositor comp(a.rigs.camera, a.rigs.rigs, {b}, {});
    std::array<Compositor::EyeRows, 2> out[2];
    CompositeStats stats[2];
    comp.composite_rows(a.inputs, 0, kH, out[0], stats[0]);
    comp.composite_rows(c.inputs, 0, kH, out[1], stats[1]);
    const auto same_pixel = [](const DeepRows& p, const DeepRows& q, int x, int y) {
        if (p.sample_count(x, y) != q.sample_count(x, y)) return false;
        const uint64_t fp = p.first_sample(x, y), fq = q.first_sample(x, y);
        for (size_t ch = 0; ch < p.channels.size(); ++ch)
            for (uint64_t k = 0; k < p.sample_count(x, y); ++k)
                if (p.channels[ch].values[fp + k] != q.channels[ch].values[fq + k]) return false;
        return true;
    };
    uint64_t kept = 0, kept_in_blend = 0, changed = 0;
    for (int e = 0; e < 2; ++e) {
        const Eye eye = eye_at(e);
        double dmin = 0, dmax = 0;
        for (int k = 0; k <= 256; ++k) {
            const double d = comp.geometry(0).delta(1, eye, b.start + (b.end - b.start) * k / 256);
            dmin = std::min(dmin, d);
            dmax = std::max(dmax, d);
        }
        const DeepRows &bg_a = *a.inputs[1][size_t(e)], &bg_c = *c.inputs[1][size_t(e)];
        const FlatImage &fa = out[0][size_t(e)].flat, &fc = out[1][size_t(e)].flat;
        for (int y = 0; y < kH; ++y)
            for (int i = 0; i < kW; ++i) {
                bool untouched = true;
                const int c0 = std::max(0, i + int(std::floor(dmin)) - 1);
                const int c1 = std::min(kW - 1, i + int(std::ceil(dmax)) + 1);
                for (int col = c0; col <= c1 && untouched; ++col)
                    untouched = same_pixel(bg_a, bg_c, col, y);
                bool same = true;
                for (size_t ch = 0; ch < fa.channels.size(); ++ch)
                    same = same && fa.at(int(ch), i, y) == fc.at(int(ch), i, y);
                if (untouched) {
                    EXPECT_TRUE(same) << to_string(eye) << " " << i << "," << y;
                    ++kept;
                    const float z = fa.at(fa.find("Z"), i, y);
                    kept_in_blend += z >= b.start && z < b.end;
                } else if (!same) {
                    ++changed;
                }
            }
    }
    std::printf("rays with untouched bg columns: %llu of %d, changed elsewhere: %llu\n",
                (unsigned long long)kept, 2 * kW * kH, (unsigned long long)changed);
    std::printf("of which first visible in the blend: %llu\n", (unsigned long long)kept_in_blend);
    EXPECT_GT(kept, uint64_t(kW * kH));  // over half of both eyes' rays
    EXPECT_GT(kept_in_blend, 5000u);     // many of them take blend samples
    EXPECT_GT(changed, 100u);
    // The compositor's count of rays lost to an unclipped far rig (design.md 2): there on the
    // unclipped renders, none on the clipped ones (no sample in front of za to hide anything).
    ASSERT_EQ(stats[0].rays_lost_behind_blend.size(), 1u);
    ASSERT_EQ(stats[1].rays_lost_behind_blend.size(), 1u);
    EXPECT_GT(stats[0].rays_lost_behind_blend[0], 100u);
    EXPECT_EQ(stats[1].rays_lost_behind_blend[0], 0u);
}

// The error table of docs/quality.md ("Resample and visibility"): mean |d| RGBA (both eyes)
// against the curved-ray truth per scene x spp (8: the demo's; 1: an aliased truth) x shape x
// alpha x resample x visibility, at 384x161. About 96 composites and 12 truths: a measurement,
// not a check, so it does not run with the suite. Run it with
//   build/tests/ground_truth_test --gtest_also_run_disabled_tests
//     --gtest_filter=GroundTruth.DISABLED_ErrorTable
TEST(GroundTruth, DISABLED_ErrorTable) {
    std::printf(
        "| scene | spp | shape | alpha | nearest, vis. false (before) | nearest, vis. true | "
        "linear, vis. false | linear, vis. true (after) | holes in blend (by ray end) before / "
        "after |\n"
        "|---|---|---|---|---|---|---|---|---|\n");
    for (const char* scene : {"castle", "lines", "fog"})
        for (int spp : {8, 1}) {
            Shot su = builtin_shot(scene);
            su.spp = spp;
            const Renders r = render_shot(su);
            for (RayShape shape : {RayShape::Bezier, RayShape::Linear}) {
                const auto truth = render_truth(su, r, shot_blend(shape));
                for (AlphaMode alpha : {AlphaMode::Mix, AlphaMode::Paper}) {
                    std::printf("| %s | %d | %s | %s |", scene, spp, to_string(shape),
                                to_string(alpha));
                    Holes first, last;
                    for (Resample rs : {Resample::Nearest, Resample::Linear})
                        for (bool vis : {false, true}) {
                            const Measured m = measure(
                                su, r, truth, with_options(shot_blend(shape, alpha), rs, vis),
                                "", false);
                            std::printf(" %.5f |", m.mean());
                            (rs == Resample::Nearest && !vis ? first : last) = m.holes;
                        }
                    std::printf(" %llu / %llu |\n", (unsigned long long)first.by_end.inside,
                                (unsigned long long)last.by_end.inside);
                    std::fflush(stdout);
                }
            }
        }
}

// Where fog's error comes from (docs/quality.md, item 6), one cause at a time, bezier / mix:
// - identical rigs (rig 1 := rig 0, the same renders): the renders' merged sub-pixel volume
//   extents flatten to the truth (the composite is rig 0's flatten): measured 3e-5, from
//   surfaces that intersect inside a pixel (the renderer orders them by mean depth);
// - one ray per pixel at its centre (no sub-pixel merging at all), fog alone (the fog box without
//   any surface), an infinite fog slab (no box edges either): what is left is the compositor's.
//   Before volume pieces were weighted over their opacity these were 0.0193, 0.0256, 0.0582:
//   the whole fog error, and none of it from the renderer; then 0.0017, 0.0003, 0.0007 with
//   nearest taps and no visibility, and with design.md 3.6's defaults 0.0007, 0.0003, 0.0006,
//   the slab's all in the 4 columns at each frame edge (the frame-edge rule is decided per piece);
// - fog alone with 4 jittered rays: + 0.0001 over one ray (merged extents at the box's edges);
// - the fog scene without its fog: 0.0026 (0.0032 before 3.6), the surfaces' error (holes behind
//   zb, jitter; docs/quality.md 2-5), which the fog in front partly hides.
// Bounds about 1.5-2x the measured figures.
TEST(GroundTruth, FogErrorByCause) {
    const BlendSettings b = shot_blend();
    const Shot fog = builtin_shot("fog", false);  // unclipped, as measured
    auto only = [&](bool volumes, bool slab) {
        Shot su = fog;
        std::vector<SceneObject> kept;
        for (SceneObject o : su.scene.objects) {
            if (o.is_volume() != volumes) continue;
            if (slab) {
                o.min = Imath::V3d(-INFINITY, -INFINITY, o.min.z);
                o.max = Imath::V3d(INFINITY, INFINITY, o.max.z);
            }
            kept.push_back(o);
        }
        su.scene.objects = kept;
        return su;
    };
    auto centre_ray = [](Shot su) {
        su.spp = 1;
        su.jitter = false;
        return su;
    };
    Shot identical = fog;
    identical.identical_rigs = true;
    EXPECT_LT(measure(identical, b, "fog_identical_rigs").mean(), 1e-4);
    EXPECT_LT(measure(centre_ray(fog), b, "fog_centre_ray").mean(), 0.0015);
    EXPECT_LT(measure(centre_ray(only(true, false)), b, "fog_alone_centre_ray").mean(), 0.0006);
    EXPECT_LT(measure(only(true, false), b, "fog_alone_4_rays").mean(), 0.0008);
    EXPECT_LT(measure(centre_ray(only(true, true)), b, "fog_slab_centre_ray").mean(), 0.0012);
    EXPECT_LT(measure(only(false, false), b, "fog_without_fog").mean(), 0.005);
}

}  // namespace
}  // namespace multirig
