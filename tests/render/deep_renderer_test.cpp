#include "multirig/render/deep_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "multirig/render/builtin_scenes.h"
#include "multirig/render/scene_file.h"

namespace multirig {
namespace {

// A small camera: f = 200 px, principal point at the centre.
const Camera kCam{160, 80, 200.0, 80.0, 40.0};
const Rig kFg{"fg", 0.2, 200 * 0.2 / 10.0};  // convergence 10
const Rig kBg{"bg", 1.0, 200 * 1.0 / 30.0};  // convergence 30

Scene scene_of(const std::string& objects_json) {
    return parse_scene_text("{\"objects\": [" + objects_json + "]}", "test:");
}

struct Px {
    int n = 0;
    const DeepRows* rows = nullptr;
    uint64_t first = 0;
    float get(const char* ch, int k) const {
        return rows->channels[size_t(rows->find(ch))].values[first + uint64_t(k)];
    }
};

Px pixel(const DeepRows& rows, int x, int y) {
    Px p;
    p.rows = &rows;
    p.first = rows.first_sample(x, y);
    p.n = int(rows.sample_count(x, y));
    return p;
}

// Front-to-back "over" of one pixel's samples: alpha and one colour channel.
std::pair<double, double> flatten(const DeepRows& rows, int x, int y, const char* ch = "R") {
    Px p = pixel(rows, x, y);
    double A = 0, C = 0;
    for (int k = 0; k < p.n; ++k) {
        C += (1 - A) * p.get(ch, k);
        A += (1 - A) * p.get("A", k);
    }
    return {A, C};
}

RenderOptions centres(int spp = 1) {
    RenderOptions o;
    o.spp = spp;
    o.jitter = false;
    o.threads = 1;
    return o;
}

const Bounds kFrame{0, 0, kCam.width, kCam.height};

// A small sphere at (X, Y, z) lands where Rig::project says, in each eye of each rig, and its
// parallax is Rig::parallax(z). Oracle: camera.h's projection. The alpha centroid of a disc of
// radius ~1.3 px rendered with 64 stratified rays per pixel is within ~0.02 px of the projected
// centre (perspective distortion of a sphere this small is ~r^2/z^2, negligible); tolerance 0.1 px
// (the brief allows 0.5).
TEST(DeepRenderer, SmallSphereLandsAtProjectionWithRigParallax) {
    const double X = 0.4, Y = 0.3, z = 15;
    Scene s = scene_of(R"({"type": "sphere", "center": [0.4, 0.3, 15], "radius": 0.1,
                           "color": [1, 1, 1]})");
    RenderOptions opt;
    opt.spp = 64;
    opt.threads = 1;
    for (const Rig& rig : {kFg, kBg}) {
        double cx_eye[2];
        for (int e = 0; e < 2; ++e) {
            Eye eye = eye_at(e);
            DeepRows rows = render_deep(s, kCam, rig, eye, kFrame, opt);
            double sa = 0, sx = 0, sy = 0;
            for (int y = 0; y < kCam.height; ++y)
                for (int x = 0; x < kCam.width; ++x) {
                    auto [A, C] = flatten(rows, x, y);
                    sa += A;
                    sx += A * (x + 0.5);
                    sy += A * (y + 0.5);
                }
            ASSERT_GT(sa, 3.0) << "sphere not visible";
            double px = rig.project(kCam, eye, X, z);
            double py = kCam.cy - kCam.focal_px * Y / z;
            EXPECT_NEAR(sx / sa, px, 0.1) << rig.name << " " << to_string(eye);
            EXPECT_NEAR(sy / sa, py, 0.1) << rig.name << " " << to_string(eye);
            cx_eye[e] = sx / sa;
        }
        EXPECT_NEAR(cx_eye[1] - cx_eye[0], rig.parallax(kCam, z), 0.1) << rig.name;
    }
}

// Planar depth of planes at the pixel centre (spp 1, no jitter), against formulas derived by hand:
// ground y = -1.5: the ray of row j has dY/dz = (cy - (j+0.5))/f, so z = 1.5 f / (j + 0.5 - cy)
// for rows below the horizon, in every column and eye. Wall x = 3: X = e*b/2 + slope*z with
// slope = (i + 0.5 - cx - e*h/2)/f, so z = (3 - e*b/2)/slope. Z is float: relative 1e-5.
TEST(DeepRenderer, PlaneDepthIsAnalyticAtPixelCentre) {
    Scene ground = scene_of(R"({"type": "plane", "point": [0, -1.5, 0], "normal": [0, 1, 0],
                                "color": [0.5, 0.5, 0.5]})");
    Scene wall = scene_of(R"({"type": "plane", "point": [3, 0, 0], "normal": [-1, 0, 0],
                              "color": [0.5, 0.5, 0.5]})");
    for (int e = 0; e < 2; ++e) {
        Eye eye = eye_at(e);
        DeepRows g = render_deep(ground, kCam, kBg, eye, kFrame, centres());
        DeepRows w = render_deep(wall, kCam, kBg, eye, kFrame, centres());
        int checked = 0;
        for (int y = 0; y < kCam.height; ++y)
            for (int x = 0; x < kCam.width; ++x) {
                Px p = pixel(g, x, y);
                double below = y + 0.5 - kCam.cy;
                if (below > 0) {
                    ASSERT_EQ(p.n, 1);
                    double z = 1.5 * kCam.focal_px / below;
                    EXPECT_NEAR(p.get("Z", 0), z, 1e-5 * z);
                    EXPECT_EQ(p.get("A", 0), 1.0f);
                    ++checked;
                } else {
                    EXPECT_EQ(p.n, 0) << "sky above the horizon has no samples";
                }
                Px q = pixel(w, x, y);
                double slope = (x + 0.5 - kCam.cx - sign(eye) * kBg.hit_px / 2) / kCam.focal_px;
                double z = (3 - sign(eye) * kBg.interaxial / 2) / slope;
                if (z > 0) {
                    ASSERT_EQ(q.n, 1) << x << "," << y;
                    EXPECT_NEAR(q.get("Z", 0), z, 1e-5 * z);
                    ++checked;
                } else {
                    EXPECT_EQ(q.n, 0);
                }
            }
        EXPECT_GT(checked, kCam.width * kCam.height / 2);
    }
}

// A z-slab volume gives one volume sample per pixel: Z = entry, ZBack = exit, A = 1 - exp(-d*dz)
// (dz = planar thickness; hand value 1 - exp(-0.05*15) = 0.527633). Tolerance: half alpha (1e-3).
TEST(DeepRenderer, VolumeSlabSampleHasExtinctionAlphaAndThickness) {
    Scene s = scene_of(R"({"type": "volume", "z0": 20, "z1": 35, "density": 0.05,
                           "color": [0.8, 0.6, 0.4]})");
    EXPECT_EQ(deep_render_channels(s).size(), 6u);
    DeepRows rows = render_deep(s, kCam, kFg, Eye::Right, kFrame, RenderOptions{});
    for (int y = 0; y < kCam.height; y += 7)
        for (int x = 0; x < kCam.width; x += 5) {
            Px p = pixel(rows, x, y);
            ASSERT_EQ(p.n, 1);
            EXPECT_FLOAT_EQ(p.get("Z", 0), 20.0f);
            EXPECT_FLOAT_EQ(p.get("ZBack", 0) - p.get("Z", 0), 15.0f);
            EXPECT_NEAR(p.get("A", 0), 0.527633, 1e-4);
            EXPECT_NEAR(p.get("R", 0), 0.8 * 0.527633, 1e-4);
            EXPECT_NEAR(p.get("B", 0), 0.4 * 0.527633, 1e-4);
        }
}

// A semi-transparent plane inside a volume splits it (tidy by construction): [20,30) volume,
// point at 30, [30,40) volume, then the opaque wall at 50 cuts nothing (it is behind the volume);
// a wall at 35 inside a second render ends the volume there.
TEST(DeepRenderer, SurfaceInsideVolumeSplitsItAndOpaqueSurfaceEndsIt) {
    const double d = 0.03;
    Scene s =
        scene_of(R"({"type": "volume", "z0": 20, "z1": 40, "density": 0.03, "color": [0, 0, 1]},
        {"type": "plane", "point": [0, 0, 30], "normal": [0, 0, -1], "color": [1, 0, 0], "opacity": 0.5},
        {"type": "plane", "point": [0, 0, 50], "normal": [0, 0, -1], "color": [0, 1, 0]})");
    DeepRows rows = render_deep(s, kCam, kFg, Eye::Left, kFrame, RenderOptions{});
    Px p = pixel(rows, 33, 21);
    ASSERT_EQ(p.n, 4);
    double a10 = 1 - std::exp(-d * 10);
    EXPECT_FLOAT_EQ(p.get("Z", 0), 20.f);
    EXPECT_FLOAT_EQ(p.get("ZBack", 0), 30.f);
    EXPECT_NEAR(p.get("A", 0), a10, 1e-5);
    EXPECT_FLOAT_EQ(p.get("Z", 1), 30.f);
    EXPECT_FLOAT_EQ(p.get("ZBack", 1), 30.f);
    EXPECT_NEAR(p.get("A", 1), 0.5, 1e-6);
    EXPECT_FLOAT_EQ(p.get("Z", 2), 30.f);
    EXPECT_FLOAT_EQ(p.get("ZBack", 2), 40.f);
    EXPECT_NEAR(p.get("A", 2), a10, 1e-5);
    EXPECT_FLOAT_EQ(p.get("Z", 3), 50.f);
    EXPECT_EQ(p.get("A", 3), 1.0f);
    auto [A, G] = flatten(rows, 33, 21, "G");
    EXPECT_NEAR(A, 1.0, 1e-6);
    EXPECT_NEAR(G, (1 - a10) * (1 - a10) * 0.5, 1e-5);  // the green wall behind everything

    Scene s2 =
        scene_of(R"({"type": "volume", "z0": 20, "z1": 40, "density": 0.03, "color": [1, 1, 1]},
        {"type": "plane", "point": [0, 0, 35], "normal": [0, 0, -1], "color": [0, 1, 0]})");
    DeepRows r2 = render_deep(s2, kCam, kFg, Eye::Left, kFrame, RenderOptions{});
    Px q = pixel(r2, 100, 50);
    ASSERT_EQ(q.n, 2);
    EXPECT_FLOAT_EQ(q.get("ZBack", 0), 35.f);
    EXPECT_NEAR(q.get("A", 0), 1 - std::exp(-d * 15), 1e-5);
    EXPECT_FLOAT_EQ(q.get("Z", 1), 35.f);
}

// A semi-transparent sphere (opacity 0.4) in front of an opaque box: 2 samples, sorted, with
// A = 0.4 and then 1 (the box fills all that the sphere lets through); flatten = 0.4*cs + 0.6*cb.
TEST(DeepRenderer, SemiTransparentSphereInFrontOfBoxGivesTwoSortedSamples) {
    Scene s =
        scene_of(R"({"type": "box", "min": [-5, -5, 20], "max": [5, 5, 22], "color": [0, 0, 1]},
        {"type": "sphere", "center": [0, 0, 10], "radius": 1, "color": [1, 0, 0], "opacity": 0.4})");
    DeepRows rows = render_deep(s, kCam, kFg, Eye::Left, kFrame, RenderOptions{});
    EXPECT_EQ(deep_render_channels(s).size(), 5u);  // no volumes: no ZBack
    int cx = int(kFg.project(kCam, Eye::Left, 0, 10));
    Px p = pixel(rows, cx, 40);
    ASSERT_EQ(p.n, 2);
    EXPECT_LT(p.get("Z", 0), p.get("Z", 1));
    EXPECT_NEAR(p.get("Z", 0), 9.0, 0.01);  // front of the sphere, near its centre line
    EXPECT_FLOAT_EQ(p.get("Z", 1), 20.0f);
    EXPECT_NEAR(p.get("A", 0), 0.4, 1e-6);
    EXPECT_NEAR(p.get("R", 0), 0.4, 1e-6);
    EXPECT_NEAR(p.get("A", 1), 1.0, 1e-6);
    EXPECT_NEAR(p.get("B", 1), 1.0, 1e-6);
    auto [A, B] = flatten(rows, cx, 40, "B");
    EXPECT_NEAR(A, 1.0, 1e-6);
    EXPECT_NEAR(B, 0.6, 1e-6);
}

// Coverage: a fronto-parallel opaque box whose right edge projects to x = 100.7 covers 70% of
// column 100 (its right side face looks away from the camera, so only the front face counts).
// Latin-hypercube rays are stratified in u, so each pixel's alpha is within 1/spp of 0.7 and the
// mean over rows is unbiased (50 rows: sd ~0.009, tolerance 0.03). Column 99: 1, column 101:
// nothing. Behind, a backdrop fills the rest: the edge pixel flattens to alpha 1.
TEST(DeepRenderer, EdgePixelsCarryCoverageInteriorPixelsAlphaOne) {
    Eye eye = Eye::Left;
    double X = kFg.ray_x(kCam, eye, 100.7, 10);
    ASSERT_GT(X, kFg.camera_x(eye));
    char box[200];
    std::snprintf(
        box, sizeof box,
        R"({"type": "box", "min": [-50, -10, 10], "max": [%.12f, 10, 11], "color": [1, 1, 1]})", X);
    RenderOptions opt;
    opt.spp = 8;
    opt.threads = 1;
    for (bool backdrop : {false, true}) {
        Scene s =
            scene_of(std::string(box) + (backdrop ? R"(, {"type": "plane", "point": [0, 0, 40],
                           "normal": [0, 0, -1], "color": [0, 1, 0]})"
                                                  : ""));
        DeepRows rows = render_deep(s, kCam, kFg, eye, kFrame, opt);
        double sum = 0;
        for (int y = 0; y < 50; ++y) {
            Px edge = pixel(rows, 100, y);
            ASSERT_EQ(edge.n, backdrop ? 2 : 1);
            float a = edge.get("A", 0);
            EXPECT_GT(a, 0.0f);
            EXPECT_LT(a, 1.0f);
            EXPECT_NEAR(a, 0.7, 1.0 / opt.spp + 1e-6);
            sum += a;
            Px inside = pixel(rows, 99, y);
            ASSERT_EQ(inside.n, 1);
            EXPECT_EQ(inside.get("A", 0), 1.0f);
            EXPECT_EQ(pixel(rows, 101, y).n, backdrop ? 1 : 0);
            if (backdrop) {
                EXPECT_NEAR(flatten(rows, 100, y).first, 1.0, 1e-6);
                EXPECT_NEAR(edge.get("A", 1), 1.0, 1e-6);
            }
        }
        EXPECT_NEAR(sum / 50, 0.7, 0.03);
    }
}

// Every built-in scene's output is tidy: per pixel sorted by (Z, ZBack), volume samples not
// overlapping each other, no point sample strictly inside a volume sample, A in [0, 1], colour
// >= 0 and at most A (colours <= 1 premultiplied).
void expect_tidy(const DeepRows& rows, const std::string& what) {
    int zi = rows.z_channel(), zbi = rows.zback_channel(), ai = rows.alpha_channel();
    auto zb = [&](uint64_t s) {
        return zbi >= 0 ? rows.channels[size_t(zbi)].values[s]
                        : rows.channels[size_t(zi)].values[s];
    };
    size_t bad = 0;
    for (int y = rows.region.y0; y < rows.region.y1; ++y)
        for (int x = rows.region.x0; x < rows.region.x1; ++x) {
            uint64_t f = rows.first_sample(x, y), n = rows.sample_count(x, y);
            for (uint64_t k = f; k < f + n; ++k) {
                float z = rows.channels[size_t(zi)].values[k],
                      a = rows.channels[size_t(ai)].values[k];
                bad += !(zb(k) >= z) || !(a >= 0 && a <= 1);
                for (int c : rows.colour_channels()) {
                    float v = rows.channels[size_t(c)].values[k];
                    bad += !(v >= 0 && v <= a + 1e-5f);
                }
                for (uint64_t q = f; q < k; ++q) {
                    float zq = rows.channels[size_t(zi)].values[q];
                    bad += zq > z || (zq == z && zb(q) > zb(k));    // sorted
                    bad += zb(q) > z && (zb(q) > zq || zb(k) > z);  // overlap with a volume
                }
            }
        }
    EXPECT_EQ(bad, 0u) << what;
}

// Sample statistics of the built-in scenes at 128x54 (framing kept by scale_camera), spp 8.
// (smoke: volume samples per pixel in the blend, the figure it was built for.)
// Ranges around what was measured (castle: 0.11 of pixels with >= 2 samples, 0.27-0.30 empty
// (sky); lines: every pixel 1 sample, 0.02 with 2 at the backdrop's edge; fog: 0.29 with >= 2,
// ~all pixels above the ground's near part carry a volume sample), wide enough not to depend on
// jitter details but each failing if a feature (semi-transparency, sky, fog) disappeared.
TEST(DeepRenderer, BuiltinScenesSampleStatisticsAndTidiness) {
    for (const auto& b : builtin_scenes()) {
        Scene scene = builtin_scene(b.name);
        RigSet rigs = scale_rig_set(builtin_rigs(b.name), 128, 54);
        Camera cam = rigs.camera;
        for (const Rig& rig : rigs.rigs)
            for (int e = 0; e < 2; ++e) {
                DeepRows rows =
                    render_deep(scene, cam, rig, eye_at(e), {0, 0, 128, 54}, RenderOptions{});
                std::string what =
                    std::string(b.name) + " " + rig.name + " " + to_string(eye_at(e));
                expect_tidy(rows, what);
                double n = double(rows.region.area());
                size_t multi = 0, empty = 0, with_volume = 0;
                int zbi = rows.zback_channel();
                for (size_t p = 0; p < rows.region.area(); ++p) {
                    uint64_t c = rows.offsets[p + 1] - rows.offsets[p];
                    multi += c >= 2;
                    empty += c == 0;
                    bool vol = false;
                    for (uint64_t k = rows.offsets[p]; k < rows.offsets[p + 1] && zbi >= 0; ++k) {
                        vol = vol || rows.channels[size_t(zbi)].values[k] >
                                         rows.channels[size_t(rows.z_channel())].values[k];
                    }
                    with_volume += vol;
                }
                if (b.name == "castle") {
                    EXPECT_GT(multi / n, 0.08) << what;
                    EXPECT_LT(multi / n, 0.25) << what;
                    EXPECT_GT(empty / n, 0.15) << what;
                    EXPECT_LT(empty / n, 0.45) << what;
                    EXPECT_EQ(zbi, -1);
                } else if (b.name == "lines") {
                    EXPECT_EQ(empty, 0u) << what;
                    EXPECT_LT(multi / n, 0.05) << what;
                } else if (b.name == "smoke") {
                    // Volume samples overlapping the blend [20, 60): 21 per pixel measured
                    // (2048x858 and 128x54 alike); nearly every pixel has some (the ground at
                    // y = -3 stops the rays of the bottom 8% of rows before z = 20).
                    size_t in_blend = 0;
                    const auto& Z = rows.channels[size_t(rows.z_channel())].values;
                    const auto& ZB = rows.channels[size_t(zbi)].values;
                    for (size_t k = 0; k < Z.size(); ++k)
                        in_blend += ZB[k] > Z[k] && Z[k] < kBuiltinBlendZb && ZB[k] > kBuiltinBlendZa;
                    EXPECT_GT(in_blend / n, 18.0) << what;
                    EXPECT_LT(in_blend / n, 24.0) << what;
                    EXPECT_GT(with_volume / n, 0.9) << what;
                } else {
                    ASSERT_EQ(b.name, "fog");
                    // The ground closer than the fog (z < 16) covers the rows below
                    // cy + f*1.5/16: everything above them sees fog.
                    int ground_row = int(std::ceil(cam.cy + cam.focal_px * 1.5 / 16));
                    size_t above = 0, above_vol = 0;
                    for (int y = 0; y < ground_row - 1; ++y)
                        for (int x = 0; x < 128; ++x) {
                            ++above;
                            size_t p = rows.pixel_index(x, y);
                            bool vol = false;
                            for (uint64_t k = rows.offsets[p]; k < rows.offsets[p + 1]; ++k)
                                vol = vol || rows.channels[size_t(zbi)].values[k] >
                                                 rows.channels[size_t(rows.z_channel())].values[k];
                            above_vol += vol;
                        }
                    // (The opaque ball at z = 10 hides the fog from ~6% of them.)
                    EXPECT_GT(double(above_vol) / above, 0.9) << what;
                    EXPECT_GT(with_volume / n, 0.6) << what;
                    EXPECT_GT(multi / n, 0.15) << what;
                }
            }
    }
}

// Scaling keeps the framing (a point lands at the same fraction of the width) and the
// convergence distance; hand values: f 1800 -> 112.5 at width 128, HIT 36 -> 2.25 px.
TEST(DeepRenderer, ScaledRigSetKeepsFramingAndConvergence) {
    RigSet full = builtin_rigs("castle");
    RigSet small = scale_rig_set(full, 128, 54);
    EXPECT_DOUBLE_EQ(small.camera.focal_px, 112.5);
    EXPECT_DOUBLE_EQ(small.camera.cx, 64);
    EXPECT_DOUBLE_EQ(small.camera.cy, 27);
    EXPECT_DOUBLE_EQ(small.rigs[0].hit_px, 2.25);
    for (size_t k = 0; k < 2; ++k) {
        EXPECT_NEAR(small.rigs[k].convergence(small.camera), full.rigs[k].convergence(full.camera),
                    1e-9);
        double a = full.rigs[k].project(full.camera, Eye::Right, 3, 40) / 2048;
        double b = small.rigs[k].project(small.camera, Eye::Right, 3, 40) / 128;
        EXPECT_NEAR(a, b, 1e-12);
    }
}

// Output is independent of the thread count and of the block of rows rendered.
TEST(DeepRenderer, DeterministicAcrossThreadsAndRowBlocks) {
    Scene scene = builtin_scene("fog");
    RigSet rigs = scale_rig_set(builtin_rigs("fog"), 96, 40);
    Camera cam = rigs.camera;
    RenderOptions one;
    one.threads = 1;
    one.seed = 5;
    RenderOptions two = one;
    two.threads = 2;
    DeepRows a = render_deep(scene, cam, rigs.rigs[1], Eye::Right, {0, 0, 96, 40}, one);
    DeepRows b = render_deep(scene, cam, rigs.rigs[1], Eye::Right, {0, 0, 96, 40}, two);
    DeepRows block = render_deep(scene, cam, rigs.rigs[1], Eye::Right, {10, 13, 60, 29}, two);
    ASSERT_EQ(a.offsets, b.offsets);
    for (size_t c = 0; c < a.channels.size(); ++c)
        EXPECT_EQ(a.channels[c].values, b.channels[c].values);
    for (int y = 13; y < 29; ++y)
        for (int x = 10; x < 60; ++x) {
            ASSERT_EQ(a.sample_count(x, y), block.sample_count(x, y));
            for (uint32_t k = 0; k < a.sample_count(x, y); ++k)
                for (size_t c = 0; c < a.channels.size(); ++c)
                    ASSERT_EQ(a.channels[c].values[a.first_sample(x, y) + k],
                              block.channels[c].values[block.first_sample(x, y) + k]);
        }
    // Another seed moves the jitter (so the seed is really used).
    RenderOptions other = one;
    other.seed = 6;
    EXPECT_NE(subpixel_offsets(rigs.rigs[1], Eye::Right, 3, 4, one)[0],
              subpixel_offsets(rigs.rigs[1], Eye::Right, 3, 4, other)[0]);
    EXPECT_NE(subpixel_offsets(rigs.rigs[0], Eye::Right, 3, 4, one)[0],
              subpixel_offsets(rigs.rigs[1], Eye::Right, 3, 4, one)[0]);
}

// trace_path along a straight 2-point polyline (with the infinite tail) from a camera centre is
// the ray render_deep casts at spp 1 without jitter; a 40-point polyline along the same line is
// the same path (joints counted once).
TEST(TracePath, StraightPolylineEqualsTheRenderedRay) {
    for (const char* name : {"castle", "fog"}) {
        Scene scene = builtin_scene(name);
        RigSet rigs = scale_rig_set(builtin_rigs(name), 64, 27);
        Camera cam = rigs.camera;
        const Rig& rig = rigs.rigs[1];
        DeepRows rows = render_deep(scene, cam, rig, Eye::Left, {0, 0, 64, 27}, centres());
        int compared = 0;
        for (int y = 0; y < 27; y += 2)
            for (int x = 0; x < 64; x += 3) {
                Imath::V3d o(rig.camera_x(Eye::Left), 0, 0);
                Imath::V3d d(rig.ray_slope(cam, Eye::Left, x + 0.5), cam.row_slope(y + 0.5), 1);
                std::vector<Imath::V3d> two = {o, o + d};
                std::vector<Imath::V3d> many;
                for (int k = 0; k <= 40; ++k) many.push_back(o + d * (2.5 * k));
                for (const auto* line : {&two, &many}) {
                    auto path = trace_path(scene, *line, true);
                    Px p = pixel(rows, x, y);
                    ASSERT_EQ(int(path.size()), p.n) << name << " " << x << "," << y;
                    for (int k = 0; k < p.n; ++k) {
                        EXPECT_NEAR(path[size_t(k)].z, p.get("Z", k), 1e-5 * path[size_t(k)].z);
                        EXPECT_NEAR(path[size_t(k)].alpha, p.get("A", k), 1e-6);
                        EXPECT_NEAR(path[size_t(k)].color.x, p.get("R", k), 1e-6);
                        if (rows.zback_channel() >= 0) {
                            EXPECT_NEAR(path[size_t(k)].zback, p.get("ZBack", k),
                                        1e-5 * path[size_t(k)].zback);
                        }
                    }
                    ++compared;
                }
            }
        EXPECT_GT(compared, 100);
    }
}

// A bent path hits what the straight ray misses: from the origin to (0,0,10), then towards
// (5,0,20), through the centre of a sphere at (2.5,0,15) of radius 0.5. Entry point = centre -
// r * unit direction (0.4472, 0, 0.8944): z = 15 - 0.5*0.8944 = 14.5528.
TEST(TracePath, BentPolylineHitsAnalyticEntryPoint) {
    Scene s = scene_of(R"({"type": "sphere", "center": [2.5, 0, 15], "radius": 0.5,
                           "color": [1, 0.5, 0], "opacity": 0.75},
                          {"type": "volume", "z0": 5, "z1": 12, "density": 0.1, "color": [1, 1, 1]})");
    std::vector<Imath::V3d> bent = {{0, 0, 0}, {0, 0, 10}, {5, 0, 20}};
    auto path = trace_path(s, bent);
    ASSERT_EQ(path.size(), 2u);
    // The volume [5, 12) is crossed by both segments: one piece, joined at the joint.
    EXPECT_EQ(path[0].object, 1);
    EXPECT_DOUBLE_EQ(path[0].z, 5);
    EXPECT_NEAR(path[0].zback, 12, 1e-12);
    EXPECT_NEAR(path[0].alpha, 1 - std::exp(-0.7), 1e-6);
    EXPECT_EQ(path[1].object, 0);
    EXPECT_NEAR(path[1].z, 15 - 0.5 * 2 / std::sqrt(5.0), 1e-9);
    EXPECT_NEAR(path[1].alpha, 0.75, 1e-7);
    EXPECT_NEAR(path[1].color.y, 0.375, 1e-6);
    std::vector<Imath::V3d> straight = {{0, 0, 0}, {0, 0, 20}};
    auto miss = trace_path(s, straight);
    ASSERT_EQ(miss.size(), 1u);  // only the volume
    Rgba c = composite(path);
    double av = 1 - std::exp(-0.7);
    EXPECT_NEAR(c.alpha, av + (1 - av) * 0.75, 1e-6);
}

// Clipping planes (design.md 6), against the analytic scene, one ray per pixel at its centre in
// both eyes of both rigs. Oracles: the planes' depths and the scene's own numbers.
RenderOptions clipped(double near, double far = std::numeric_limits<double>::infinity()) {
    RenderOptions o = centres();
    o.clip.near = near;
    o.clip.far = far;
    return o;
}

// A wall facing the camera at z 50: absent when far is in front of it (40) or near behind it
// (55), there (one opaque sample at z 50) when it lies in [near, far) and at far's own depth
// excluded ([near, far) is half-open).
TEST(DeepRendererClip, PlaneOutsideTheVolumeIsAbsent) {
    const Scene s = scene_of(R"({"type": "plane", "point": [0, 0, 50], "normal": [0, 0, -1],
                                 "color": [0.5, 0.5, 0.5]})");
    for (const Rig& rig : {kFg, kBg})
        for (int e = 0; e < 2; ++e) {
            const auto render = [&](const RenderOptions& o) {
                return render_deep(s, kCam, rig, eye_at(e), kFrame, o);
            };
            const DeepRows behind_far = render(clipped(0, 40));
            const DeepRows at_far = render(clipped(20, 50));
            const DeepRows before_near = render(clipped(55));
            const DeepRows inside = render(clipped(20, 60));
            EXPECT_EQ(behind_far.total_samples(), 0u);
            EXPECT_EQ(at_far.total_samples(), 0u);
            EXPECT_EQ(before_near.total_samples(), 0u);
            ASSERT_EQ(inside.total_samples(), uint64_t(kFrame.area()));
            for (int y = 0; y < kCam.height; ++y)
                for (int x = 0; x < kCam.width; ++x) {
                    const Px p = pixel(inside, x, y);
                    ASSERT_EQ(p.n, 1);
                    EXPECT_FLOAT_EQ(p.get("Z", 0), 50.0f);
                    EXPECT_EQ(p.get("A", 0), 1.0f);
                }
        }
}

// A box (z 10-30) and a sphere (centre z 20, radius 6), opaque, whose volume holds near = 20:
// every ray through them gives ONE sample at z = 20 (the cut face) with the solid's opacity (1)
// and colour; unclipped the ray gets the box's front face. A semi-transparent box is a shell whose
// one sample is its entry (z 10, in front of near): clipped, nothing of it is left, and the wall
// behind (z 80) is the ray's only sample.
TEST(DeepRendererClip, SolidCutByNearGivesOneSampleAtNear) {
    const char* wall = R"({"type": "plane", "point": [0, 0, 80], "normal": [0, 0, -1],
                          "color": [0, 0, 1]})";
    const Scene box = scene_of(std::string(R"({"type": "box", "min": [-3, -3, 10],
        "max": [3, 3, 30], "color": [1, 0.5, 0]}, )") + wall);
    const Scene glass = scene_of(std::string(R"({"type": "box", "min": [-3, -3, 10],
        "max": [3, 3, 30], "color": [1, 0.5, 0], "opacity": 0.6}, )") + wall);
    const Scene sphere = scene_of(
        R"({"type": "sphere", "center": [0, 0, 20], "radius": 6, "color": [1, 1, 1]})");
    for (int e = 0; e < 2; ++e) {
        const Eye eye = eye_at(e);
        const DeepRows b = render_deep(box, kCam, kBg, eye, kFrame, clipped(20));
        const DeepRows whole = render_deep(box, kCam, kBg, eye, kFrame, centres());
        const DeepRows g = render_deep(glass, kCam, kBg, eye, kFrame, clipped(20));
        const DeepRows sp = render_deep(sphere, kCam, kBg, eye, kFrame, clipped(20));
        int cut = 0;
        for (int y = 0; y < kCam.height; ++y)
            for (int x = 0; x < kCam.width; ++x) {
                // The ray's (X, Y) at z = 20: inside the box's and the sphere's cross-section?
                const double X = kBg.ray_x(kCam, eye, x + 0.5, 20);
                const double Y = kCam.row_slope(y + 0.5) * 20;
                if (std::abs(X) < 2.9 && std::abs(Y) < 2.9) {
                    const Px p = pixel(b, x, y);
                    ASSERT_EQ(p.n, 1) << x << "," << y;
                    EXPECT_EQ(p.get("Z", 0), 20.0f);
                    EXPECT_EQ(p.get("A", 0), 1.0f);
                    EXPECT_EQ(p.get("R", 0), 1.0f);
                    EXPECT_EQ(p.get("G", 0), 0.5f);
                    EXPECT_NEAR(pixel(whole, x, y).get("Z", 0), 10.0f, 1e-4);
                    const Px q = pixel(g, x, y);
                    ASSERT_EQ(q.n, 1) << x << "," << y;
                    EXPECT_EQ(q.get("Z", 0), 80.0f);
                    ++cut;
                }
                const Px q = pixel(sp, x, y);
                if (X * X + Y * Y < 5.9 * 5.9) {
                    ASSERT_EQ(q.n, 1) << x << "," << y;
                    EXPECT_EQ(q.get("Z", 0), 20.0f);
                    EXPECT_EQ(q.get("A", 0), 1.0f);
                }
            }
        EXPECT_GT(cut, 100);
    }
}

// A fog slab z 10-70 (density 0.05) in the volume [20, 60): one volume sample [20, 60) with
// A = 1 - exp(-density * 40), the kept part's thickness; cut at near alone: [20, 70).
TEST(DeepRendererClip, FogSlabIsCutAtBothPlanes) {
    const Scene s = scene_of(R"({"type": "volume", "z0": 10, "z1": 70, "density": 0.05,
                                 "color": [1, 1, 1]})");
    for (const Rig& rig : {kFg, kBg})
        for (int e = 0; e < 2; ++e) {
            const DeepRows both = render_deep(s, kCam, rig, eye_at(e), kFrame, clipped(20, 60));
            const DeepRows near = render_deep(s, kCam, rig, eye_at(e), kFrame, clipped(20));
            for (int y = 0; y < kCam.height; ++y)
                for (int x = 0; x < kCam.width; ++x) {
                    const Px p = pixel(both, x, y), q = pixel(near, x, y);
                    ASSERT_EQ(p.n, 1);
                    ASSERT_EQ(q.n, 1);
                    EXPECT_FLOAT_EQ(p.get("Z", 0), 20.0f);
                    EXPECT_FLOAT_EQ(p.get("ZBack", 0), 60.0f);
                    EXPECT_NEAR(p.get("A", 0), 1 - std::exp(-0.05 * 40), 1e-3);  // half
                    EXPECT_FLOAT_EQ(q.get("ZBack", 0), 70.0f);
                    EXPECT_NEAR(q.get("A", 0), 1 - std::exp(-0.05 * 50), 1e-3);
                }
        }
}

}  // namespace
}  // namespace multirig
