// design.md 7, geometry: a small sphere rendered (deep, by both rigs) at depth z appears in the
// left and right composites at the analytic parallax of the composite: p_1(z) in front of the
// blend, p_c(z) (BlendGeometry::composite_parallax, what `multirig analyze` prints) inside it,
// p_2(z) behind it. The oracle is the closed-form geometry of design.md 3.1; the pipeline under
// test is render_deep -> Compositor (every engine's decisions go through the shared column_of).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <utility>

#include "multirig/blend/blend_geometry.h"
#include "multirig/pipeline/compositor.h"
#include "multirig/render/builtin_scenes.h"
#include "multirig/render/deep_renderer.h"
#include "multirig/render/scene_file.h"
#include "support/image_measures.h"

namespace multirig {
namespace {

// Camera 512x215 (f = 450 px): the sphere (radius 0.15, about 60 px right of the centre, on the
// middle row) is 0.9 to 5.6 px in radius. The renders use an 8x8 grid of rays per pixel (no
// jitter noise: the alpha centroid of such a disc is within ~0.03 px of its centre, see
// curved_truth_test).
//
// In front of and behind the blend the composite is a straight rig's image: parallax within
// 0.25 px of p_1(z), p_2(z) (design.md 7).
//
// Inside the blend, with `resample: linear` (the default, design.md 3.6), ray i reads rig k at the
// continuous column i + delta_k(z) (a two-tap tent between pixel centres), so each rig's image is
// shifted by delta_k(z) itself and the composite's parallax is p_c(z): asserted within 0.1 px at
// every depth (the issue's bound; the tent spreads the disc by at most one pixel symmetrically,
// which moves its centroid by far less).
//
// With `resample: nearest` (design.md 3.2's rule) a point sample of deep pixel c is taken whole
// by the one ray i = c - floor(0.5 + delta_k(z)), so rig k's image is shifted by a whole number of
// columns q_k = floor(0.5 + delta_k(z)) instead of delta_k(z), an error of up to 0.5 px per rig and
// eye, up to 1 px of parallax. The composite's image is the mix w_0 * (rig 0's image shifted by
// -q_0) + w_1 * (rig 1's shifted by -q_1), whose centroid is, per eye,
//   x^e = w_0 (x_0^e - q_0^e) + w_1 (x_1^e - q_1^e),   x_k^e = rig k's projection of the centre.
// The test asserts this quantised model within 0.15 px for nearest (the machinery: weights,
// column_of, mixing; measured within 0.04 px except 0.11 px for linear at z = 24, where 0.5 +
// delta is near an integer and the sphere's samples, spread over its depth, split between two
// shifts) and |p - p_c| <= 1 px (the quantisation bound); it prints |p - p_c| for both
// (docs/quality.md: nearest up to 0.70 px here, linear shape at z = 52).
// Linear with visibility on (the defaults) and off (a sphere on black: every view sees what it
// holds, so visibility must not move it); nearest without visibility (the paper's taking, which
// the quantised model describes).
constexpr std::pair<Resample, bool> kOptions[] = {
    {Resample::Linear, true}, {Resample::Linear, false}, {Resample::Nearest, false}};

TEST(CompositeGeometry, SmallSphereHasTheCompositeParallax) {
    const RigSet rs = scale_rig_set(builtin_rigs("castle"), 512, 215);
    const Camera& cam = rs.camera;
    const int W = cam.width, yc = int(cam.cy);
    const int y0 = yc - 8, y1 = yc + 8;
    RenderOptions ro;
    ro.spp = 64;
    ro.jitter = false;
    double worst[2] = {0, 0};  // [0] linear, [1] nearest
    for (double z :
         {12.0, 21.0, 24.0, 28.0, 33.0, 37.0, 41.0, 45.0, 48.0, 52.0, 56.0, 59.0, 75.0}) {
        char text[256];
        std::snprintf(text, sizeof text,
                      R"({"objects": [{"type": "sphere", "center": [%.9g, 0, %.9g],
                            "radius": 0.15, "color": [0.9, 0.8, 0.7]}]})",
                      60.0 * z / cam.focal_px, z);
        const Scene scene = parse_scene_text(text, "test:");
        std::vector<std::array<DeepRows, 2>> renders(2);
        std::vector<std::array<const DeepRows*, 2>> inputs(2);
        for (int k = 0; k < 2; ++k)
            for (int e = 0; e < 2; ++e) {
                renders[size_t(k)][size_t(e)] =
                    render_deep(scene, cam, rs.rigs[size_t(k)], eye_at(e), {0, y0, W, y1}, ro);
                inputs[size_t(k)][size_t(e)] = &renders[size_t(k)][size_t(e)];
            }
        for (RayShape shape : {RayShape::Bezier, RayShape::Linear})
            for (auto [resample, visibility] : kOptions) {
                BlendSettings b;
                b.resample = resample;
                b.visibility = visibility;
                b.start = kBuiltinBlendZa;
                b.end = kBuiltinBlendZb;
                b.shape = shape;
                CompositorOptions co;
                co.threads = 1;
                Compositor comp(cam, rs.rigs, {b}, co);
                std::array<Compositor::EyeRows, 2> out;
                CompositeStats stats;
                comp.composite_rows(inputs, y0, y1, out, stats);
                const double p =
                    test::alpha_centroid_x(out[1].flat) - test::alpha_centroid_x(out[0].flat);
                const double expected = comp.geometry(0).composite_parallax(z);
                // Which formula applies where: in front p_1, behind p_2 (straight segments).
                if (z < b.start) {
                    EXPECT_DOUBLE_EQ(expected, rs.rigs[0].parallax(cam, z));
                }
                if (z >= b.end) {
                    EXPECT_DOUBLE_EQ(expected, rs.rigs[1].parallax(cam, z));
                }
                const BlendGeometry& g = comp.geometry(0);
                const double X = 60.0 * z / cam.focal_px;
                double model[2];
                for (int e = 0; e < 2; ++e) {
                    const Eye eye = eye_at(e);
                    model[e] = 0;
                    for (int k = 0; k < 2; ++k) {
                        const double q = std::floor(0.5 + g.delta(k, eye, z));
                        model[e] +=
                            g.weight(k, z) * (rs.rigs[size_t(k)].project(cam, eye, X, z) - q);
                    }
                }
                const double p_model = model[1] - model[0];
                const std::string what = std::string(to_string(shape)) + " " + to_string(resample) +
                                         (visibility ? " visibility" : " no-visibility");
                std::cout << what << " z " << z << ": parallax " << p << " px, p_c " << expected
                          << " px, quantised model " << p_model << " px (p_1 "
                          << rs.rigs[0].parallax(cam, z) << ", p_2 " << rs.rigs[1].parallax(cam, z)
                          << ")\n";
                if (z < b.start || z >= b.end) {
                    EXPECT_NEAR(p, expected, 0.25) << what << " z " << z;
                } else if (resample == Resample::Linear) {
                    EXPECT_NEAR(p, expected, 0.1) << what << " z " << z;
                    worst[0] = std::max(worst[0], std::abs(p - expected));
                } else {
                    EXPECT_NEAR(p, p_model, 0.15) << what << " z " << z;
                    EXPECT_NEAR(p, expected, 1.0) << what << " z " << z;
                    worst[1] = std::max(worst[1], std::abs(p - expected));
                }
            }
    }
    std::cout << "largest |p - p_c| inside the blend: linear " << worst[0] << " px, nearest "
              << worst[1] << " px\n";
    RecordProperty("worst_blend_parallax_error_px_linear", std::to_string(worst[0]));
    RecordProperty("worst_blend_parallax_error_px_nearest", std::to_string(worst[1]));
}

}  // namespace
}  // namespace multirig
