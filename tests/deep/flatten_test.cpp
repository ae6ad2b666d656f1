// Flattening: "over" by hand, early exit, Z rule, split/flatten property, untidy == tidy.
#include "multirig/deep/flatten.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "multirig/deep/deep_merge.h"
#include "multirig/deep/deep_sample_rules.h"

namespace multirig {
namespace {

struct S {
    float z, zback, a, r;
};

DeepRows make_row(const std::vector<std::vector<S>>& pixels) {
    DeepRowsBuilder b(Bounds{0, 0, int(pixels.size()), 1},
                      {{"R", SampleType::Float}, {"A", SampleType::Float}, {"Z", SampleType::Float},
                       {"ZBack", SampleType::Float}});
    for (const auto& px : pixels) {
        for (const S& s : px) {
            size_t i = b.add_sample();
            b.set(0, i, s.r), b.set(1, i, s.a), b.set(2, i, s.z), b.set(3, i, s.zback);
        }
        b.end_pixel();
    }
    return std::move(b).finish();
}

TEST(Flatten, OverEarlyExitAndZ) {
    DeepRows rows = make_row({
        // over: A = 0.5 + 0.5*0.5 = 0.75; R = 0.2 + 0.5*0.4 = 0.4
        {{1, 1, 0.5f, 0.2f}, {2, 2, 0.5f, 0.4f}},
        // opaque first sample: early exit, the 2nd never read
        {{1, 1, 1.0f, 0.7f}, {2, 2, 0.5f, 0.4f}},
        // zero alpha first (emits 0.1): Z is the first non-zero alpha's depth, 3
        {{2, 2, 0.0f, 0.1f}, {3, 3, 0.5f, 0.2f}},
        // empty pixel
        {},
    });
    FlattenStats st;
    FlatImage f = flatten(rows, Bounds{0, 0, 4, 2}, &st, 1);
    EXPECT_EQ(f.display_window, (Bounds{0, 0, 4, 2}));
    EXPECT_EQ(f.data_window, rows.region);
    ASSERT_EQ(f.channels.size(), 3u);  // R, A, Z
    int R = f.find("R"), A = f.find("A"), Z = f.find("Z");
    EXPECT_FLOAT_EQ(f.at(A, 0, 0), 0.75f);
    EXPECT_FLOAT_EQ(f.at(R, 0, 0), 0.4f);
    EXPECT_EQ(f.at(Z, 0, 0), 1.0f);
    EXPECT_EQ(f.at(A, 1, 0), 1.0f);
    EXPECT_FLOAT_EQ(f.at(R, 1, 0), 0.7f);
    EXPECT_FLOAT_EQ(f.at(R, 2, 0), 0.1f + 0.2f);  // (1 - 0) * 0.2 behind a zero alpha
    EXPECT_EQ(f.at(Z, 2, 0), 3.0f);
    EXPECT_EQ(f.at(A, 3, 0), 0.0f);
    EXPECT_TRUE(std::isinf(f.at(Z, 3, 0)));
    EXPECT_EQ(st.pixels, 4u);
    EXPECT_EQ(st.early_exits, 1u);
    EXPECT_EQ(st.samples_read, 2u + 1u + 2u);
    EXPECT_FALSE(st.dropped_uint);
}

TEST(Flatten, SplitPiecesFlattenLikeTheWhole) {
    // Property: a volume sample cut into k pieces with cut_volume, flattened, equals the whole.
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<std::vector<S>> whole, pieces;
    for (int t = 0; t < 200; ++t) {
        float a = float(t == 0 ? 1.0 : t == 1 ? 0.0 : u(rng)), r = float(u(rng));
        double z0 = 1 + 10 * u(rng), z1 = z0 + 0.1 + 5 * u(rng);
        whole.push_back({{float(z0), float(z1), a, r}});
        int k = 1 + int(rng() % 7);
        std::vector<double> cuts{z0, z1};
        for (int i = 1; i < k; ++i) cuts.push_back(z0 + (z1 - z0) * u(rng));
        std::sort(cuts.begin(), cuts.end());
        std::vector<S> px;
        for (size_t i = 0; i + 1 < cuts.size(); ++i) {
            SamplePiece p = cut_volume(a, z0, z1, cuts[i], cuts[i + 1]);
            px.push_back({float(cuts[i]), float(cuts[i + 1]), p.alpha, r * p.colour_scale});
        }
        pieces.push_back(px);
    }
    DeepRows w = make_row(whole), p = make_row(pieces);
    FlatImage fw = flatten(w, w.region), fp = flatten(p, p.region);
    for (int x = 0; x < w.region.width(); ++x) {
        SCOPED_TRACE(x);
        EXPECT_NEAR(fw.at(fw.find("A"), x, 0), fp.at(fp.find("A"), x, 0), 1e-6);
        EXPECT_NEAR(fw.at(fw.find("R"), x, 0), fp.at(fp.find("R"), x, 0), 1e-6);
    }
}

TEST(Flatten, UntidyEqualsTidyAndThreadCountIrrelevant) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<std::vector<S>> px(300);
    for (auto& p : px)
        for (int i = int(rng() % 7); i > 0; --i) {
            float z = float(int(u(rng) * 10));
            p.push_back({z, (rng() % 3) ? z : z + float(1 + rng() % 3), u(rng), u(rng)});
        }
    DeepRows raw = make_row(px);
    DeepRows sorted = raw;
    sort_samples(sorted);
    DeepRows tidy = make_tidy(raw);
    FlatImage f_raw = flatten(raw, raw.region, nullptr, 1);
    FlatImage f_sorted = flatten(sorted, raw.region, nullptr, 2);
    FlatImage f_tidy = flatten(tidy, raw.region, nullptr, 2);
    for (size_t c = 0; c < f_raw.channels.size(); ++c) {
        EXPECT_EQ(f_raw.channels[c].values, f_sorted.channels[c].values);
        for (size_t i = 0; i < f_raw.channels[c].values.size(); ++i) {
            float a = f_raw.channels[c].values[i], b = f_tidy.channels[c].values[i];
            if (std::isinf(a) || std::isinf(b))  // Z of pixels without visible samples
                EXPECT_EQ(a, b);
            else
                EXPECT_NEAR(a, b, 1e-6);
        }
    }
    // Untidy-but-sorted compositing differs from tidy compositing for overlapping volumes
    // (so the on-the-fly tidy matters): two coincident volumes a 0.5 R 0.5 each.
    // over: R = 0.5 + 0.5*0.5 = 0.75; tidy merge: R = 0.75 * (0.5 + 0.5) = 0.75 ... equal here,
    // so use R 0.5 and R 0.1: over 0.5 + 0.05 = 0.55 vs merge 0.75 * 0.6 = 0.45.
    DeepRows two = make_row({{{1, 2, 0.5f, 0.5f}, {1, 2, 0.5f, 0.1f}}});
    FlatImage f2 = flatten(two, two.region);
    EXPECT_NEAR(f2.at(f2.find("R"), 0, 0), 0.45, 1e-6);
    EXPECT_NEAR(f2.at(f2.find("A"), 0, 0), 0.75, 1e-6);
}

TEST(Flatten, PassesEqualsFlattenOfMergedPasses) {
    // Two passes with overlapping volumes and coincident points in different pixels.
    DeepRows p1 = make_row({{{1, 3, 0.5f, 0.3f}, {5, 5, 0.4f, 0.2f}}, {{2, 2, 0.5f, 0.5f}}, {}});
    DeepRows p2 = make_row({{{2, 4, 0.6f, 0.1f}}, {{2, 2, 0.5f, 0.1f}}, {{1, 1, 1.0f, 0.9f}}});
    const DeepRows* passes[] = {&p1, &p2};
    FlatImage a = flatten_passes(passes, p1.region);
    FlatImage b = flatten(merge_passes(passes), p1.region);
    for (size_t c = 0; c < a.channels.size(); ++c)
        for (size_t i = 0; i < a.channels[c].values.size(); ++i)
            EXPECT_NEAR(a.channels[c].values[i], b.channels[c].values[i], 1e-6) << c << " " << i;
    // pixel 1: coincident points merged: A = 0.75, R = 0.75 * (0.5 + 0.1) = 0.45
    EXPECT_NEAR(a.at(a.find("R"), 1, 0), 0.45, 1e-6);
}

TEST(Flatten, IntoLargerImageWritesOnlyItsRows) {
    DeepRows rows = make_row({{{1, 1, 0.5f, 0.2f}}, {{1, 1, 0.25f, 0.1f}}});
    rows.region = Bounds{2, 3, 4, 4};  // the same pixels, placed at x 2..3, row 3
    FlatImage out = make_flat_image(Bounds{0, 0, 6, 6}, Bounds{1, 1, 5, 5},
                                    {{"R", SampleType::Half}, {"A", SampleType::Half},
                                     {"B", SampleType::Half}, {"Z", SampleType::Float}});
    for (auto& c : out.channels) std::fill(c.values.begin(), c.values.end(), -1.0f);
    flatten_into(rows, out);
    EXPECT_EQ(out.at(out.find("A"), 2, 3), 0.5f);
    EXPECT_EQ(out.at(out.find("R"), 3, 3), 0.1f);
    EXPECT_EQ(out.at(out.find("B"), 3, 3), 0.0f);  // not in the deep block
    EXPECT_EQ(out.at(out.find("A"), 1, 3), -1.0f);
    EXPECT_EQ(out.at(out.find("A"), 2, 2), -1.0f);
}

}  // namespace
}  // namespace multirig
