// Every engine takes exactly the reference engine's hits (design.md 4: "All engines must produce
// identical hit lists"), and composites to bit-identical images, on random disparity-consistent
// scenes: shapes linear/bezier/hard, random tension/ratio, W in [16, 96], point and volume
// samples, samples at the blend ends and frame edges, tidy and messy pixels, data windows
// narrower than the frame, samples outside [0, W), and every combination of resample (linear,
// nearest) and visibility (true, false) (design.md 3.6), in mix and paper alpha.
//
// Every engine of the registry but the reference is checked: adding an engine needs no line here.
#include <gtest/gtest.h>

#include <random>

#include "multirig/blend/blend_geometry.h"
#include "multirig/engines/engine.h"
#include "multirig/engines/slice_path.h"
#include "multirig/pipeline/compositor.h"
#include "support/synthetic_deep.h"

namespace multirig {
namespace {

// The registry's engines, the reference (the oracle) left out.
const std::vector<EngineKind> kEngines = [] {
    std::vector<EngineKind> kinds;
    for (const EngineEntry& e : engine_registry())
        if (e.kind != EngineKind::Reference) kinds.push_back(e.kind);
    return kinds;
}();

struct Case {
    test::SyntheticScene scene;
    std::vector<std::array<DeepRows, 2>> rows;  // per rig, per eye
};

// Records what Engine::slice_rays hands over: every ray's hits, how often each ray came, and
// whether the blocks came in increasing ray order.
struct RecordingSink final : RayBlockSink {
    std::vector<std::vector<CastRayHit>> hits;
    std::vector<int> times;
    int next = 0;
    bool in_order = true;

    explicit RecordingSink(int width) : hits(size_t(width)), times(size_t(width), 0) {}
    void rays(int first, int count, const std::vector<CastRayHit>* block) override {
        in_order = in_order && first >= next && count > 0 && first + count <= int(hits.size());
        next = first + count;
        for (int k = 0; k < count && in_order; ++k) {
            hits[size_t(first + k)] = block[k];
            ++times[size_t(first + k)];
        }
    }
};

Case random_case(uint64_t seed, int rig_count, int height) {
    std::mt19937_64 rng(seed);
    Case c;
    c.scene =
        test::random_scene(rng, 0, height, rig_count, seed % 2 ? AlphaMode::Mix : AlphaMode::Paper);
    // Every combination of the two options, in both alpha modes (seed % 2), over the seeds.
    for (BlendSettings& b : c.scene.blends) {
        b.resample = (seed / 2) % 2 ? Resample::Nearest : Resample::Linear;
        b.visibility = (seed / 4) % 2 == 0;
    }
    for (int k = 0; k < rig_count; ++k)
        c.rows.push_back({test::random_scene_rows(rng, c.scene, 0, height, seed % 3 == 0),
                          test::random_scene_rows(rng, c.scene, 0, height, seed % 3 == 0)});
    return c;
}

TEST(EngineEquivalence, HitListsEqualReference) {
    auto reference = make_engine(EngineKind::Reference);
    std::vector<std::vector<CastRayHit>> work;  // slice_rays' buffer, reused as the compositor does
    uint64_t total_hits = 0, volume_hits = 0, slices = 0;
    for (uint64_t seed = 1; seed <= 120; ++seed) {
        const Case c = random_case(seed, 2, 2);
        const BlendGeometry g(c.scene.camera, c.scene.rigs[0], c.scene.rigs[1], c.scene.blends[0]);
        const int W = c.scene.camera.width;
        std::mt19937_64 rng(seed * 7919);
        std::vector<char> active(static_cast<size_t>(W));
        for (auto& a : active) a = rng() % 8 != 0;  // some rays opaque before za
        // Half the seeds: a whole block of slice_rays (rays 8-15) and the ray after it opaque.
        if (seed % 2 == 0) std::fill(active.begin() + 8, active.begin() + std::min(W, 17), 0);
        for (int row = 0; row < 2; ++row)
            for (int e = 0; e < 2; ++e) {
                const SliceInputs in{&c.rows[0][size_t(e)], &c.rows[1][size_t(e)], row, eye_at(e)};
                std::vector<std::vector<CastRayHit>> want, got;
                EngineStats rs;
                reference->slice_hits(g, in, active, want, rs);
                ++slices;
                for (int i = 0; i < W; ++i) {
                    if (!active[size_t(i)]) {
                        EXPECT_TRUE(want[size_t(i)].empty());
                    }
                    total_hits += want[size_t(i)].size();
                    for (const auto& h : want[size_t(i)]) {
                        volume_hits += h.z0 != h.z1;
                        EXPECT_GE(h.column, 0);
                        EXPECT_LT(h.column, W);
                    }
                    EXPECT_TRUE(std::is_sorted(want[size_t(i)].begin(), want[size_t(i)].end(),
                                               canonical_less));
                }
                for (EngineKind k : kEngines) {
                    auto engine = make_engine(k);
                    EngineStats st;
                    engine->slice_hits(g, in, active, got, st);
                    ASSERT_EQ(got.size(), size_t(W));
                    EXPECT_EQ(st.rays, rs.rays);
                    for (int i = 0; i < W; ++i) {
                        if (got[size_t(i)] == want[size_t(i)]) continue;
                        std::string msg;
                        // Appended piece by piece: `" " + h.to_string()` trips GCC 12's false
                        // -Wrestrict inside libstdc++.
                        for (const auto& h : want[size_t(i)]) msg.append(" ").append(h.to_string());
                        msg += "\n got:";
                        for (const auto& h : got[size_t(i)]) msg.append(" ").append(h.to_string());
                        ADD_FAILURE()
                            << engine->name() << " seed " << seed << " row " << row << " eye " << e
                            << " ray " << i << " " << c.scene.to_string() << "\n want:" << msg;
                        return;
                    }
                    // The compositor's path: the same hits and counts, each active ray once.
                    RecordingSink sink(W);
                    EngineStats ss;
                    engine->slice_rays(g, in, active, work, sink, ss);
                    ASSERT_TRUE(sink.in_order) << engine->name() << " seed " << seed;
                    EXPECT_EQ(ss.rays, st.rays);
                    EXPECT_EQ(ss.hits, st.hits);
                    EXPECT_EQ(ss.volume_hits, st.volume_hits);
                    EXPECT_EQ(ss.deep_pixels_crossed, st.deep_pixels_crossed);
                    for (int i = 0; i < W; ++i) {
                        if (active[size_t(i)]) {
                            EXPECT_EQ(sink.times[size_t(i)], 1);
                        }
                        ASSERT_EQ(sink.hits[size_t(i)], want[size_t(i)])
                            << engine->name() << " seed " << seed << " row " << row << " eye " << e
                            << " ray " << i << " (slice_rays)";
                    }
                }
            }
    }
    // The scenes must actually exercise the engines.
    EXPECT_GT(total_hits, 10000u);
    EXPECT_GT(volume_hits, 1000u);
    EXPECT_EQ(slices, 480u);
}

// The fact the shared path rests on (slice_path.h): every ray's path is ray 0's shifted by i
// columns. Nearest taps: for every ray i, BlendGeometry's own column_crossings at s = i + 0.5 are
// the path's interior bounds (apart from the hard switch, which the path adds where the weights
// jump), and column_of(side, e, i + 0.5, z) == i + shift_at(z) on every segment and at every
// bound. Linear taps: taps(z).n is the segment's shift at depths through every segment, and
// changes across every interior bound that is not the hard switch.
TEST(EngineEquivalence, SlicePathIsEveryRaysPath) {
    for (uint64_t seed = 500; seed < 540; ++seed) {
        std::mt19937_64 rng(seed);
        test::SyntheticScene sc = test::random_scene(rng, 0, 2, 2);
        sc.blends[0].resample = Resample::Nearest;
        const BlendGeometry g(sc.camera, sc.rigs[0], sc.rigs[1], sc.blends[0]);
        for (int e = 0; e < 2; ++e)
            for (int side = 0; side < 2; ++side) {
                const SlicePath P(g, side, eye_at(e));
                const std::vector<double>& b = P.bounds();
                ASSERT_EQ(b.front(), g.za());
                ASSERT_EQ(b.back(), g.zb());
                std::vector<double> interior(b.begin() + 1, b.end() - 1), cross;
                if (g.spec().shape == RayShape::Hard) std::erase(interior, g.switch_depth());
                for (int i = 0; i < sc.camera.width; ++i) {
                    const double s = i + 0.5;
                    g.column_crossings(side, eye_at(e), s, g.za(), g.zb(), cross);
                    if (g.spec().shape == RayShape::Hard) std::erase(cross, g.switch_depth());
                    ASSERT_EQ(cross, interior) << seed << " " << i;
                    for (size_t j = 0; j < P.segments(); ++j) {
                        const double mid = 0.5 * (b[j] + b[j + 1]);
                        ASSERT_EQ(g.column_of(side, eye_at(e), s, mid), i + P.segment_shift(j));
                        ASSERT_EQ(g.column_of(side, eye_at(e), s, b[j]), i + P.bound_shift(j));
                        ASSERT_EQ(P.shift_at(b[j]), P.bound_shift(j));
                    }
                }
            }
        sc.blends[0].resample = Resample::Linear;
        const BlendGeometry lin(sc.camera, sc.rigs[0], sc.rigs[1], sc.blends[0]);
        for (int e = 0; e < 2; ++e)
            for (int side = 0; side < 2; ++side) {
                const SlicePath P(lin, side, eye_at(e));
                ASSERT_EQ(P.slots(), sc.blends[0].shape == RayShape::Hard ? 1 : 2);
                const std::vector<double>& b = P.bounds();
                for (size_t j = 0; j < P.segments(); ++j) {
                    for (double u : {0.01, 0.25, 0.5, 0.75, 0.99})
                        ASSERT_EQ(lin.taps(side, eye_at(e), b[j] + u * (b[j + 1] - b[j])).n,
                                  P.segment_shift(j))
                            << seed << " segment " << j;
                    if (j > 0 &&
                        !(lin.spec().shape == RayShape::Hard && b[j] == lin.switch_depth())) {
                        EXPECT_NE(P.segment_shift(j), P.segment_shift(j - 1)) << seed << " " << j;
                    }
                }
            }
    }
}

// Every engine composites bit for bit like the reference, with deep output (equivalent samples
// composited one by one) and with flat output alone (the intervals' totals, Compositor).
TEST(EngineEquivalence, CompositesBitIdentical) {
    for (uint64_t seed = 1000; seed < 1040; ++seed) {
        // Seed bit 3: random_case takes bits 0-2 for the alpha mode and the options, so that
        // both alpha modes meet both one and two blends.
        const int rig_count = 2 + int((seed / 8) % 2);
        const Case c = random_case(seed, rig_count, 3);
        std::vector<std::array<const DeepRows*, 2>> inputs;
        for (const auto& r : c.rows) inputs.push_back({&r[0], &r[1]});
        for (const bool deep : {true, false}) {
            CompositorOptions ro;
            ro.engine = EngineKind::Reference;
            ro.threads = 1;
            ro.parallax_channel = true;
            ro.deep_output = deep;
            const Compositor ref(c.scene.camera, c.scene.rigs, c.scene.blends, ro);
            std::array<Compositor::EyeRows, 2> want;
            CompositeStats ws;
            ref.composite_rows(inputs, 0, 3, want, ws);
            for (EngineKind k : kEngines) {
                CompositorOptions o = ro;
                o.engine = k;
                const Compositor comp(c.scene.camera, c.scene.rigs, c.scene.blends, o);
                std::array<Compositor::EyeRows, 2> got;
                CompositeStats gs;
                comp.composite_rows(inputs, 0, 3, got, gs);
                for (int e = 0; e < 2; ++e) {
                    const FlatImage &a = want[size_t(e)].flat, &b = got[size_t(e)].flat;
                    ASSERT_EQ(a.channels.size(), b.channels.size());
                    for (size_t ch = 0; ch < a.channels.size(); ++ch)
                        for (size_t p = 0; p < a.channels[ch].values.size(); ++p)
                            ASSERT_EQ(a.channels[ch].values[p], b.channels[ch].values[p])
                                << to_string(k) << " seed " << seed << " deep " << deep
                                << " channel " << a.channels[ch].spec.name << " pixel " << p;
                    if (!deep) continue;
                    const DeepRows &da = *want[size_t(e)].deep, &db = *got[size_t(e)].deep;
                    EXPECT_EQ(da.offsets, db.offsets);
                    for (size_t ch = 0; ch < da.channels.size(); ++ch)
                        EXPECT_EQ(da.channels[ch].values, db.channels[ch].values);
                }
                EXPECT_EQ(gs.rays, ws.rays);
                EXPECT_EQ(gs.engine.hits, ws.engine.hits);
                EXPECT_EQ(gs.rays_blend_empty, ws.rays_blend_empty);
                EXPECT_EQ(gs.samples_composited, ws.samples_composited);
            }
        }
    }
}

}  // namespace
}  // namespace multirig
