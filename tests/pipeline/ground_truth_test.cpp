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

double measure(const Case& c, std::map<std::string, double>& figures) {
    const RigSet rs = scale_rig_set(builtin_rigs(c.scene), kW, kH);
    const Scene scene = builtin_scene(c.scene);
    const Bounds frame{0, 0, kW, kH};
    RenderOptions ro;
    ro.spp = kSpp;
    ro.seed = 1;
    std::vector<std::array<DeepRows, 2>> rows(2);
    std::vector<std::array<const DeepRows*, 2>> inputs(2);
    for (int k = 0; k < 2; ++k)
        for (int e = 0; e < 2; ++e) {
            rows[size_t(k)][size_t(e)] =
                render_deep(scene, rs.camera, rs.rigs[size_t(k)], eye_at(e), frame, ro);
            inputs[size_t(k)][size_t(e)] = &rows[size_t(k)][size_t(e)];
        }
    BlendSettings b;
    b.start = kBuiltinBlendZa;
    b.end = kBuiltinBlendZb;
    b.alpha = c.alpha;
    b.shape = c.shape;
    Compositor comp(rs.camera, rs.rigs, {b}, {});
    std::array<Compositor::EyeRows, 2> out;
    CompositeStats stats;
    comp.composite_rows(inputs, 0, kH, out, stats);
    CurvedRenderOptions co;
    co.spp = kSpp;
    co.seed = 1;
    double sum = 0;
    for (int e = 0; e < 2; ++e) {
        const FlatImage truth = render_curved(scene, rs.camera, rs.rigs, {b}, eye_at(e), frame, co);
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
        char name[128];
        std::snprintf(name, sizeof name, "%s_%s_%s_%s", c.scene, to_string(c.shape),
                      to_string(c.alpha), to_string(eye_at(e)));
        std::printf(
            "%-28s mean |d| RGBA %.5f  alpha %.5f  max %.3f  pixels > 0.1: %.2f%%  share of the "
            "error at pixels whose first surface is in the blend (%.0f%% of the pixels): %.0f%%; holes "
            "(truth A > 0.99, composite A < 0.9): %llu px\n",
            name, err.mean_abs_rgba, err.mean_abs_alpha, err.max_abs_rgba,
            100 * err.fraction_over_0_1, 100.0 * double(n_in) / double(err.pixels),
            100.0 * in_blend / (4.0 * err.mean_abs_rgba * double(err.pixels)),
            (unsigned long long)holes);
        figures[name] = err.mean_abs_rgba;
        sum += err.mean_abs_rgba;
    }
    return sum / 2;
}

TEST(GroundTruth, CompositeErrorAgainstCurvedRays) {
    const Case cases[] = {
        // Measured (both eyes' mean): 0.0027, 0.0089, 0.0027, 0.0018, 0.0267, 0.0192, 0.0243.
        {"castle", AlphaMode::Mix, RayShape::Bezier, 0.0045},
        {"castle", AlphaMode::Paper, RayShape::Bezier, 0.0135},
        {"castle", AlphaMode::Mix, RayShape::Linear, 0.0045},
        {"lines", AlphaMode::Mix, RayShape::Bezier, 0.003},
        {"lines", AlphaMode::Paper, RayShape::Bezier, 0.04},
        {"fog", AlphaMode::Mix, RayShape::Bezier, 0.029},
        {"fog", AlphaMode::Paper, RayShape::Bezier, 0.036},
    };
    std::map<std::string, double> figures, means;
    for (const Case& c : cases) {
        const double m = measure(c, figures);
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
    EXPECT_LT(means["fog_bezier_mix"], means["fog_bezier_paper"]);
    for (const Case& c : cases) {
        std::string key = std::string(c.scene) + "_" + to_string(c.shape) + "_" + to_string(c.alpha);
        std::printf("%-22s %.5f\n", key.c_str(), means[key]);
    }
}

}  // namespace
}  // namespace multirig
