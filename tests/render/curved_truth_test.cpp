// The curved-ray ground truth (curved_truth.h) against independent oracles: the straight-ray
// deep renderer (its own flatten) where the cast ray is straight, and the analytic composite
// parallax p_c(z) (BlendGeometry, design.md 3.1) where it is curved.
#include "multirig/render/curved_truth.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "multirig/render/builtin_scenes.h"
#include "multirig/render/deep_renderer.h"
#include "multirig/base/error.h"
#include "multirig/deep/flatten.h"
#include "multirig/render/scene_file.h"

namespace multirig {
namespace {

RigSet small_rigs(int w, int h) { return scale_rig_set(builtin_rigs("castle"), w, h); }

BlendSettings blend(double za, double zb, RayShape shape = RayShape::Bezier) {
    BlendSettings b;
    b.start = za;
    b.end = zb;
    b.shape = shape;
    return b;
}

CurvedRenderOptions opts(int spp) {
    CurvedRenderOptions o;
    o.spp = spp;
    o.seed = 7;
    return o;
}

// Where every cast ray is straight, the truth is the renderer's own straight image: same rays
// (the truth uses rig 0's sub-pixel offsets), same scene, composited per ray. The renderer merges
// a surface's hits of one pixel into one sample and orders a pixel's surfaces by their mean depth
// (deep_renderer.h); where two surfaces intersect inside a pixel (the rock standing on the ground)
// a ray's own order can differ, so a few pixels may differ by a fraction of their contrast:
// tolerance mean |d| <= 2e-4 over RGBA, and at most 0.5% of the pixels beyond 1e-3.
void expect_equal_to_flatten(const FlatImage& truth, const FlatImage& flat, const char* what) {
    const ImageError e = compare_rgba(truth, flat);
    uint64_t off = 0;
    for (int y = truth.data_window.y0; y < truth.data_window.y1; ++y)
        for (int x = truth.data_window.x0; x < truth.data_window.x1; ++x) {
            double worst = 0;
            for (const char* c : {"R", "G", "B", "A"})
                worst = std::max(worst, std::abs(double(truth.at(truth.find(c), x, y)) -
                                                 double(flat.at(flat.find(c), x, y))));
            if (worst > 1e-3) ++off;
        }
    std::cout << what << ": mean |d| " << e.mean_abs_rgba << ", max " << e.max_abs_rgba
              << ", pixels > 1e-3: " << off << " of " << e.pixels << "\n";
    EXPECT_LE(e.mean_abs_rgba, 2e-4) << what;
    EXPECT_LE(double(off), 0.005 * double(e.pixels)) << what;
}

TEST(CurvedTruth, IdenticalRigsGiveTheStraightRender) {
    const RigSet rs = small_rigs(192, 80);
    Rig twin = rs.rigs[0];
    twin.name = "twin";  // the same camera under another name (the truth's offsets are rig 0's)
    const Scene scene = builtin_scene("castle");
    const Bounds frame{0, 0, rs.camera.width, rs.camera.height};
    for (RayShape shape : {RayShape::Bezier, RayShape::Linear}) {
        for (int e = 0; e < 2; ++e) {
            const Eye eye = eye_at(e);
            FlatImage truth = render_curved(scene, rs.camera, {rs.rigs[0], twin},
                                            {blend(20, 60, shape)}, eye, frame, opts(4));
            RenderOptions ro = curved_render_options_as_render(opts(4));
            FlatImage flat =
                flatten(render_deep(scene, rs.camera, rs.rigs[0], eye, frame, ro), frame);
            expect_equal_to_flatten(truth, flat, to_string(eye));
        }
    }
}

// Every object is in front of a blend at [100, 200), and an opaque wall at z = 80 ends every ray:
// the cast ray never leaves rig 0, so the truth is rig 0's render. The far rig's render differs
// (larger interaxial): checked too, so that the comparison can tell the rigs apart.
TEST(CurvedTruth, BlendBehindEverythingGivesTheNearRig) {
    const Scene scene = parse_scene_text(R"({"objects": [
        {"type": "plane", "point": [0, 0, 80], "normal": [0, 0, -1],
         "texture": {"type": "checker", "colors": [[0.9, 0.9, 0.9], [0.1, 0.2, 0.3]], "size": 1}},
        {"type": "sphere", "center": [0.5, 0.2, 12], "radius": 1.0, "color": [1, 0.2, 0.1],
         "opacity": 0.6},
        {"type": "box", "min": [-3, -1, 30], "max": [-1, 2, 33], "color": [0.2, 0.8, 0.3]}]})",
                                         "test:");
    const RigSet rs = small_rigs(160, 67);
    const Bounds frame{0, 0, rs.camera.width, rs.camera.height};
    for (int e = 0; e < 2; ++e) {
        const Eye eye = eye_at(e);
        FlatImage truth = render_curved(scene, rs.camera, rs.rigs, {blend(100, 200)}, eye, frame,
                                        opts(4));
        RenderOptions ro = curved_render_options_as_render(opts(4));
        expect_equal_to_flatten(
            truth, flatten(render_deep(scene, rs.camera, rs.rigs[0], eye, frame, ro), frame),
            "near rig");
        // Sanity of the oracle: the far rig's image is clearly another one.
        EXPECT_GT(compare_rgba(truth, flatten(render_deep(scene, rs.camera, rs.rigs[1], eye,
                                                          frame, ro),
                                              frame))
                      .mean_abs_rgba,
                  5e-3);
    }
}

// Alpha-weighted centroid x of rows [y0, y1) of an image.
double centroid_x(const FlatImage& img) {
    const int a = img.find("A");
    double sw = 0, sx = 0;
    for (int y = img.data_window.y0; y < img.data_window.y1; ++y)
        for (int x = img.data_window.x0; x < img.data_window.x1; ++x) {
            double w = img.at(a, x, y);
            sw += w;
            sx += w * (x + 0.5);
        }
    return sx / sw;
}

// A small sphere at depth z is seen by the curved rays of both eyes at the composite's parallax
// p_c(z) (analytic, BlendGeometry::composite_parallax), in front of, inside and behind the blend,
// for every shape. Camera 512 px wide (f = 450): the sphere (r = 0.15) is 1.1 to 3.4 px in radius;
// an 8x8 grid of rays per pixel puts the alpha centroid within ~0.03 px of the silhouette centre (measured max 0.025) (jittered rays are noisier: up to 0.09 px measured with 64);
// tolerance 0.1 px (the composite's own test, composite_geometry_test, allows 0.25).
TEST(CurvedTruth, SmallSphereHasTheCompositeParallax) {
    const RigSet rs = small_rigs(512, 215);
    const Camera& cam = rs.camera;
    const double za = 20, zb = 60;
    CurvedRenderOptions grid = opts(64);
    grid.jitter = false;  // an 8x8 grid: no sampling noise in the centroids
    for (RayShape shape : {RayShape::Bezier, RayShape::Linear, RayShape::Hard}) {
        const BlendGeometry g(cam, rs.rigs[0], rs.rigs[1], blend(za, zb, shape));
        for (double z : {12.0, 27.0, 37.0, 46.0, 70.0}) {
            const double X = 60.0 * z / cam.focal_px;  // about 60 px right of the centre
            char text[256];
            std::snprintf(text, sizeof text,
                          R"({"objects": [{"type": "sphere", "center": [%.9g, 0, %.9g],
                                "radius": 0.15, "color": [1, 1, 1]}]})",
                          X, z);
            const Scene scene = parse_scene_text(text, "test:");
            const int yc = int(cam.cy);
            // Columns: the sphere is near cx + 60 +- (rig parallax)/2 + radius; 60 px each side.
            const int xc = int(cam.cx) + 60;
            const Bounds rows{xc - 60, yc - 6, xc + 60, yc + 6};
            double cx[2];
            for (int e = 0; e < 2; ++e)
                cx[e] = centroid_x(render_curved(scene, cam, rs.rigs, {blend(za, zb, shape)},
                                                 eye_at(e), rows, grid));
            const double p = cx[1] - cx[0], expected = g.composite_parallax(z);
            std::cout << to_string(shape) << " z " << z << ": parallax " << p << " expected "
                      << expected << "\n";
            EXPECT_NEAR(p, expected, 0.1) << to_string(shape) << " z " << z;
        }
    }
}

// The polyline that stands for a blend curve is far below a pixel away from it: with the
// automatic number of points at the full 2048 px size of the built-in rigs, <= 0.01 px (the
// default target) at every 63rd column of both eyes (the automatic choice looks at 5 columns);
// and the error falls as 1/points^2 (4x the points, < 1/10 of the error).
TEST(CurvedTruth, PolylineErrorIsFarBelowAPixel) {
    const RigSet rs = builtin_rigs("castle");
    for (double tension : {2.0 / 3.0, 1.0}) {
        BlendSettings b = blend(20, 60);
        b.tension = tension;
        const BlendGeometry g(rs.camera, rs.rigs[0], rs.rigs[1], b);
        const int points = auto_points_per_blend({g}, 0.01);
        EXPECT_GE(points, 8);
        double worst = 0, worst4 = 0;
        for (double s = 0.5; s < rs.camera.width; s += 63.0)
            for (Eye e : {Eye::Left, Eye::Right}) {
                worst = std::max(worst, polyline_error_px(g, e, s, points));
                worst4 = std::max(worst4, polyline_error_px(g, e, s, 4 * points));
            }
        std::cout << "tension " << tension << ": polyline error " << worst << " px (" << points
                  << " points), " << worst4 << " px (" << 4 * points << ")\n";
        EXPECT_LE(worst, 0.01);
        EXPECT_GT(worst, 0.0);  // the curve is curved: a zero would mean the measure is broken
        EXPECT_LT(worst4, worst / 10);
    }
}

// A hard switch is a jump, not a segment: a thin wall lying across the jump (between the near
// and the far ray at the switch depth, at no other depth on the ray) is not seen.
TEST(CurvedTruth, HardSwitchDoesNotSeeAlongTheJump) {
    const RigSet rs = builtin_rigs("castle");
    const Camera& cam = rs.camera;
    const BlendGeometry g(cam, rs.rigs[0], rs.rigs[1], blend(20, 60, RayShape::Hard));
    const double s = 1500.5, zm = g.switch_depth();
    const double xn = rs.rigs[0].ray_x(cam, Eye::Left, s, zm);
    const double xf = rs.rigs[1].ray_x(cam, Eye::Left, s, zm);
    ASSERT_GT(std::abs(xf - xn), 0.01);
    char text[256];
    std::snprintf(text, sizeof text,
                  R"({"objects": [{"type": "box", "min": [%.9g, -1, %.9g], "max": [%.9g, 1, %.9g],
                        "color": [1, 1, 1]}]})",
                  std::min(xn, xf) + 0.25 * std::abs(xf - xn), zm - 0.001,
                  std::max(xn, xf) - 0.25 * std::abs(xf - xn), zm + 0.001);
    const Scene scene = parse_scene_text(text, "test:");
    std::vector<BlendGeometry> gs{g};
    EXPECT_TRUE(trace_cast_ray(scene, cam, rs.rigs, gs, Eye::Left, s, cam.cy, 8).empty());
    // A box on the near ray before the switch is seen (the oracle can see it at all).
    const double xn2 = rs.rigs[0].ray_x(cam, Eye::Left, s, zm - 2);
    std::snprintf(text, sizeof text,
                  R"({"objects": [{"type": "box", "min": [%.9g, -1, %.9g], "max": [%.9g, 1, %.9g],
                        "color": [1, 1, 1]}]})",
                  xn2 - 0.05, zm - 2.001, xn2 + 0.05, zm - 1.999);
    EXPECT_EQ(trace_cast_ray(parse_scene_text(text, "test:"), cam, rs.rigs, gs, Eye::Left, s,
                             cam.cy, 8)
                  .size(),
              1u);
}

TEST(CurvedTruth, RefusesAnInconsistentBlend) {
    const RigSet rs = small_rigs(64, 27);
    // p_fg(20) = 18 px > p_bg(21) = 60 - 1800/21 < 0 (at 2048 px; the same sign here).
    EXPECT_THROW(render_curved(builtin_scene("castle"), rs.camera, rs.rigs, {blend(20, 21)},
                               Eye::Left, {0, 0, 64, 27}, opts(1)),
                 Error);
}

}  // namespace
}  // namespace multirig
