// DESIGN.md 7, ground truth: the mean absolute RGBA error of the composite of deep renders against
// the curved-ray ground truth (render_curved: the same cast rays traced against the analytic
// scene), per built-in scene, alpha mode and ray shape; printed (stdout and RecordProperty) and
// bounded. Bounds are the measured figures (384x161, 4 rays per pixel, seed 1) with a margin of
// about 1.5x, so that a regression of the compositor (or of the truth) shows; docs/quality.md
// gives the figures and where the residual comes from.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>

#include "multirig/render/builtin_scenes.h"
#include "multirig/pipeline/compositor.h"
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

Shot builtin_shot(const char* name) {
    return {builtin_scene(name), scale_rig_set(builtin_rigs(name), kW, kH)};
}

struct Measured {
    double mean_abs_rgba[2] = {0, 0};  // per eye
    double mean() const { return 0.5 * (mean_abs_rgba[0] + mean_abs_rgba[1]); }
};

// Renders, composites (auto engine) and compares with render_curved; prints one line per eye.
Measured measure(const Shot& su, const BlendSettings& b, const std::string& label) {
    RigSet rs = su.rigs;
    if (su.identical_rigs) {
        rs.rigs[1] = rs.rigs[0];
        rs.rigs[1].name = rs.rigs[0].name + "_copy";
    }
    const Bounds frame{0, 0, kW, kH};
    RenderOptions ro;
    ro.spp = su.spp;
    ro.seed = 1;
    ro.jitter = su.jitter;
    std::vector<std::array<DeepRows, 2>> rows(2);
    std::vector<std::array<const DeepRows*, 2>> inputs(2);
    for (int k = 0; k < 2; ++k)
        for (int e = 0; e < 2; ++e) {
            // Identical rigs: the same renders (rig 0's jitter) for both.
            const Rig& rig = rs.rigs[su.identical_rigs ? 0 : size_t(k)];
            rows[size_t(k)][size_t(e)] = render_deep(su.scene, rs.camera, rig, eye_at(e), frame, ro);
            inputs[size_t(k)][size_t(e)] = &rows[size_t(k)][size_t(e)];
        }
    Compositor comp(rs.camera, rs.rigs, {b}, {});
    std::array<Compositor::EyeRows, 2> out;
    CompositeStats stats;
    comp.composite_rows(inputs, 0, kH, out, stats);
    CurvedRenderOptions co;
    co.spp = su.spp;
    co.seed = 1;
    co.jitter = su.jitter;
    Measured m;
    for (int e = 0; e < 2; ++e) {
        const FlatImage truth =
            render_curved(su.scene, rs.camera, rs.rigs, {b}, eye_at(e), frame, co);
        const FlatImage& comp_img = out[size_t(e)].flat;
        const ImageError err = compare_rgba(truth, comp_img);
        // Where the error is: pixels whose first visible surface (truth Z) is in the blend.
        double in_blend = 0;
        uint64_t n_in = 0, holes = 0;
        for (int y = 0; y < kH; ++y)
            for (int x = 0; x < kW; ++x)
                holes += truth.at(truth.find("A"), x, y) > 0.99f &&
                         comp_img.at(comp_img.find("A"), x, y) < 0.9f;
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
            "error at pixels whose first surface is in the blend (%.0f%% of the pixels): %.0f%%; holes "
            "(truth A > 0.99, composite A < 0.9): %llu px\n",
            name.c_str(), err.mean_abs_rgba, err.mean_abs_alpha, err.max_abs_rgba,
            100 * err.fraction_over_0_1, 100.0 * double(n_in) / double(err.pixels),
            100.0 * in_blend / (4.0 * err.mean_abs_rgba * double(err.pixels)),
            (unsigned long long)holes);
        m.mean_abs_rgba[e] = err.mean_abs_rgba;
    }
    return m;
}

double measure(const Case& c) {
    BlendSettings b;
    b.start = kBuiltinBlendZa;
    b.end = kBuiltinBlendZb;
    b.alpha = c.alpha;
    b.shape = c.shape;
    // Paper is measured as the paper's method whole: nearest taps, no visibility (with visibility
    // its ground coverage recovers on jittered renders, see docs/quality.md).
    if (c.alpha == AlphaMode::Paper) {
        b.resample = Resample::Nearest;
        b.visibility = false;
    }
    return measure(builtin_shot(c.scene), b,
                   std::string(c.scene) + "_" + to_string(c.shape) + "_" + to_string(c.alpha))
        .mean();
}

TEST(GroundTruth, CompositeErrorAgainstCurvedRays) {
    const Case cases[] = {
        // Measured (both eyes' mean): 0.0027, 0.0089, 0.0027, 0.0018, 0.0267, 0.0019, 0.0151
        // (fog before volume pieces were weighted over their opacity: 0.0192, 0.0243).
        {"castle", AlphaMode::Mix, RayShape::Bezier, 0.0045},
        {"castle", AlphaMode::Paper, RayShape::Bezier, 0.0135},
        {"castle", AlphaMode::Mix, RayShape::Linear, 0.0045},
        {"lines", AlphaMode::Mix, RayShape::Bezier, 0.003},
        {"lines", AlphaMode::Paper, RayShape::Bezier, 0.04},
        {"fog", AlphaMode::Mix, RayShape::Bezier, 0.003},
        {"fog", AlphaMode::Paper, RayShape::Bezier, 0.023},
    };
    std::map<std::string, double> means;
    for (const Case& c : cases) {
        const double m = measure(c);
        std::string key = std::string(c.scene) + "_" + to_string(c.shape) + "_" + to_string(c.alpha);
        means[key] = m;
        RecordProperty(key, std::to_string(m));
        EXPECT_LE(m, c.bound) << key;
        // Not vacuous: the composite differs from the truth somewhere (a zero would mean the
        // comparison compares an image with itself).
        EXPECT_GT(m, 1e-4) << key;
    }
    // The project's claim: mix is closer to the truth than the paper's alpha (DESIGN.md 3.3).
    EXPECT_LT(means["castle_bezier_mix"], 0.5 * means["castle_bezier_paper"]);
    EXPECT_LT(means["lines_bezier_mix"], 0.5 * means["lines_bezier_paper"]);
    EXPECT_LT(means["fog_bezier_mix"], 0.5 * means["fog_bezier_paper"]);
    for (const Case& c : cases) {
        std::string key = std::string(c.scene) + "_" + to_string(c.shape) + "_" + to_string(c.alpha);
        std::printf("%-22s %.5f\n", key.c_str(), means[key]);
    }
}

// Where fog's error comes from (docs/quality.md, item 6), one cause at a time, bezier / mix:
// - identical rigs (rig 1 := rig 0, the same renders): the renders' merged sub-pixel volume
//   extents flatten to the truth (the composite is rig 0's flatten): measured 3e-5, from
//   surfaces that intersect inside a pixel (the renderer orders them by mean depth);
// - one ray per pixel at its centre (no sub-pixel merging at all), fog alone (the fog box without
//   any surface), an infinite fog slab (no box edges either): what is left is the compositor's.
//   Before volume pieces were weighted over their opacity these were 0.0193, 0.0256, 0.0582:
//   the whole fog error, and none of it from the renderer; now 0.0017, 0.0003, 0.0007, the slab's
//   all in the 4 columns at each frame edge (the frame-edge rule is decided per piece);
// - fog alone with 4 jittered rays: + 0.0001 over one ray (merged extents at the box's edges);
// - the fog scene without its fog: 0.0032, the surfaces' error (holes, column quantisation,
//   jitter; docs/quality.md 2-5), which the fog in front partly hides.
// Bounds about 1.5-2x the measured figures.
TEST(GroundTruth, FogErrorByCause) {
    BlendSettings b;
    b.start = kBuiltinBlendZa;
    b.end = kBuiltinBlendZb;
    const Shot fog = builtin_shot("fog");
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
    EXPECT_LT(measure(centre_ray(fog), b, "fog_centre_ray").mean(), 0.003);
    EXPECT_LT(measure(centre_ray(only(true, false)), b, "fog_alone_centre_ray").mean(), 0.0006);
    EXPECT_LT(measure(only(true, false), b, "fog_alone_4_rays").mean(), 0.0008);
    EXPECT_LT(measure(centre_ray(only(true, true)), b, "fog_slab_centre_ray").mean(), 0.0012);
    EXPECT_LT(measure(only(false, false), b, "fog_without_fog").mean(), 0.005);
}

}  // namespace
}  // namespace multirig
