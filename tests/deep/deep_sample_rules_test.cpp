// Deep sample rules against values computed by hand from "Interpreting OpenEXR Deep Pixels".
#include "multirig/deep/deep_sample_rules.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "multirig/deep/flatten.h"

namespace multirig {
namespace {

struct S {
    float z, zback, a, r;
    uint32_t id = 0;
};

// One row of pixels with channels R, A, Z, ZBack, id (uint).
DeepRows make_row(const std::vector<std::vector<S>>& pixels) {
    DeepRowsBuilder b(Bounds{0, 0, int(pixels.size()), 1},
                      {{"R", SampleType::Half}, {"A", SampleType::Half}, {"Z", SampleType::Float},
                       {"ZBack", SampleType::Float}, {"id", SampleType::Uint}});
    for (const auto& px : pixels) {
        for (const S& s : px) {
            size_t i = b.add_sample();
            b.set(0, i, s.r);
            b.set(1, i, s.a);
            b.set(2, i, s.z);
            b.set(3, i, s.zback);
            b.set_id(4, i, s.id);
        }
        b.end_pixel();
    }
    return std::move(b).finish();
}

S sample(const DeepRows& rows, uint64_t i) {
    return {rows.channels[2].values[i], rows.channels[3].values[i], rows.channels[1].values[i],
            rows.channels[0].values[i], rows.channels[4].ids[i]};
}

TEST(SplitVolume, HalvesOfAlphaHalf) {
    // 1 - (1 - 0.5)^0.5 = 1 - sqrt(0.5) = 0.2928932188
    EXPECT_NEAR(split_alpha(0.5f, 0.5), 1.0 - std::sqrt(0.5), 1e-7);
    // colour scale a'/a = 0.2928932188 / 0.5 = 0.5857864376
    EXPECT_NEAR(split_colour_scale(0.5f, 0.5), (1.0 - std::sqrt(0.5)) / 0.5, 1e-7);
    // The front half over the back half gives back the whole: a' + (1-a')a' = 0.5.
    float h = split_alpha(0.5f, 0.5);
    EXPECT_NEAR(h + (1 - h) * h, 0.5, 1e-7);
}

TEST(SplitVolume, LimitsAndTinyAlpha) {
    EXPECT_EQ(split_alpha(0.3f, 0.0), 0.0f);
    EXPECT_EQ(split_alpha(0.3f, 1.0), 0.3f);
    EXPECT_EQ(split_alpha(1.0f, 0.3), 1.0f);        // opaque stays opaque in every piece
    EXPECT_EQ(split_colour_scale(1.0f, 0.3), 1.0f);  // ... with the whole colour
    EXPECT_FLOAT_EQ(split_colour_scale(0.0f, 0.3), 0.3f);  // a = 0: colour scales with x
    // a = 1e-12: 1 - (1-a)^x = a*x + O(a^2); the naive pow(1 - a, x) in float gives exactly 0.
    EXPECT_NEAR(split_alpha(1e-12f, 0.25) / (1e-12 * 0.25), 1.0, 1e-6);
    EXPECT_NEAR(split_colour_scale(1e-12f, 0.25), 0.25, 1e-6);
}

TEST(SplitVolume, CutPiece) {
    // [0, 2) with a = 0.75, piece [1, 2): x = 0.5, a' = 1 - 0.25^0.5 = 0.5, scale 0.5/0.75 = 2/3
    SamplePiece p = cut_volume(0.75f, 0.0, 2.0, 1.0, 2.0);
    EXPECT_NEAR(p.alpha, 0.5, 1e-7);
    EXPECT_NEAR(p.colour_scale, 2.0 / 3.0, 1e-7);
    // the whole range is the sample itself, exactly
    p = cut_volume(0.3f, 1.0, 5.0, 1.0, 5.0);
    EXPECT_EQ(p.alpha, 0.3f);
    EXPECT_EQ(p.colour_scale, 1.0f);
}

// Where a volume sample's opacity lies: E[s^k] against a direct quadrature of the split rule
// (midpoint rule on 200000 cells of d alpha(s) = alpha(s_j+1) - alpha(s_j), alpha(s) = 1 - (1-a)^s:
// error O((tau/n)^2) < 1e-9), from almost transparent to almost opaque and on both sides of the
// series / closed-form switch (optical depth 1: a = 1 - 1/e); hand values: a = 1/2 (tau = ln 2),
// E[s] = 1/tau - 1/(e^tau - 1) = 1/ln 2 - 1 = 0.4426950409; limits a = 0 (uniform), a = 1 (front).
TEST(SplitVolume, OpacityMomentsMatchTheSplitRule) {
    const double edge = -std::expm1(-1.0);
    for (double a : {1e-12, 1e-6, 0.01, 0.3, 0.5, edge - 1e-12, edge, edge + 1e-12, 0.8534, 0.99,
                     1 - 1e-9}) {
        const auto m = volume_opacity_moments(a);
        const int n = 200000;
        double q[3] = {0, 0, 0};
        const double la = std::log1p(-a);
        for (int j = 0; j < n; ++j) {
            const double s0 = double(j) / n, s1 = double(j + 1) / n, sm = 0.5 * (s0 + s1);
            const double da = (std::expm1(s0 * la) - std::expm1(s1 * la)) / a;
            q[0] += sm * da;
            q[1] += sm * sm * da;
            q[2] += sm * sm * sm * da;
        }
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(m[size_t(k)], q[k], 1e-9) << a << " k " << k + 1;
        EXPECT_NEAR(volume_opacity_mean(a), m[0], 1e-13) << a;
        EXPECT_GT(m[0], m[1]);  // s in [0, 1]: s > s^2 > s^3
        EXPECT_GT(m[1], m[2]);
    }
    EXPECT_NEAR(volume_opacity_moments(0.5)[0], 1 / std::log(2.0) - 1, 1e-15);
    // The two evaluations agree where they meet.
    for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(volume_opacity_moments(edge * (1 - 1e-15))[size_t(k)],
                    volume_opacity_moments(edge * (1 + 1e-15))[size_t(k)], 1e-14);
    EXPECT_EQ(volume_opacity_moments(0.0), (std::array<double, 3>{0.5, 1.0 / 3, 0.25}));
    EXPECT_EQ(volume_opacity_moments(1.0), (std::array<double, 3>{0.0, 0.0, 0.0}));
    // The cheap mean agrees with the moments on both sides of its own switch (tau = 0.25).
    for (double tau : {0.25 * (1 - 1e-12), 0.25, 0.25 * (1 + 1e-12), 0.1, 2.0, 30.0}) {
        const double a = -std::expm1(-tau);
        EXPECT_NEAR(volume_opacity_mean(a), volume_opacity_moments(a)[0], 1e-13) << tau;
    }
    EXPECT_EQ(volume_opacity_mean(0.0), 0.5);
    EXPECT_EQ(volume_opacity_mean(1.0), 0.0);
    // Tiny alpha tends to the uniform spread (E[s] = 1/2 - tau/12 + ...).
    EXPECT_NEAR(volume_opacity_moments(1e-12)[0], 0.5, 1e-12);
}

// The optical-depth path (one log per sample, one expm1 per piece) computes the same rule as the
// alpha path: pieces within a float rounding (relative 2^-23) of split_volume's, the piece's
// opacity exact in double, and the opacity moments within 1e-12, over alphas from 1e-7 to 1 and
// fractions from 0 to 1 (the edge cases included: empty, whole, opaque, tiny).
TEST(SplitVolume, OpticalDepthPathEqualsTheAlphaPath) {
    for (float a : {0.0f, 1e-7f, 1e-3f, 0.05f, 0.3f, 0.8534f, 0.999f, 1.0f})
        for (double x : {0.0, 1e-6, 0.01, 0.25, 0.5, 0.99, 1.0}) {
            PieceOpacity p;
            const SamplePiece fast = split_volume(a, optical_depth(a), x, p);
            const SamplePiece ref = split_volume(a, x);
            EXPECT_NEAR(fast.alpha, ref.alpha, 1.2e-7 * ref.alpha) << a << " " << x;
            EXPECT_NEAR(fast.colour_scale, ref.colour_scale, 1.2e-7 * ref.colour_scale)
                << a << " " << x;
            EXPECT_NEAR(p.alpha, double(ref.alpha), 1.2e-7 * double(ref.alpha)) << a << " " << x;
            if (p.alpha > 0.0 && p.alpha < 1.0) {
                EXPECT_NEAR(p.tau, -std::log1p(-p.alpha), 1e-12 * p.tau) << a << " " << x;
                EXPECT_NEAR(volume_opacity_mean(p), volume_opacity_mean(p.alpha), 1e-12);
                const auto m = volume_opacity_moments(p), want = volume_opacity_moments(p.alpha);
                for (int k = 0; k < 3; ++k) EXPECT_NEAR(m[size_t(k)], want[size_t(k)], 1e-12);
            }
        }
}

TEST(MergeCoincident, DocumentCases) {
    // a1 = a2 = 0.5: alpha = 1 - 0.5*0.5 = 0.75; u = ln 2 each, v = ln2/0.5 = 2 ln 2,
    // w = 0.75 / (2 ln 2), so w1 = w2 = 2 ln2 * 0.75 / (2 ln2) = 0.75.
    CoincidentMerge m = merge_coincident(0.5f, 0.5f);
    EXPECT_NEAR(m.alpha, 0.75, 1e-7);
    EXPECT_NEAR(m.w1, 0.75, 1e-6);
    EXPECT_NEAR(m.w2, 0.75, 1e-6);
    // both opaque: the mean; one opaque: that one's colour
    m = merge_coincident(1.0f, 1.0f);
    EXPECT_EQ(m.alpha, 1.0f);
    EXPECT_EQ(m.w1, 0.5f);
    EXPECT_EQ(m.w2, 0.5f);
    m = merge_coincident(1.0f, 0.3f);
    EXPECT_EQ(m.alpha, 1.0f);
    EXPECT_EQ(m.w1, 1.0f);
    EXPECT_EQ(m.w2, 0.0f);
    m = merge_coincident(0.3f, 1.0f);
    EXPECT_EQ(m.w1, 0.0f);
    EXPECT_EQ(m.w2, 1.0f);
    // a2 = 0: u2 = 0, v2 = 1; u = ln 2, w = 0.5 / ln 2 = 0.7213475;
    // w1 = (ln2 / 0.5) * 0.5 / ln2 = 1, w2 = 0.7213475.
    m = merge_coincident(0.5f, 0.0f);
    EXPECT_NEAR(m.alpha, 0.5, 1e-7);
    EXPECT_NEAR(m.w1, 1.0, 1e-6);
    EXPECT_NEAR(m.w2, 0.5 / std::log(2.0), 1e-6);
    // both zero: u = 0, w = 1, colours add
    m = merge_coincident(0.0f, 0.0f);
    EXPECT_EQ(m.alpha, 0.0f);
    EXPECT_EQ(m.w1, 1.0f);
    EXPECT_EQ(m.w2, 1.0f);
}

TEST(MergeCoincident, ManyAgreesWithPairwise) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 0.999f);
    for (int t = 0; t < 200; ++t) {
        float a[2] = {u(rng), u(rng)};
        float w[2];
        float am = merge_coincident_weights(a, w);
        CoincidentMerge m = merge_coincident(a[0], a[1]);
        EXPECT_NEAR(am, m.alpha, 1e-6);
        EXPECT_NEAR(w[0], m.w1, 1e-5 * std::max(1.0f, m.w1));
        EXPECT_NEAR(w[1], m.w2, 1e-5 * std::max(1.0f, m.w2));
    }
    // three samples of 0.5: alpha = 1 - 0.5^3 = 0.875; w_k = (2 ln2) * 0.875 / (3 ln2) = 0.58333
    float a3[3] = {0.5f, 0.5f, 0.5f}, w3[3];
    EXPECT_NEAR(merge_coincident_weights(a3, w3), 0.875, 1e-7);
    for (float w : w3) EXPECT_NEAR(w, 2.0 * 0.875 / 3.0, 1e-6);
}

TEST(Tidy, ThreeOverlappingSamples) {
    // S0: volume [0,4) a 0.75 R 0.6; S1: volume [2,6) a 0.5 R 0.2; S2: point at 3, a 0.5 R 0.5.
    // Given out of order. Cuts at 0,2,3,4,6.
    DeepRows rows = make_row({{{2, 6, 0.5f, 0.2f, 11}, {3, 3, 0.5f, 0.5f, 12}, {0, 4, 0.75f, 0.6f, 10}}});
    EXPECT_FALSE(is_tidy(rows));
    DeepRows t = make_tidy(rows, 1);
    ASSERT_TRUE(is_tidy(t));
    ASSERT_EQ(t.total_samples(), 5u);
    // S0 quarter [2,3) or [3,4): a = 1 - 0.25^0.25 = 0.2928932, R = 0.6 * a/0.75 = 0.2343146
    // S1 quarter: a = 1 - 0.5^0.25 = 0.1591036, R = 0.2 * a/0.5 = 0.0636414
    // merged quarter: alpha = 1 - (1-0.2928932)(1-0.1591036) = 0.4053964;
    //   u1 = ln2/2 = 0.3465736, u2 = ln2/4 = 0.1732868, w = 0.4053964/0.5198604 = 0.7798179;
    //   R = w * (0.2343146 * u1/0.2928932 + 0.0636414 * u2/0.1591036)
    //     = 0.7798179 * (0.2772589 + 0.0693147) = 0.2702643
    const double qa = 0.4053964425, qr = 0.2702642950;
    struct E {
        float z, zb;
        double a, r;
        uint32_t id;
    } expect[5] = {
        {0, 2, 0.5, 0.4, 10},                            // S0 [0,2): 1 - 0.25^0.5, 0.6 * 0.5/0.75
        {2, 3, qa, qr, 10},                              // merged, id of the first (S0)
        {3, 3, 0.5, 0.5, 12},                            // the point, before the piece at 3
        {3, 4, qa, qr, 10},                              //
        {4, 6, 1 - std::sqrt(0.5), 0.2 * (1 - std::sqrt(0.5)) / 0.5, 11},  // S1 [4,6)
    };
    for (int i = 0; i < 5; ++i) {
        S s = sample(t, uint64_t(i));
        SCOPED_TRACE(i);
        EXPECT_EQ(s.z, expect[i].z);
        EXPECT_EQ(s.zback, expect[i].zb);
        EXPECT_NEAR(s.a, expect[i].a, 1e-6);
        EXPECT_NEAR(s.r, expect[i].r, 1e-6);
        EXPECT_EQ(s.id, expect[i].id);
    }
    // Whole pixel: A = 1 - 0.25 * 0.5 * 0.5 = 0.9375 (transmissions multiply, however cut).
    FlatImage f = flatten(t, t.region, nullptr, 1);
    EXPECT_NEAR(f.at(f.find("A"), 0, 0), 0.9375, 1e-6);
    EXPECT_NEAR(f.at(f.find("R"), 0, 0), 0.7343134, 1e-6);  // over of the 5 values above
}

TEST(Tidy, CoincidentPointsMerged) {
    // Two points at Z=5 (a 0.5, R 0.5 and a 0.5, R 0.1): alpha 0.75, R = 0.75*(0.5+0.1) = 0.45
    DeepRows rows = make_row({{{5, 5, 0.5f, 0.5f}, {5, 5, 0.5f, 0.1f}}, {{1, 0, 0.2f, 0.1f}}});
    EXPECT_FALSE(is_tidy(rows));
    DeepRows t = make_tidy(rows);
    ASSERT_EQ(t.total_samples(), 2u);
    EXPECT_NEAR(sample(t, 0).a, 0.75, 1e-6);
    EXPECT_NEAR(sample(t, 0).r, 0.45, 1e-6);
    // a point with ZBack < Z is a point: kept, with ZBack = Z
    EXPECT_EQ(sample(t, 1).z, 1.0f);
    EXPECT_EQ(sample(t, 1).zback, 1.0f);
}

TEST(Tidy, PointAtVolumeFrontAndBackIsTidy) {
    // A point at a volume's front comes before it; a point at its back is outside [Z, ZBack).
    EXPECT_TRUE(is_tidy(make_row({{{1, 1, 0.5f, 0}, {1, 2, 0.5f, 0}, {2, 2, 0.5f, 0}}})));
    EXPECT_FALSE(is_tidy(make_row({{{1, 2, 0.5f, 0}, {1, 1, 0.5f, 0}}})));  // not sorted
    EXPECT_FALSE(is_tidy(make_row({{{1, 3, 0.5f, 0}, {2, 2, 0.5f, 0}}})));  // point inside
    EXPECT_FALSE(is_tidy(make_row({{{1, 3, 0.5f, 0}, {2, 4, 0.5f, 0}}})));  // partial overlap
}

TEST(Sort, StableByZThenZBack) {
    DeepRows rows = make_row({{{3, 3, 0.1f, 1, 1}, {1, 2, 0.1f, 2, 2}, {1, 1, 0.1f, 3, 3},
                               {3, 3, 0.1f, 4, 4}},
                              {{1, 1, 0.1f, 0, 5}, {2, 2, 0.1f, 0, 6}}});
    EXPECT_EQ(sort_samples(rows, 1), 1u);  // only the first pixel needed it
    EXPECT_TRUE(rows.sorted);
    uint32_t ids[6];
    for (int i = 0; i < 6; ++i) ids[i] = sample(rows, uint64_t(i)).id;
    // (1,1) < (1,2) < (3,3)=(3,3) in input order
    EXPECT_EQ(ids[0], 3u);
    EXPECT_EQ(ids[1], 2u);
    EXPECT_EQ(ids[2], 1u);
    EXPECT_EQ(ids[3], 4u);
    EXPECT_EQ(ids[4], 5u);
    EXPECT_EQ(ids[5], 6u);
    EXPECT_EQ(sample(rows, 0).r, 3.0f);  // every channel moved together
    EXPECT_EQ(sort_samples(rows, 1), 0u);
}

TEST(Tidy, RandomPixelsAreTidyAndKeepTotalAlpha) {
    // Property: tidying never changes the total transmission prod(1 - a_i) of a pixel.
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<std::vector<S>> px(64);
    for (auto& p : px) {
        int n = int(rng() % 6);
        for (int i = 0; i < n; ++i) {
            float z = float(int(u(rng) * 8)) * 0.5f;  // coarse grid: many coincidences
            float zb = (rng() % 2) ? z : z + float(1 + rng() % 4) * 0.5f;
            p.push_back({z, zb, 0.9f * u(rng), u(rng)});
        }
    }
    DeepRows rows = make_row(px);
    DeepRows t1 = make_tidy(rows, 1), t2 = make_tidy(rows, 2);
    EXPECT_TRUE(is_tidy(t1));
    EXPECT_EQ(t1.offsets, t2.offsets);
    for (size_t c = 0; c < t1.channels.size(); ++c) {
        EXPECT_EQ(t1.channels[c].values, t2.channels[c].values);
        EXPECT_EQ(t1.channels[c].ids, t2.channels[c].ids);
    }
    for (size_t p = 0; p < px.size(); ++p) {
        double before = 1, after = 1;
        for (auto& s : px[p]) before *= 1.0 - s.a;
        for (uint64_t i = t1.offsets[p]; i < t1.offsets[p + 1]; ++i) after *= 1.0 - sample(t1, i).a;
        EXPECT_NEAR(before, after, 1e-5) << "pixel " << p;
    }
}

}  // namespace
}  // namespace multirig
