// Property tests of the cast-ray geometry in a blend interval (design.md 3.1-3.2), against an
// independent oracle: the curve built point by point from design.md's control-point formulas with
// Rig::ray_x / Rig::ray_slope / Rig::project, never from BlendGeometry's own G(t) form.
#include "multirig/blend/blend_geometry.h"
#include "multirig/deep/deep_sample_rules.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace multirig {
namespace {

struct BlendCase {
    Camera cam;
    Rig near, far;
    BlendSettings spec;
    std::string to_string() const {
        return cam.to_string() + " " + near.to_string() + " " + far.to_string() + " " +
               spec.to_string();
    }
};

// Random but plausible rigs: a small near interaxial, a larger far one, blends of any length.
BlendCase random_setup(std::mt19937& rng, RayShape shape) {
    std::uniform_real_distribution<double> u(0, 1);
    BlendCase st;
    int w = 640 + int(3400 * u(rng));
    double f = 600 + 2400 * u(rng);
    st.cam = Camera{w, 480, f, w / 2.0 + 40 * (u(rng) - 0.5), 240};
    double b1 = 0.02 + 0.4 * u(rng), b2 = b1 + 0.05 + 1.5 * u(rng);
    st.near = Rig{"near", b1, f * b1 / (2 + 40 * u(rng))};
    st.far = Rig{"far", b2, f * b2 / (5 + 100 * u(rng))};
    st.spec.start = 2 + 60 * u(rng);
    st.spec.end = st.spec.start + 1 + 100 * u(rng);
    st.spec.shape = shape;
    st.spec.ratio = std::exp(std::log(0.2) + std::log(25.0) * u(rng));  // 0.2 .. 5
    st.spec.tension = 0.02 + 0.98 * u(rng);
    return st;
}

// design.md 3.1, built directly: (X, z) of ray s, eye e at parameter t.
std::array<double, 2> oracle_point(const BlendCase& st, Eye e, double s, double t) {
    const double za = st.spec.start, zb = st.spec.end, D = zb - za;
    std::array<double, 2> c0{st.near.ray_x(st.cam, e, s, za), za};
    std::array<double, 2> c3{st.far.ray_x(st.cam, e, s, zb), zb};
    switch (st.spec.shape) {
        case RayShape::Linear: return {(1 - t) * c0[0] + t * c3[0], (1 - t) * za + t * zb};
        case RayShape::Hard: {
            double z = za + t * D;
            const Rig& r = z < 0.5 * (za + zb) ? st.near : st.far;
            return {r.ray_x(st.cam, e, s, z), z};
        }
        case RayShape::Bezier: break;
    }
    double l1 = st.spec.tension * st.spec.ratio / (1 + st.spec.ratio);
    double l2 = st.spec.tension / (1 + st.spec.ratio);
    std::array<std::array<double, 2>, 4> p{
        c0,
        std::array<double, 2>{c0[0] + l1 * D * st.near.ray_slope(st.cam, e, s), za + l1 * D},
        std::array<double, 2>{c3[0] - l2 * D * st.far.ray_slope(st.cam, e, s), zb - l2 * D}, c3};
    for (int level = 3; level > 0; --level)
        for (int i = 0; i < level; ++i)
            for (int k = 0; k < 2; ++k) p[i][k] = (1 - t) * p[i][k] + t * p[i + 1][k];
    return p[0];
}

const RayShape kShapes[] = {RayShape::Linear, RayShape::Bezier, RayShape::Hard};

// z(t) is one cubic for every ray and eye, monotone, inverted by t_at.
TEST(BlendGeometry, DepthCubicIsSharedMonotoneAndInverted) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0, 1);
    for (RayShape shape : kShapes) {
        for (int n = 0; n < 60; ++n) {
            BlendCase st = random_setup(rng, shape);
            BlendGeometry g(st.cam, st.near, st.far, st.spec);
            const double zb = st.spec.end;
            double prev = -1;
            for (int j = 0; j <= 400; ++j) {
                double t = j / 400.0, z = g.z_at(t);
                EXPECT_GT(z, prev) << st.to_string();
                prev = z;
                // The oracle's z for random rays of both eyes is the same function of t.
                for (Eye e : {Eye::Left, Eye::Right}) {
                    double s = st.cam.width * (1.2 * u(rng) - 0.1);
                    ASSERT_NEAR(oracle_point(st, e, s, t)[1], z, 1e-12 * zb) << st.to_string();
                }
            }
            for (int j = 0; j < 200; ++j) {
                double z = st.spec.start + (zb - st.spec.start) * u(rng);
                ASSERT_LE(std::abs(g.z_at(g.t_at(z)) - z), 1e-9 * zb) << st.to_string() << " z=" << z;
            }
            EXPECT_EQ(g.t_at(st.spec.start), 0.0);
            EXPECT_EQ(g.t_at(zb), 1.0);
        }
    }
}

TEST(BlendGeometry, DefaultTensionAndRatioGiveLinearDepth) {
    std::mt19937 rng(12);
    for (int n = 0; n < 50; ++n) {
        BlendCase st = random_setup(rng, RayShape::Bezier);
        st.spec.tension = 2.0 / 3.0;
        st.spec.ratio = 1.0;
        BlendGeometry g(st.cam, st.near, st.far, st.spec);
        const double za = st.spec.start, zb = st.spec.end;
        for (int j = 0; j <= 64; ++j) {
            double t = j / 64.0;
            EXPECT_NEAR(g.z_at(t), za + t * (zb - za), 1e-12 * zb);
        }
    }
    // And a non-default tension is not linear (the check above can fail).
    BlendCase st = random_setup(rng, RayShape::Bezier);
    st.spec.tension = 1.0;
    st.spec.ratio = 1.0;
    BlendGeometry g(st.cam, st.near, st.far, st.spec);
    EXPECT_GT(std::abs(g.z_at(0.25) - (st.spec.start + 0.25 * (st.spec.end - st.spec.start))),
              1e-3 * st.spec.end);
}

// x_at is the oracle's curve, and for fixed t it is affine in s with slope z(t)/f for both eyes.
TEST(BlendGeometry, CurveIsAffineInSWithSlopeZOverF) {
    std::mt19937 rng(13);
    std::uniform_real_distribution<double> u(0, 1);
    for (RayShape shape : kShapes) {
        for (int n = 0; n < 60; ++n) {
            BlendCase st = random_setup(rng, shape);
            BlendGeometry g(st.cam, st.near, st.far, st.spec);
            for (int j = 0; j < 40; ++j) {
                double t = u(rng);
                if (j == 0) t = 0.5;  // the hard switch
                double z = g.z_at(t);
                for (Eye e : {Eye::Left, Eye::Right}) {
                    double s1 = st.cam.width * u(rng), s2 = st.cam.width * u(rng) + 1;
                    double x1 = g.x_at(e, s1, t), x2 = g.x_at(e, s2, t);
                    double scale = 1e-12 * (1 + std::abs(x1) + std::abs(x2));
                    ASSERT_NEAR(x1, oracle_point(st, e, s1, t)[0], 1e3 * scale) << st.to_string();
                    ASSERT_NEAR(x2, oracle_point(st, e, s2, t)[0], 1e3 * scale) << st.to_string();
                    // Oracle's own slope, so that the property is checked, not the formula.
                    double os = (oracle_point(st, e, s2, t)[0] - oracle_point(st, e, s1, t)[0]) /
                                (s2 - s1);
                    ASSERT_NEAR(os, z / st.cam.focal_px, 1e-9 * z / st.cam.focal_px)
                        << st.to_string() << " t=" << t;
                }
            }
        }
    }
}

// The curve of ray s sits in column s + delta(z) of each rig's camera: a shift by depth alone.
TEST(BlendGeometry, ColumnShiftDependsOnDepthAlone) {
    std::mt19937 rng(14);
    std::uniform_real_distribution<double> u(0, 1);
    for (RayShape shape : kShapes) {
        for (int n = 0; n < 60; ++n) {
            BlendCase st = random_setup(rng, shape);
            BlendGeometry g(st.cam, st.near, st.far, st.spec);
            for (int j = 0; j < 30; ++j) {
                double t = j == 0 ? 0.0 : j == 1 ? 1.0 : u(rng);
                for (Eye e : {Eye::Left, Eye::Right}) {
                    for (int side = 0; side < 2; ++side) {
                        const Rig& r = side == 0 ? st.near : st.far;
                        for (int q = 0; q < 4; ++q) {
                            double s = st.cam.width * (1.2 * u(rng) - 0.1);
                            auto p = oracle_point(st, e, s, t);
                            double column = r.project(st.cam, e, p[0], p[1]);
                            ASSERT_NEAR(column - s, g.delta(side, e, p[1]), 1e-9)
                                << st.to_string() << " side " << side << " t=" << t;
                        }
                    }
                }
            }
            for (Eye e : {Eye::Left, Eye::Right}) {
                EXPECT_EQ(g.delta(0, e, st.spec.start), 0.0);
                EXPECT_EQ(g.delta(1, e, st.spec.end), 0.0);
                EXPECT_EQ(g.delta(0, e, 0.5 * st.spec.start), 0.0);
            }
        }
    }
}

// delta_slope is the derivative of delta (central differences, step 1e-6 z: truncation error
// ~1e-12 z^2 |delta'''|, rounding ~1e-16 |delta| / 1e-6 z; both far below 1e-6 relative).
TEST(BlendGeometry, DeltaSlopeIsTheDerivative) {
    std::mt19937 rng(15);
    std::uniform_real_distribution<double> u(0, 1);
    for (RayShape shape : {RayShape::Linear, RayShape::Bezier}) {
        for (int n = 0; n < 40; ++n) {
            BlendCase st = random_setup(rng, shape);
            BlendGeometry g(st.cam, st.near, st.far, st.spec);
            for (int j = 0; j < 20; ++j) {
                double z = st.spec.start + (st.spec.end - st.spec.start) * (0.01 + 0.98 * u(rng));
                double h = 1e-6 * z;
                for (int side = 0; side < 2; ++side) {
                    double fd = (g.delta(side, Eye::Right, z + h) - g.delta(side, Eye::Right, z - h)) /
                                (2 * h);
                    double an = g.delta_slope(side, Eye::Right, z);
                    EXPECT_NEAR(fd, an, 1e-5 * (1 + std::abs(an))) << st.to_string();
                }
            }
        }
    }
}

// column_of and ray_of agree exactly, also at crossing depths where the decision is on the edge.
TEST(BlendGeometry, ColumnOfAndRayOfAgreeExactly) {
    std::mt19937 rng(16);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<double> cross;
    int at_crossings = 0;
    for (RayShape shape : kShapes) {
        for (int n = 0; n < 40; ++n) {
            BlendCase st = random_setup(rng, shape);
            BlendGeometry g(st.cam, st.near, st.far, st.spec);
            const double za = st.spec.start, zb = st.spec.end;
            for (int j = 0; j < 60; ++j) {
                Eye e = j % 2 ? Eye::Left : Eye::Right;
                int side = (j / 2) % 2;
                int c = int(st.cam.width * u(rng));
                std::vector<double> depths{za, zb, za + (zb - za) * u(rng)};
                g.ray_crossings(side, e, za, zb, cross);
                for (double z : cross) {
                    depths.push_back(z);
                    depths.push_back(std::nextafter(z, 0.0));
                    depths.push_back(std::nextafter(z, 1e300));
                    ++at_crossings;
                }
                for (double z : depths) {
                    int i = g.ray_of(side, e, c, z);
                    ASSERT_NE(i, BlendGeometry::kNoRay) << st.to_string() << " z=" << z;
                    ASSERT_EQ(g.column_of(side, e, i + 0.5, z), c) << st.to_string() << " z=" << z;
                    // Unique: the neighbouring rays are in other columns.
                    ASSERT_NE(g.column_of(side, e, i - 0.5, z), c);
                    ASSERT_NE(g.column_of(side, e, i + 1.5, z), c);
                }
            }
        }
    }
    EXPECT_GT(at_crossings, 1000);  // the edge cases were really exercised
}

// Crossing lists are complete and exact: s + delta is an integer at each one, column_of is
// constant between them, and a dense scan finds no change of column that they miss.
void check_crossings(const BlendGeometry& g, int side, Eye e, double offset, bool rays,
                     double z0, double z1, const std::vector<double>& cross,
                     const std::string& what) {
    auto decision = [&](double z) {
        return rays ? g.ray_of(side, e, int(offset - 0.5), z) : g.column_of(side, e, offset, z);
    };
    for (size_t k = 0; k < cross.size(); ++k) {
        double z = cross[k];
        ASSERT_GT(z, z0) << what;
        ASSERT_LT(z, z1) << what;
        if (k) {
            ASSERT_GT(z, cross[k - 1]) << what;
        }
        bool switch_jump = g.spec().shape == RayShape::Hard && z == g.switch_depth();
        double v = offset + g.delta(side, e, z);
        if (!switch_jump) {
            ASSERT_NEAR(v, std::round(v), 1e-6) << what << " z=" << z;
        }
    }
    std::vector<double> knots{z0};
    knots.insert(knots.end(), cross.begin(), cross.end());
    knots.push_back(z1);
    std::vector<int> piece_value;
    for (size_t k = 0; k + 1 < knots.size(); ++k) {
        double a = knots[k], b = knots[k + 1];
        int v = decision(a + 0.5 * (b - a));
        ASSERT_EQ(decision(a + 0.25 * (b - a)), v) << what << " piece " << a << ".." << b;
        ASSERT_EQ(decision(a + 0.75 * (b - a)), v) << what << " piece " << a << ".." << b;
        if (k) {
            ASSERT_NE(v, piece_value.back()) << what << " a crossing with no change at " << a;
        }
        piece_value.push_back(v);
    }
    // Dense scan: every change of decision lies between scan points that bracket a crossing.
    const int steps = 3000;
    int prev = decision(z0 + 1e-9 * z0);
    double zprev = z0;
    for (int j = 1; j <= steps; ++j) {
        double z = z0 + (z1 - z0) * j / steps;
        if (j == steps) z = std::nextafter(z1, 0.0);
        int d = decision(z);
        if (d != prev) {
            bool bracketed = false;
            for (double c : cross) bracketed |= c > zprev - 1e-9 * z1 && c <= z + 1e-9 * z1;
            ASSERT_TRUE(bracketed) << what << " column changes in (" << zprev << ", " << z << "]";
        }
        prev = d;
        zprev = z;
    }
}

TEST(BlendGeometry, ColumnAndRayCrossingsAreCompleteAndExact) {
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<double> cross;
    size_t total = 0;
    for (RayShape shape : kShapes) {
        for (int n = 0; n < 25; ++n) {
            BlendCase st = random_setup(rng, shape);
            BlendGeometry g(st.cam, st.near, st.far, st.spec);
            const double za = st.spec.start, zb = st.spec.end;
            for (int j = 0; j < 8; ++j) {
                Eye e = j % 2 ? Eye::Left : Eye::Right;
                int side = (j / 2) % 2;
                // Ranges inside, across the ends, and beyond the interval.
                double z0 = std::max(za + (zb - za) * (1.4 * u(rng) - 0.3), 0.5 * za);
                double z1 = z0 + (zb - za) * (0.05 + 1.2 * u(rng));
                int i = int(st.cam.width * u(rng));
                std::string what = st.to_string() + " side " + std::to_string(side);
                g.column_crossings(side, e, i + 0.5, z0, z1, cross);
                total += cross.size();
                check_crossings(g, side, e, i + 0.5, false, z0, z1, cross, what + " column");
                g.ray_crossings(side, e, z0, z1, cross);
                total += cross.size();
                check_crossings(g, side, e, i + 0.5, true, z0, z1, cross, what + " ray");
            }
        }
    }
    EXPECT_GT(total, 500u);
}

// The design.md example rigs: tension 1 makes delta non-monotone (p_c reverses), so crossings must
// come in both directions; check they still agree with a scan.
TEST(BlendGeometry, CrossingsOnNonMonotoneShift) {
    Camera cam{2048, 858, 1800, 1024, 429};
    Rig r1{"fg", 0.2, 36}, r2{"bg", 1.0, 60};
    BlendSettings b;
    b.start = 20;
    b.end = 60;
    b.tension = 1;
    BlendGeometry g(cam, r1, r2, b);
    std::vector<double> cross;
    for (int side = 0; side < 2; ++side)
        for (Eye e : {Eye::Left, Eye::Right})
            for (double s = 0.5; s < 40; s += 1) {  // rays are at i + 0.5
                g.column_crossings(side, e, s, 19, 61, cross);
                check_crossings(g, side, e, s, false, 19, 61, cross, "example");
            }
}

// C0 at both ends for every shape; bezier C1 at both ends; linear generally not C1.
TEST(BlendGeometry, ContinuityAtTheEnds) {
    std::mt19937 rng(18);
    std::uniform_real_distribution<double> u(0, 1);
    double max_linear_jump = 0;
    for (RayShape shape : kShapes) {
        for (int n = 0; n < 60; ++n) {
            BlendCase st = random_setup(rng, shape);
            BlendGeometry g(st.cam, st.near, st.far, st.spec);
            const double za = st.spec.start, zb = st.spec.end;
            for (Eye e : {Eye::Left, Eye::Right}) {
                double s = st.cam.width * u(rng);
                double x0 = st.near.ray_x(st.cam, e, s, za), x1 = st.far.ray_x(st.cam, e, s, zb);
                EXPECT_NEAR(g.x_at(e, s, 0), x0, 1e-12 * (1 + std::abs(x0)));
                EXPECT_NEAR(g.x_at(e, s, 1), x1, 1e-12 * (1 + std::abs(x1)));
                if (shape == RayShape::Hard) continue;
                // One-sided finite differences of dX/dz with step h in t: truncation error is
                // h |X''(t)| / |z'(t)| <= 1e-6 * (a few * D * |g_near - g_far| + ...) / (D l) ~
                // 1e-5 at the smallest tension 0.02; rounding 1e-16 |X| / (h D) ~ 1e-9. Tolerance 1e-4
                // against slope differences of 1e-3 .. 1 between the rigs.
                const double h = 1e-6;
                double d0 = (g.x_at(e, s, h) - g.x_at(e, s, 0)) / (g.z_at(h) - g.z_at(0));
                double d1 = (g.x_at(e, s, 1) - g.x_at(e, s, 1 - h)) / (g.z_at(1) - g.z_at(1 - h));
                double g0 = st.near.ray_slope(st.cam, e, s), g1 = st.far.ray_slope(st.cam, e, s);
                if (shape == RayShape::Bezier) {
                    EXPECT_NEAR(d0, g0, 1e-4) << st.to_string();
                    EXPECT_NEAR(d1, g1, 1e-4) << st.to_string();
                } else {
                    max_linear_jump = std::max({max_linear_jump, std::abs(d0 - g0), std::abs(d1 - g1)});
                }
            }
        }
    }
    // Linear's chord direction differs from the rigs' rays: a slope jump far above the tolerance.
    EXPECT_GT(max_linear_jump, 1e-2);
}

// The hard shape: the ray is rig m's straight ray before the switch and rig m+1's after it.
TEST(BlendGeometry, HardSwitchesRaysAtMidInterval) {
    Camera cam{2048, 858, 1800, 1024, 429};
    Rig r1{"fg", 0.2, 36}, r2{"bg", 1.0, 60};
    BlendSettings b;
    b.start = 20;
    b.end = 60;
    b.shape = RayShape::Hard;
    BlendGeometry g(cam, r1, r2, b);
    EXPECT_EQ(g.switch_depth(), 40.0);
    for (Eye e : {Eye::Left, Eye::Right}) {
        EXPECT_EQ(g.delta(0, e, 39.999), 0.0);
        EXPECT_EQ(g.delta(1, e, 40.0), 0.0);
        EXPECT_NE(g.delta(1, e, 39.999), 0.0);
        EXPECT_EQ(g.column_of(0, e, 100.5, 39.0), 100);
        EXPECT_EQ(g.column_of(1, e, 100.5, 41.0), 100);
        EXPECT_EQ(g.weight(0, 39.9), 1.0);
        EXPECT_EQ(g.weight(1, 40.0), 1.0);
    }
    EXPECT_DOUBLE_EQ(g.composite_parallax(39.0), r1.parallax(cam, 39.0));
    EXPECT_DOUBLE_EQ(g.composite_parallax(41.0), r2.parallax(cam, 41.0));
}

// Weights follow design.md 3.3's text: the near rig loses influence, the far rig gains it.
TEST(BlendGeometry, WeightsFadeNearToFar) {
    Camera cam{2048, 858, 1800, 1024, 429};
    Rig r1{"fg", 0.2, 36}, r2{"bg", 1.0, 60};
    BlendSettings b;
    b.start = 20;
    b.end = 60;
    BlendGeometry lin(cam, r1, r2, b);
    b.weights = WeightCurve::Smooth;
    BlendGeometry smooth(cam, r1, r2, b);
    EXPECT_DOUBLE_EQ(lin.weight(0, 20), 1.0);
    EXPECT_DOUBLE_EQ(lin.weight(1, 20), 0.0);
    EXPECT_DOUBLE_EQ(lin.weight(0, 30), 0.75);   // u = 1/4
    EXPECT_DOUBLE_EQ(lin.weight(1, 30), 0.25);
    EXPECT_DOUBLE_EQ(smooth.weight(1, 30), 0.15625);  // u^2 (3 - 2u) = 1/16 * 5/2
    EXPECT_DOUBLE_EQ(smooth.weight(0, 30), 0.84375);
    EXPECT_DOUBLE_EQ(lin.weight(1, 60), 1.0);
    EXPECT_DOUBLE_EQ(lin.weight(0, 70), 0.0);
}

// Sub-curve control values: ends exact, hull contains the curve (the quadtree's conservative bound).
// A volume piece's weight is weight(side, z) averaged over the piece's opacity, against a direct
// quadrature (20000 cells of d alpha under the split rule 1 - (1-a)^x: error < 1e-7), for linear
// and smooth weights and the hard step, random pieces and alphas (0 and 1 included). The property
// that makes it the right weight: cutting a piece in two and mixing the halves gives the same
// contribution, w(piece) a = w(front) a_f + (1 - a_f) w(back) a_b, so a rig's contribution does
// not depend on where its column changes (the middle weight breaks this by up to 0.1 on fog).
// Hand value: linear [20, 60), piece [20, 60) with a = 1/2: E[u] = 1/ln 2 - 1 = 0.44270.
TEST(BlendGeometry, VolumePieceWeightIsTheOpacityWeightedMean) {
    Camera cam{2048, 858, 1800, 1024, 429};
    Rig r1{"fg", 0.2, 36}, r2{"bg", 1.0, 60};
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    for (RayShape shape : {RayShape::Bezier, RayShape::Hard})
        for (WeightCurve curve : {WeightCurve::Linear, WeightCurve::Smooth}) {
            BlendSettings b;
            b.start = 20;
            b.end = 60;
            b.shape = shape;
            b.weights = curve;
            const BlendGeometry g(cam, r1, r2, b);
            for (int trial = 0; trial < 40; ++trial) {
                const double z0 = 20 + 40 * u(rng), z1 = z0 + (60 - z0) * u(rng);
                const float a = trial == 0 ? 0.0f : trial == 1 ? 1.0f : float(u(rng));
                const double la = std::log1p(-double(a));
                double q = 0;
                const int n = 20000;
                for (int j = 0; j < n; ++j) {
                    const double x0 = double(j) / n, x1 = double(j + 1) / n;
                    // d alpha / alpha of the cell (uniform when a = 0).
                    const double da = a == 0.0f ? 1.0 / n
                                                : (std::expm1(x0 * la) - std::expm1(x1 * la)) / a;
                    q += g.weight(1, z0 + (z1 - z0) * 0.5 * (x0 + x1)) * da;
                }
                if (a == 1.0f) q = g.weight(1, z0);  // all the opacity at the front
                const std::string what = b.to_string() + " [" + std::to_string(z0) + ", " +
                                         std::to_string(z1) + ") a " + std::to_string(a);
                EXPECT_NEAR(g.weight(1, z0, z1, a), q, shape == RayShape::Hard ? 1e-4 : 1e-7)
                    << what;  // (the step inside a cell: error up to 1/n)
                EXPECT_EQ(g.weight(0, z0, z1, a) + g.weight(1, z0, z1, a), 1.0) << what;
                // The ends' u given (as the compositor's per-segment table gives them, checked in
                // Compositor.SegmentViewsAreThePiecesOwn): the same, bit for bit.
                const PieceOpacity po = piece_opacity(double(a));
                for (int side = 0; side < 2; ++side)
                    EXPECT_EQ(g.weight(side, z0, z1, po, g.blend_u(z0), g.blend_u(z1)),
                              g.weight(side, z0, z1, a))
                        << what;
                // Cut at zm: the two halves mixed give the whole.
                const double zm = z0 + (z1 - z0) * u(rng), x = (zm - z0) / (z1 - z0);
                const double af = split_alpha(a, x), ab = split_alpha(a, 1 - x);
                for (int side = 0; side < 2; ++side)
                    EXPECT_NEAR(g.weight(side, z0, z1, a) * a,
                                g.weight(side, z0, zm, float(af)) * af +
                                    (1 - af) * g.weight(side, zm, z1, float(ab)) * ab,
                                1e-6)
                        << what;  // (float piece alphas)
            }
            EXPECT_EQ(g.weight(1, 35, 35, 0.5f), g.weight(1, 35));  // a point: its depth's weight
        }
    BlendSettings b;
    b.start = 20;
    b.end = 60;
    const BlendGeometry g(cam, r1, r2, b);
    EXPECT_NEAR(g.weight(1, 20, 60, 0.5f), 1 / std::log(2.0) - 1, 1e-7);
    EXPECT_DOUBLE_EQ(g.weight(1, 20, 60, 0.0f), 0.5);  // no opacity: the middle
    EXPECT_DOUBLE_EQ(g.weight(1, 30, 50, 1.0f), 0.25);  // opaque: the front
}

TEST(BlendGeometry, SubCurveHullContainsCurve) {
    std::mt19937 rng(19);
    std::uniform_real_distribution<double> u(0, 1);
    for (RayShape shape : kShapes) {
        for (int n = 0; n < 40; ++n) {
            BlendCase st = random_setup(rng, shape);
            BlendGeometry g(st.cam, st.near, st.far, st.spec);
            for (int j = 0; j < 10; ++j) {
                double t0 = u(rng), t1 = u(rng);
                if (t0 > t1) std::swap(t0, t1);
                if (j == 0) t0 = 0.3, t1 = 0.7;
                Eye e = j % 2 ? Eye::Left : Eye::Right;
                double s = st.cam.width * u(rng);
                auto cx = g.sub_curve_x(e, s, t0, t1);
                auto cz = g.sub_curve_z(t0, t1);
                double eps = 1e-12 * (1 + std::abs(cx[0]) + std::abs(cx[3]));
                EXPECT_NEAR(cx[0], g.x_at(e, s, t0), eps);
                EXPECT_NEAR(cz[3], g.z_at(t1), 1e-12 * st.spec.end);
                auto [xlo, xhi] = std::minmax_element(cx.begin(), cx.end());
                for (int q = 0; q <= 50; ++q) {
                    double t = t0 + (t1 - t0) * q / 50;
                    double x = g.x_at(e, s, t);
                    ASSERT_GE(x, *xlo - eps) << st.to_string();
                    ASSERT_LE(x, *xhi + eps) << st.to_string();
                    ASSERT_GE(g.z_at(t), cz[0] - 1e-12 * st.spec.end);
                    ASSERT_LE(g.z_at(t), cz[3] + 1e-12 * st.spec.end);
                }
            }
        }
    }
}

}  // namespace
}  // namespace multirig
