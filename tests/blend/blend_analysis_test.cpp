// Parallax of the composite (design.md 3.1), the analysis behind `multirig analyze`, cast-ray
// polylines, and blend validation.
#include "multirig/blend/blend_analysis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "multirig/base/error.h"

namespace multirig {
namespace {

// design.md 3.1's worked example: W=2048, f=1800, rig 1 b=0.2 zc=10 (h = 36 px), rig 2 b=1.0
// zc=30 (h = 60 px), blend [20, 60), ratio 1.
const Camera kCam{2048, 858, 1800, 1024, 429};
const Rig kFg{"fg", 0.2, 1800 * 0.2 / 10}, kBg{"bg", 1.0, 1800 * 1.0 / 30};

BlendSettings example(double tension, RayShape shape = RayShape::Bezier) {
    BlendSettings b;
    b.start = 20;
    b.end = 60;
    b.tension = tension;
    b.shape = shape;
    return b;
}

// Oracle parallax: the left ray s_L reaches point P at parameter t; the right ray through P is
// found from x_at alone (affine in s: one secant step is exact), p = s_R - s_L.
double oracle_parallax(const BlendGeometry& g, double z) {
    double t = g.t_at(z), sl = 700.5;
    double X = g.x_at(Eye::Left, sl, t);
    double x0 = g.x_at(Eye::Right, sl, t), x1 = g.x_at(Eye::Right, sl + 100, t);
    double sr = sl + 100 * (X - x0) / (x1 - x0);
    return sr - sl;
}

TEST(CompositeParallax, DesignExampleTensionTwoThirds) {
    BlendGeometry g(kCam, kFg, kBg, example(2.0 / 3.0));
    // design.md: 18.0 -> 22.5 -> 24.0 -> 26.1 -> 30.0 px at z = 20, 30, 40, 50, 60.
    const double z[] = {20, 30, 40, 50, 60}, p[] = {18.0, 22.5, 24.0, 26.1, 30.0};
    for (int k = 0; k < 5; ++k) {
        EXPECT_NEAR(g.composite_parallax(z[k]), p[k], 0.05) << "z=" << z[k];
        EXPECT_NEAR(oracle_parallax(g, z[k]), g.composite_parallax(z[k]), 1e-9);
    }
    ParallaxCurve pc = analyze_blend(g);
    EXPECT_TRUE(pc.monotone);
    EXPECT_TRUE(pc.reversals.empty());
    for (size_t k = 1; k < pc.z.size(); ++k) EXPECT_GT(pc.p_composite[k], pc.p_composite[k - 1]);
    EXPECT_DOUBLE_EQ(pc.p_start, 18.0);
    EXPECT_DOUBLE_EQ(pc.p_end, 30.0);
}

// Tension 1 (l1 = l2 = 1/2): z(t) has control values 20, 40, 40, 60, so z(1/4) = 31.875 and
// z(1/2) = 40. design.md gives p_c 22.59 px at z = 31.9 and 22.50 at z = 40 (a decrease). Those
// two values hold; the exact extrema of p_c, found here from the roots of G'z - Gz', are a maximum
// of 22.619 px at z = 33.342 and a minimum of 22.480 px at z = 38.874: the reversal is that range,
// inside (31.9, 40). A dense scan of the oracle parallax confirms both extrema.
TEST(CompositeParallax, DesignExampleTensionOneReverses) {
    BlendGeometry g(kCam, kFg, kBg, example(1.0));
    EXPECT_NEAR(g.z_at(0.25), 31.875, 1e-12);
    EXPECT_NEAR(g.composite_parallax(31.875), 22.59, 0.02);
    EXPECT_NEAR(g.composite_parallax(40.0), 22.50, 0.02);
    EXPECT_GT(g.composite_parallax(31.875), g.composite_parallax(40.0) + 0.05);

    ParallaxCurve pc = analyze_blend(g);
    EXPECT_FALSE(pc.monotone);
    ASSERT_EQ(pc.reversals.size(), 1u);
    auto [from, to] = pc.reversals[0];
    EXPECT_NEAR(from, 33.342, 0.01);
    EXPECT_NEAR(to, 38.874, 0.01);
    EXPECT_NEAR(g.composite_parallax(from), 22.619, 0.002);
    EXPECT_NEAR(g.composite_parallax(to), 22.480, 0.002);
    // Independent check of the extrema by a dense scan of the oracle.
    double best_max = -1e9, zmax = 0, best_min = 1e9, zmin = 0;
    for (int j = 0; j <= 8000; ++j) {
        double z = 30 + 12.0 * j / 8000, p = oracle_parallax(g, z);
        if (z < 36 && p > best_max) best_max = p, zmax = z;
        if (z > 36 && p < best_min) best_min = p, zmin = z;
    }
    EXPECT_NEAR(zmax, from, 0.01);
    EXPECT_NEAR(zmin, to, 0.01);
    EXPECT_NEAR(best_max, g.composite_parallax(from), 1e-6);
    EXPECT_NEAR(best_min, g.composite_parallax(to), 1e-6);
    // Sampled curve: decreasing inside the reversal, increasing outside it.
    for (size_t k = 1; k < pc.z.size(); ++k) {
        bool inside = pc.z[k - 1] > from && pc.z[k] < to;
        bool outside = pc.z[k] < from || pc.z[k - 1] > to;
        if (inside) {
            EXPECT_LT(pc.p_composite[k], pc.p_composite[k - 1]);
        }
        if (outside) {
            EXPECT_GT(pc.p_composite[k], pc.p_composite[k - 1]);
        }
    }
}

// Random disparity-consistent rigs: linear's p_c is the closed-form weighted mean and monotone;
// bezier's p_c is C1 at both ends and linear's is not.
TEST(CompositeParallax, LinearIsClosedFormAndMonotoneBezierIsC1) {
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> u(0, 1);
    int tested = 0;
    double max_linear_jump = 0;
    while (tested < 150) {
        double f = 600 + 2400 * u(rng);
        Camera cam{2048, 858, f, 1024, 429};
        double b1 = 0.02 + 0.5 * u(rng), b2 = 0.02 + 2 * u(rng);
        Rig r1{"n", b1, f * b1 / (1 + 50 * u(rng))}, r2{"f", b2, f * b2 / (1 + 150 * u(rng))};
        BlendSettings b;
        b.start = 1 + 60 * u(rng);
        b.end = b.start + 0.5 + 100 * u(rng);
        if (!(r1.parallax(cam, b.start) < r2.parallax(cam, b.end))) continue;
        ++tested;
        b.shape = RayShape::Linear;
        BlendGeometry lin(cam, r1, r2, b);
        const double za = b.start, zb = b.end, p1 = r1.parallax(cam, za), p2 = r2.parallax(cam, zb);
        double prev = -1e300;
        for (int j = 0; j <= 300; ++j) {
            double z = za + (zb - za) * j / 300, t = (z - za) / (zb - za);
            double closed = ((1 - t) * za * p1 + t * zb * p2) / ((1 - t) * za + t * zb);
            double pc = lin.composite_parallax(z);
            ASSERT_NEAR(pc, closed, 1e-9 * (1 + std::abs(closed)));
            ASSERT_NEAR(oracle_parallax(lin, z), pc, 1e-7 * (1 + std::abs(pc)));
            ASSERT_GT(pc, prev) << "z=" << z;
            prev = pc;
        }
        ParallaxCurve a = analyze_blend(lin, 64);
        EXPECT_TRUE(a.monotone);
        max_linear_jump = std::max({max_linear_jump, a.slope_jump_start, a.slope_jump_end});

        b.shape = RayShape::Bezier;
        b.tension = 0.05 + 0.95 * u(rng);
        b.ratio = 0.2 + 4.8 * u(rng);
        BlendGeometry bez(cam, r1, r2, b);
        ParallaxCurve c = analyze_blend(bez, 64);
        // Slopes are f b / z^2 ~ 0.01 .. 1e3 px per unit; C1 up to rounding.
        double scale = f * std::max(b1, b2) / (za * za);
        EXPECT_LT(c.slope_jump_start, 1e-9 * scale);
        EXPECT_LT(c.slope_jump_end, 1e-9 * scale);
        // Finite differences from inside agree with the rigs' slopes. The curve turns from one
        // rig's direction to the other's over a depth ~ l D (l = l1 at za, l2 at zb), so |p''| ~
        // slope scale / (l D) and a step h = 1e-6 l D keeps the truncation error ~1e-6 of the
        // slope scale; rounding is ~1e-16 |p| / h, also far below the 1e-3 tolerance.
        const double l1 = b.tension * b.ratio / (1 + b.ratio), l2 = b.tension / (1 + b.ratio);
        double h = 1e-6 * std::min(l1, l2) * (zb - za);
        double fd0 = (bez.composite_parallax(za + h) - bez.composite_parallax(za)) / h;
        double fd1 = (bez.composite_parallax(zb) - bez.composite_parallax(zb - h)) / h;
        EXPECT_NEAR(fd0, f * b1 / (za * za), 1e-3 * scale);
        EXPECT_NEAR(fd1, f * b2 / (zb * zb), 1e-3 * scale);
        for (int j = 0; j <= 20; ++j) {
            double z = za + (zb - za) * j / 20;
            ASSERT_NEAR(oracle_parallax(bez, z), bez.composite_parallax(z),
                        1e-7 * (1 + std::abs(bez.composite_parallax(z))));
        }
    }
    EXPECT_GT(max_linear_jump, 1e-3);  // linear is visibly not C1 (paper Figure 6's seams)
}

TEST(CompositeParallax, HardJumpsAtTheSwitch) {
    BlendGeometry g(kCam, kFg, kBg, example(2.0 / 3.0, RayShape::Hard));
    ParallaxCurve pc = analyze_blend(g, 9);
    // p_fg(40) = 36 - 9 = 27, p_bg(40) = 60 - 45 = 15: a drop of 12 px, a reversal.
    EXPECT_DOUBLE_EQ(pc.value_jump, -12.0);
    EXPECT_FALSE(pc.monotone);
    ASSERT_EQ(pc.reversals.size(), 1u);
    EXPECT_EQ(pc.reversals[0].first, 40.0);
}

TEST(CastRay, PolylineAndPathFollowTheRigsAndTheCurve) {
    BlendGeometry bez(kCam, kFg, kBg, example(2.0 / 3.0));
    auto poly = cast_ray_polyline(bez, Eye::Left, 300.5, 11);
    ASSERT_EQ(poly.size(), 11u);
    EXPECT_DOUBLE_EQ(poly.front()[1], 20.0);
    EXPECT_DOUBLE_EQ(poly.back()[1], 60.0);
    EXPECT_NEAR(poly.front()[0], kFg.ray_x(kCam, Eye::Left, 300.5, 20), 1e-12);
    EXPECT_NEAR(poly.back()[0], kBg.ray_x(kCam, Eye::Left, 300.5, 60), 1e-12);

    // Three rigs, two blends: the path is rig 0's ray, curve 0, rig 1's ray, curve 1, rig 2's ray.
    Rig mid{"mid", 0.5, 1800 * 0.5 / 20}, far{"far", 2.0, 1800 * 2.0 / 40};
    BlendSettings b0 = example(2.0 / 3.0), b1 = example(2.0 / 3.0, RayShape::Hard);
    b0.end = 40;
    b1.start = 60;
    b1.end = 100;
    std::vector<Rig> rigs{kFg, mid, far};
    std::vector<BlendGeometry> blends{BlendGeometry(kCam, kFg, mid, b0),
                                      BlendGeometry(kCam, mid, far, b1)};
    auto path = cast_ray_path(kCam, rigs, blends, Eye::Right, 1500.5, 5, 150, 9);
    // z_min, za0 (shared point), 7 interior curve points, zb0, za1, switch x2, zb1, z_max.
    ASSERT_EQ(path.size(), 1u + 1 + 7 + 1 + 1 + 2 + 1 + 1);
    EXPECT_DOUBLE_EQ(path.front()[1], 5.0);
    EXPECT_DOUBLE_EQ(path.front()[0], kFg.ray_x(kCam, Eye::Right, 1500.5, 5));
    EXPECT_DOUBLE_EQ(path.back()[1], 150.0);
    EXPECT_DOUBLE_EQ(path.back()[0], far.ray_x(kCam, Eye::Right, 1500.5, 150));
    for (size_t k = 1; k < path.size(); ++k) EXPECT_GE(path[k][1], path[k - 1][1]);
    // The hard switch: two points at z = 80, on mid's and far's rays.
    int at_switch = 0;
    for (auto& p : path)
        if (p[1] == 80.0) {
            ++at_switch;
            double xm = mid.ray_x(kCam, Eye::Right, 1500.5, 80),
                   xf = far.ray_x(kCam, Eye::Right, 1500.5, 80);
            EXPECT_TRUE(std::abs(p[0] - xm) < 1e-12 || std::abs(p[0] - xf) < 1e-12);
        }
    EXPECT_EQ(at_switch, 2);
    // Clipped inside a blend: starts exactly at z_min on the curve.
    auto clipped = cast_ray_path(kCam, rigs, blends, Eye::Right, 1500.5, 30, 70, 9);
    EXPECT_DOUBLE_EQ(clipped.front()[1], 30.0);
    EXPECT_NEAR(clipped.front()[0], blends[0].x_at(Eye::Right, 1500.5, blends[0].t_at(30)), 1e-12);
    EXPECT_DOUBLE_EQ(clipped.back()[1], 70.0);
    EXPECT_NEAR(clipped.back()[0], mid.ray_x(kCam, Eye::Right, 1500.5, 70), 1e-12);
}

// validate_blends: every rule, with messages that name the blend and give the values.
std::string error_of(const std::vector<Rig>& rigs, const std::vector<BlendSettings>& blends) {
    try {
        validate_blends(kCam, rigs, blends, false, "shot.json:");
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

TEST(ValidateBlends, AcceptsTheExample) {
    EXPECT_TRUE(validate_blends(kCam, {kFg, kBg}, {example(2.0 / 3.0)}, false, "shot.json:").empty());
}

TEST(ValidateBlends, RejectsEachViolation) {
    Rig mid{"mid", 0.5, 1800 * 0.5 / 20}, far{"far", 2.0, 1800 * 2.0 / 40};
    BlendSettings ok = example(2.0 / 3.0);
    EXPECT_EQ(error_of({kFg, kBg}, {}),
              "shot.json: blends: must have one blend per pair of neighbouring rigs: 2 rigs need "
              "1, got 0");
    EXPECT_NE(error_of({kFg, kBg}, {ok, ok}).find("2 rigs need 1, got 2"), std::string::npos);

    BlendSettings b = ok;
    b.end = 20;
    EXPECT_EQ(error_of({kFg, kBg}, {b}),
              "shot.json: blends[0]: start (20) must be less than end (20)");
    b = ok;
    b.start = 0;
    EXPECT_EQ(error_of({kFg, kBg}, {b}), "shot.json: blends[0].start: must be > 0, got 0");
    b = ok;
    b.tension = 0;
    EXPECT_EQ(error_of({kFg, kBg}, {b}), "shot.json: blends[0].tension: must be in (0, 1], got 0");
    b.tension = 1.5;
    EXPECT_EQ(error_of({kFg, kBg}, {b}),
              "shot.json: blends[0].tension: must be in (0, 1], got 1.5");
    b = ok;
    b.ratio = -1;
    EXPECT_EQ(error_of({kFg, kBg}, {b}),
              "shot.json: blends[0].ratio: must be in [0.001, 1000], got -1");
    b.ratio = 1e308;  // printed compactly (%g), not in 310 digits
    EXPECT_EQ(error_of({kFg, kBg}, {b}),
              "shot.json: blends[0].ratio: must be in [0.001, 1000], got 1e+308");
    b = ok;
    b.end = NAN;
    EXPECT_EQ(error_of({kFg, kBg}, {b}), "shot.json: blends[0].end: must be finite");
    b.end = 1e308;  // finite, but its tap paths overflowed (a crash in the compositor)
    EXPECT_EQ(error_of({kFg, kBg}, {b}),
              "shot.json: blends[0].end: must be at most 3.40282e+38 (the largest 32-bit float "
              "depth), got 1e+308");
    b.end = 3e38;
    EXPECT_EQ(error_of({kFg, kBg}, {b}), "");

    // Order: blends[1] starts before blends[0] ends.
    BlendSettings b0 = ok, b1 = ok;
    b0.end = 50;
    b1.start = 45;
    b1.end = 100;
    std::string msg = error_of({kFg, mid, far}, {b0, b1});
    EXPECT_EQ(msg.rfind("shot.json: blends[1]: start (45) must not be less than the end of "
                        "blends[0] (50)", 0), 0u) << msg;
    b1.start = 50;  // touching is allowed
    EXPECT_EQ(error_of({kFg, mid, far}, {b0, b1}), "");
}

TEST(ValidateBlends, InconsistentRigsErrorOrWarn) {
    // Far rig converged far behind: p_bg(60) = 6 - 30 = -24 px < p_fg(20) = 18 px.
    Rig bg{"bg", 1.0, 6.0};
    BlendSettings b = example(2.0 / 3.0);
    std::string msg = error_of({kFg, bg}, {b});
    EXPECT_EQ(msg.rfind("shot.json: blends[0]: not disparity-consistent", 0), 0u) << msg;
    EXPECT_NE(msg.find("18.000 px"), std::string::npos) << msg;
    EXPECT_NE(msg.find("-24.000 px"), std::string::npos) << msg;
    EXPECT_NE(msg.find("--allow-inconsistent"), std::string::npos) << msg;
    auto warnings = validate_blends(kCam, {kFg, bg}, {b}, true, "shot.json:");
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("18.000 px"), std::string::npos);
    EXPECT_NE(warnings[0].find("-24.000 px"), std::string::npos);
    // Equal parallaxes are inconsistent too (p_m(za) < p_m+1(zb) is strict).
    Rig flat{"bg", 1.0, 48.0};  // p(60) = 48 - 30 = 18
    EXPECT_NE(error_of({kFg, flat}, {b}), "");
}

// A cast ray's work grows with its parallax: beyond 4 image widths at either end of a blend the
// rigs are refused (even with allow_inconsistent), with the values in the message.
TEST(ValidateBlends, RefusesParallaxBeyondFourWidths) {
    const BlendSettings b = example(2.0 / 3.0);
    for (const double interaxial : {1e6, 1e9, 1e308}) {
        SCOPED_TRACE(interaxial);
        const Rig bg{"bg", interaxial, 1800 * interaxial / 30};  // p(60) = -f b / 60
        const double p_end = bg.parallax(kCam, 60);
        const std::string want = "shot.json: blends[0]: parallax of rig 'bg' at end 60 is " +
                                 format_number(p_end) +
                                 " px, beyond 4 image widths (8192 px): check its interaxial (" +
                                 format_number(interaxial) + ") and HIT (" +
                                 format_number(bg.hit_px) + " px)";
        try {
            validate_blends(kCam, {kFg, bg}, {b}, true, "shot.json:");
            ADD_FAILURE() << "no error";
        } catch (const Error& e) {
            EXPECT_EQ(std::string(e.what()), want);
        }
    }
    // The near rig at the start: a HIT of 1e308 px.
    const Rig fg{"fg", 0.2, 1e308};
    EXPECT_NE(error_of({fg, kBg}, {b}).find("parallax of rig 'fg' at start 20 is 1e+308 px"),
              std::string::npos)
        << error_of({fg, kBg}, {b});
    // Exactly at the bound is allowed: p_bg(60) = h - f b / 60 = 8192 with b = 0.
    const Rig edge{"bg", 1e-300, 8192};
    EXPECT_NO_THROW(validate_blends(kCam, {kFg, edge}, {b}, true, "shot.json:"));
}

TEST(BlendSettingsText, ParsesAndNamesShapes) {
    EXPECT_EQ(parse_ray_shape("bezier", "x"), RayShape::Bezier);
    EXPECT_EQ(parse_ray_shape("hard", "x"), RayShape::Hard);
    EXPECT_STREQ(to_string(RayShape::Linear), "linear");
    EXPECT_EQ(parse_weight_curve("smooth", "x"), WeightCurve::Smooth);
    EXPECT_EQ(parse_alpha_mode("paper", "x"), AlphaMode::Paper);
    try {
        parse_ray_shape("curvy", "shot.json: blends[0].shape");
        FAIL();
    } catch (const Error& e) {
        EXPECT_STREQ(e.what(), "shot.json: blends[0].shape: must be one of linear, bezier, hard");
    }
    EXPECT_THROW(parse_alpha_mode("over", "x"), Error);
    EXPECT_THROW(parse_weight_curve("cubic", "x"), Error);
}

}  // namespace
}  // namespace multirig

#include <nlohmann/json.hpp>

namespace multirig {
namespace {

TEST(BlendSettingsText, ParsesConfigObjects) {
    auto j = nlohmann::json::parse(R"({"start": 20, "end": 60, "shape": "linear", "weights": "smooth"})");
    BlendSettings b = parse_blend_settings(j, "shot.json: blends[0]");
    EXPECT_EQ(b.start, 20);
    EXPECT_EQ(b.end, 60);
    EXPECT_EQ(b.shape, RayShape::Linear);
    EXPECT_EQ(b.weights, WeightCurve::Smooth);
    EXPECT_EQ(b.alpha, AlphaMode::Mix);
    EXPECT_DOUBLE_EQ(b.tension, 2.0 / 3.0);
    try {
        parse_blend_settings(nlohmann::json::parse(R"({"start": 20, "end": 60, "tensoin": 1})"),
                         "shot.json: blends[0]");
        FAIL();
    } catch (const Error& e) {
        EXPECT_STREQ(e.what(), "shot.json: blends[0].tensoin: unknown key");
    }
    EXPECT_THROW(parse_blend_settings(nlohmann::json::parse(R"({"start": 20})"), "b"), Error);
}

}  // namespace
}  // namespace multirig
