// The splat engine (design.md 4.4) against the reference engine and against geometry computed in
// the test: a volume sample crossing many rays is cut into pieces that tile it, each at the ray
// that ray_of names; dense (fog-like) and empty blends; frame edges.
#include "multirig/engines/engine_splat.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include "multirig/blend/blend_geometry.h"
#include "multirig/engines/engine.h"
#include "multirig/engines/slice_path.h"
#include "support/synthetic_deep.h"

namespace multirig {
namespace {

// W = 64, f = 200: rig 1 b = 0.2 zc = 10, rig 2 b = 4 zc = 40, blend [20, 60). Parallaxes
// p_1(20) = 200*0.2*(1/10 - 1/20) = 2.0 px and p_2(60) = 200*4*(1/40 - 1/60) = 6.67 px: consistent.
// Rig 2's own parallax at za is 200*4*(1/40 - 1/20) = -20 px, so its delta at za is
// (p_2 - p_c)/2 = (-20 - 2)/2 = -11 px in the right eye: the far rig's columns drift by 11 across
// the blend, and a sample spanning the blend is crossed by about 11 rays.
test::SyntheticScene wide_drift_scene(RayShape shape) {
    test::SyntheticScene s;
    s.camera.width = 64;
    s.camera.height = 1;
    s.camera.focal_px = 200;
    s.camera.cx = 32;
    s.camera.cy = 0.5;
    Rig a, b;
    a.name = "near";
    a.interaxial = 0.2;
    a.hit_px = 200 * 0.2 / 10;
    b.name = "far";
    b.interaxial = 4;
    b.hit_px = 200 * 4.0 / 40;
    s.rigs = {a, b};
    BlendSettings bs;
    bs.start = 20;
    bs.end = 60;
    bs.shape = shape;
    bs.resample = Resample::Nearest;  // the oracles below are the nearest rule's (ray_of)
    s.blends = {bs};
    return s;
}

void expect_same_as_reference(const BlendGeometry& g, const SliceInputs& in,
                              const std::vector<char>& active, const char* what) {
    auto ref = make_engine(EngineKind::Reference);
    auto march = make_engine(EngineKind::March);
    SplatEngine splat;
    std::vector<std::vector<CastRayHit>> want, got, marched;
    EngineStats rs, ss, ms;
    ref->slice_hits(g, in, active, want, rs);
    march->slice_hits(g, in, active, marched, ms);
    splat.slice_hits(g, in, active, got, ss);
    ASSERT_EQ(want, marched) << what;
    ASSERT_EQ(want, got) << what;
    EXPECT_EQ(ss.hits, rs.hits) << what;
    EXPECT_EQ(ss.rays, rs.rays) << what;
    EXPECT_EQ(ss.deep_pixels_crossed, rs.deep_pixels_crossed) << what;
    EXPECT_EQ(ss.intersection_tests, 0u) << what;
}

TEST(SplatEngine, VolumeSampleCrossingManyRaysIsCutIntoTilingPieces) {
    for (RayShape shape : {RayShape::Bezier, RayShape::Linear, RayShape::Hard}) {
        const test::SyntheticScene scene = wide_drift_scene(shape);
        const BlendGeometry g(scene.camera, scene.rigs[0], scene.rigs[1], scene.blends[0]);
        // One volume sample [10, 80) in column 40 of the far rig only (straddles both ends).
        const Bounds region{-3, 0, 67, 1};
        auto none = [](int, int, std::vector<test::SyntheticSample>&) {};
        auto one = [](int x, int, std::vector<test::SyntheticSample>& out) {
            if (x == 40) out.push_back({10.0f, 80.0f, 0.7f, {0.3f, 0.3f, 0.3f}});
        };
        const DeepRows near = test::make_deep_rows(region, {"R", "G", "B"}, true, none);
        const DeepRows far = test::make_deep_rows(region, {"R", "G", "B"}, true, one);
        const SliceInputs in{&near, &far, 0, Eye::Right};
        const std::vector<char> active(64, 1);
        expect_same_as_reference(g, in, active, to_string(shape));

        SplatEngine splat;
        std::vector<std::vector<CastRayHit>> hits;
        EngineStats st;
        splat.slice_hits(g, in, active, hits, st);
        // Pieces by depth: they tile the clipped sample [20, 60) in float, each at ray_of of its
        // midpoint, and column 40 everywhere.
        std::map<float, std::pair<float, int>> pieces;
        for (int i = 0; i < 64; ++i)
            for (const CastRayHit& h : hits[size_t(i)]) {
                EXPECT_EQ(h.side, 1);
                EXPECT_EQ(h.column, 40);
                EXPECT_LT(h.z0, h.z1);
                EXPECT_EQ(g.ray_of(1, Eye::Right, 40, 0.5 * (double(h.z0) + double(h.z1))), i);
                pieces[h.z0] = {h.z1, i};
            }
        ASSERT_FALSE(pieces.empty());
        EXPECT_EQ(pieces.begin()->first, 20.0f);
        float at = 20.0f;
        std::set<int> rays;
        for (const auto& [z0, p] : pieces) {
            EXPECT_EQ(z0, at);
            at = p.first;
            rays.insert(p.second);
        }
        EXPECT_EQ(at, 60.0f);
        // delta spans about 11 px: the sample meets many rays (hard: a jump, so at least 2).
        if (shape == RayShape::Hard)
            EXPECT_GE(rays.size(), 2u);
        else
            EXPECT_GE(rays.size(), 10u) << to_string(shape);
    }
}

TEST(SplatEngine, DenseFogEqualsReference) {
    for (uint64_t seed = 1; seed <= 12; ++seed) {
        std::mt19937_64 rng(seed);
        const test::SyntheticScene scene = test::random_scene(rng, 48, 1, 2);
        const BlendGeometry g(scene.camera, scene.rigs[0], scene.rigs[1], scene.blends[0]);
        const double za = scene.blends[0].start, zb = scene.blends[0].end;
        // Fog: stacked thin volume slabs through the whole blend in every pixel (20 per pixel),
        // plus point samples among them.
        auto fog = [&](int x, int, std::vector<test::SyntheticSample>& out) {
            const double step = (zb - za) * 1.2 / 20;
            for (int k = 0; k < 20; ++k) {
                const double z = za - 0.1 * (zb - za) + k * step + 0.01 * ((x * 7 + k) % 5);
                out.push_back({float(z), float(z + step), 0.05f, {0.02f, 0.02f, 0.02f}});
                if (k % 4 == 0) out.push_back({float(z + 0.3 * step), float(z + 0.3 * step), 0.2f,
                                               {0.1f, 0.1f, 0.1f}});
            }
        };
        const Bounds region{-3, 0, 51, 1};
        const DeepRows near = test::make_deep_rows(region, {"R", "G", "B"}, true, fog);
        const DeepRows far = test::make_deep_rows(region, {"R", "G", "B"}, true, fog);
        std::vector<char> active(48);
        for (auto& a : active) a = rng() % 5 != 0;
        for (int e = 0; e < 2; ++e)
            expect_same_as_reference(g, SliceInputs{&near, &far, 0, eye_at(e)}, active, "fog");
    }
}

TEST(SplatEngine, EmptyBlendGivesNoHits) {
    std::mt19937_64 rng(3);
    const test::SyntheticScene scene = test::random_scene(rng, 40, 1, 2);
    const BlendGeometry g(scene.camera, scene.rigs[0], scene.rigs[1], scene.blends[0]);
    const double za = scene.blends[0].start, zb = scene.blends[0].end;
    // In front of za (a volume ending exactly at za: [Z, ZBack) does not reach it) and at zb
    // (the interval is half-open: a point at zb belongs to the far segment).
    auto fill = [&](int, int, std::vector<test::SyntheticSample>& out) {
        out.push_back({float(za * 0.5), float(za), 0.5f, {0.1f, 0.1f, 0.1f}});
        out.push_back({float(zb), float(zb), 1.0f, {0.1f, 0.1f, 0.1f}});
    };
    const Bounds region{-3, 0, 43, 1};
    const DeepRows near = test::make_deep_rows(region, {"R", "G", "B"}, true, fill);
    const DeepRows far = test::make_deep_rows(region, {"R", "G", "B"}, true, fill);
    SplatEngine splat;
    std::vector<std::vector<CastRayHit>> hits;
    EngineStats st;
    const SliceInputs in{&near, &far, 0, Eye::Left};
    splat.slice_hits(g, in, std::vector<char>(40, 1), hits, st);
    EXPECT_EQ(st.hits, 0u);
    EXPECT_EQ(st.rays, 40u);
    for (const auto& h : hits) EXPECT_TRUE(h.empty());
    expect_same_as_reference(g, in, std::vector<char>(40, 1), "empty");
}

TEST(SplatEngine, FrameEdgesDropRaysOutsideAndSamplesOutside) {
    const test::SyntheticScene scene = wide_drift_scene(RayShape::Bezier);
    const BlendGeometry g(scene.camera, scene.rigs[0], scene.rigs[1], scene.blends[0]);
    // Point samples at za + 1 in the edge columns and outside the frame (x = -3..-1, 64..66).
    // Right eye, far rig: delta(za + 1) is about -10 px, so column c is taken by ray c + 10 - ...:
    // column 0's taker i = ray_of(1, R, 0, z) is far from 0; columns near W - 1 have takers >= W.
    const double z = 21;
    const Bounds region{-3, 0, 67, 1};
    auto edges = [&](int x, int, std::vector<test::SyntheticSample>& out) {
        if (x < 12 || x >= 52) out.push_back({float(z), float(z), 1.0f, {0.5f, 0.5f, 0.5f}});
    };
    const DeepRows near = test::make_deep_rows(region, {"R", "G", "B"}, false, edges);
    const DeepRows far = test::make_deep_rows(region, {"R", "G", "B"}, false, edges);
    const SliceInputs in{&near, &far, 0, Eye::Right};
    expect_same_as_reference(g, in, std::vector<char>(64, 1), "edges");
    SplatEngine splat;
    std::vector<std::vector<CastRayHit>> hits;
    EngineStats st;
    splat.slice_hits(g, in, std::vector<char>(64, 1), hits, st);
    // Oracle: each in-frame sample column c goes to i = ray_of(side, R, c, z) when 0 <= i < 64.
    size_t want = 0, dropped = 0;
    for (int side = 0; side < 2; ++side)
        for (int c = 0; c < 64; ++c) {
            if (!(c < 12 || c >= 52)) continue;
            const int i = g.ray_of(side, Eye::Right, c, z);
            if (i >= 0 && i < 64) {
                ++want;
                bool found = false;
                for (const CastRayHit& x : hits[size_t(i)])
                    found = found || (x.side == side && x.column == c);
                EXPECT_TRUE(found) << "side " << side << " column " << c << " ray " << i;
            } else {
                ++dropped;
            }
        }
    EXPECT_EQ(st.hits, want);
    EXPECT_GT(dropped, 0u);  // the far rig's drift pushes some takers out of the frame
    for (const auto& hs : hits)
        for (const CastRayHit& h : hs) EXPECT_TRUE(h.column >= 0 && h.column < 64);
}

// Linear taps (design.md 3.6): every point sample of column c at depth z in the blend is taken by
// exactly two rays, c - n through slot 0 and c - n - 1 through slot 1 (n = taps(z).n), those of
// them inside [0, W), and by no other; the reference engine takes the same.
TEST(SplatEngine, LinearTapsSendEachSampleToTwoRays) {
    test::SyntheticScene scene = wide_drift_scene(RayShape::Bezier);
    scene.blends[0].resample = Resample::Linear;
    const BlendGeometry g(scene.camera, scene.rigs[0], scene.rigs[1], scene.blends[0]);
    const Bounds region{-3, 0, 67, 1};
    const float depths[] = {20.0f, 27.3f, 41.9f, 59.9f};
    auto points = [&](int, int, std::vector<test::SyntheticSample>& out) {
        for (float z : depths) out.push_back({z, z, 0.5f, {0.2f, 0.2f, 0.2f}});
    };
    const DeepRows near = test::make_deep_rows(region, {"R", "G", "B"}, false, points);
    const DeepRows far = test::make_deep_rows(region, {"R", "G", "B"}, false, points);
    for (Eye e : {Eye::Left, Eye::Right}) {
        const SliceInputs in{&near, &far, 0, e};
        expect_same_as_reference(g, in, std::vector<char>(64, 1), "linear taps");
        SplatEngine splat;
        std::vector<std::vector<CastRayHit>> hits;
        EngineStats st;
        splat.slice_hits(g, in, std::vector<char>(64, 1), hits, st);
        // (side, column, depth index, slot) -> the ray that took it.
        std::map<std::tuple<int, int, int, int>, int> taken;
        for (int i = 0; i < 64; ++i)
            for (const CastRayHit& h : hits[size_t(i)]) {
                const int d =
                    int(std::find(std::begin(depths), std::end(depths), h.z0) - std::begin(depths));
                ASSERT_LT(d, 4);
                EXPECT_TRUE(taken.insert({{h.side, h.column, d, h.slot}, i}).second);
            }
        size_t want = 0;
        for (int side = 0; side < 2; ++side)
            for (int c = 0; c < 64; ++c)
                for (int d = 0; d < 4; ++d) {
                    const int n = g.taps(side, e, depths[d]).n;
                    for (int slot = 0; slot < 2; ++slot) {
                        const int i = c - n - slot;
                        const auto it = taken.find({side, c, d, slot});
                        if (i < 0 || i >= 64) {
                            EXPECT_EQ(it, taken.end());
                            continue;
                        }
                        ++want;
                        ASSERT_NE(it, taken.end()) << side << " " << c << " " << d << " " << slot;
                        EXPECT_EQ(it->second, i);
                    }
                }
        EXPECT_EQ(taken.size(), want);
        EXPECT_GT(want, 400u);
    }
}

// The compositor finds a piece's segment from the last one's (segment_near): from any hint, at
// and between every bound and outside the blend, it is segment_of's answer.
TEST(SlicePath, SegmentNearAnyHintIsSegmentOf) {
    test::SyntheticScene s = wide_drift_scene(RayShape::Bezier);
    s.blends[0].resample = Resample::Linear;
    const BlendGeometry g(s.camera, s.rigs[0], s.rigs[1], s.blends[0]);
    size_t segments = 0;
    for (Eye e : {Eye::Left, Eye::Right})
        for (int side = 0; side < 2; ++side) {
            const SlicePath P(g, side, e);
            const std::vector<double>& b = P.bounds();
            segments += P.segments();
            std::vector<double> depths = {b.front() - 1.0, b.back() + 1.0};
            for (size_t j = 0; j + 1 < b.size(); ++j)
                depths.insert(depths.end(), {b[j], std::nextafter(b[j], b[j + 1]),
                                             0.5 * (b[j] + b[j + 1]),
                                             std::nextafter(b[j + 1], b[j])});
            for (double z : depths)
                for (size_t hint = 0; hint <= P.segments() + 1; ++hint)
                    ASSERT_EQ(P.segment_near(z, hint), P.segment_of(z)) << z << " from " << hint;
        }
    EXPECT_GT(segments, 20u);  // the far rig drifts by 11 columns: many crossings
}

// `auto` is the measured rule (engine.h, docs/engines.md): the splat engine.
TEST(AutoEngine, ResolvesToTheMeasuredChoice) {
    EXPECT_STREQ(make_engine(EngineKind::Auto)->name(), to_string(EngineKind::Splat));
}

}  // namespace
}  // namespace multirig
