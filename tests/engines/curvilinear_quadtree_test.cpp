// The curvilinear quadtree (design.md 4.3): conservative emptiness against a brute-force oracle
// (the reference engine's hits mapped to (s, t)), tiling and links, max_depth, the one-column rule
// (hand-counted leaves), and the quadtree engine's hits for every depth 1..8.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "multirig/blend/blend_geometry.h"
#include "multirig/engines/curvilinear_quadtree.h"
#include "multirig/engines/engine.h"
#include "multirig/engines/engine_quadtree.h"
#include "multirig/base/error.h"
#include "support/synthetic_deep.h"

namespace multirig {
namespace {

struct Slice {
    test::SyntheticScene scene;
    std::array<DeepRows, 2> near, far;  // per eye
};

// Sparse inputs (mean_samples 0.4 per pixel), so that many cells are empty and the emptiness
// test actually decides something.
Slice random_slice(uint64_t seed, double mean_samples) {
    std::mt19937_64 rng(seed);
    Slice c;
    c.scene = test::random_scene(rng, 0, 1, 2);
    for (int e = 0; e < 2; ++e) {
        c.near[size_t(e)] = test::random_scene_rows(rng, c.scene, 0, 1, seed % 2 == 0, mean_samples);
        c.far[size_t(e)] = test::random_scene_rows(rng, c.scene, 0, 1, seed % 2 == 0, mean_samples);
    }
    return c;
}

// Every leaf containing (ray i, t) in its closed t range.
std::vector<const QuadtreeLeaf*> leaves_containing(const CurvilinearQuadtree& tree, int i,
                                                   double t) {
    std::vector<const QuadtreeLeaf*> out;
    for (const QuadtreeLeaf& l : tree.leaves())
        if (i >= l.s0 && i < l.s1 && t >= l.t0 && t <= l.t1) out.push_back(&l);
    return out;
}

TEST(CurvilinearQuadtree, EmptinessIsConservative) {
    auto reference = make_engine(EngineKind::Reference);
    uint64_t checked = 0, empty_leaves = 0, leaves = 0;
    for (uint64_t seed = 1; seed <= 60; ++seed) {
        const Slice c = random_slice(seed, seed % 3 == 0 ? 2.0 : 0.4);
        const BlendGeometry g(c.scene.camera, c.scene.rigs[0], c.scene.rigs[1], c.scene.blends[0]);
        const int W = c.scene.camera.width;
        const std::vector<char> active(size_t(W), 1);
        for (int e = 0; e < 2; ++e) {
            const SliceInputs in{&c.near[size_t(e)], &c.far[size_t(e)], 0, eye_at(e)};
            CurvilinearQuadtree tree;
            tree.build(g, in, 7);
            leaves += tree.leaves().size();
            for (const auto& l : tree.leaves()) empty_leaves += l.empty;
            std::vector<std::vector<CastRayHit>> hits;
            EngineStats st;
            reference->slice_hits(g, in, active, hits, st);
            for (int i = 0; i < W; ++i)
                for (const CastRayHit& h : hits[size_t(i)]) {
                    // The hit's depths: a point's depth; a piece's ends and midpoint.
                    std::vector<double> zs{h.z0};
                    if (h.z1 > h.z0) {
                        zs.push_back(0.5 * (double(h.z0) + double(h.z1)));
                        zs.push_back(std::nextafter(h.z1, h.z0));
                    }
                    for (double z : zs) {
                        const double t = g.t_at(z);
                        const auto ls = leaves_containing(tree, i, t);
                        ASSERT_FALSE(ls.empty()) << "no leaf holds ray " << i << " t " << t;
                        for (const QuadtreeLeaf* l : ls) {
                            ++checked;
                            ASSERT_FALSE(l->empty)
                                << "seed " << seed << " eye " << e << " ray " << i << " hit "
                                << h.to_string() << " lies in an empty leaf [" << l->s0 << ","
                                << l->s1 << ")x[" << l->t0 << "," << l->t1 << "] "
                                << c.scene.to_string();
                        }
                    }
                }
        }
    }
    // Not vacuous: many hits checked, and the trees did mark space empty.
    EXPECT_GT(checked, 5000u);
    EXPECT_GT(empty_leaves, leaves / 10);
}

TEST(CurvilinearQuadtree, LeavesTileTheSpaceAndLinksFollowRays) {
    for (uint64_t seed = 100; seed < 130; ++seed) {
        const Slice c = random_slice(seed, 1.0);
        const BlendGeometry g(c.scene.camera, c.scene.rigs[0], c.scene.rigs[1], c.scene.blends[0]);
        const int W = c.scene.camera.width;
        for (int depth : {1, 3, 7}) {
            CurvilinearQuadtree tree;
            tree.build(g, SliceInputs{&c.near[0], &c.far[0], 0, Eye::Left}, depth);
            const auto& L = tree.leaves();
            // Area: dyadic t extents and integer s widths sum exactly.
            double area = 0;
            for (const QuadtreeLeaf& l : L) {
                ASSERT_LT(l.s0, l.s1);
                ASSERT_LT(l.t0, l.t1);
                ASSERT_LE(l.depth, depth);  // max_depth respected
                EXPECT_EQ(l.t1 - l.t0, std::ldexp(1.0, -(l.depth - 1)));
                area += double(l.s1 - l.s0) * (l.t1 - l.t0);
            }
            EXPECT_EQ(area, double(W));
            // First row: sorted by s, partitions [0, W).
            int s = 0;
            for (uint32_t k : tree.first_row()) {
                EXPECT_EQ(L[k].s0, s);
                EXPECT_EQ(L[k].t0, 0.0);
                s = L[k].s1;
            }
            EXPECT_EQ(s, W);
            // Each ray's walk covers [0, 1] contiguously through leaves holding the ray; with the
            // area above this rules out gaps and overlaps. Every leaf is reached by some ray.
            std::vector<char> reached(L.size(), 0);
            for (int i = 0; i < W; ++i) {
                double t = 0;
                uint32_t k = tree.seed(i);
                ASSERT_NE(k, CurvilinearQuadtree::kNone);
                for (; k != CurvilinearQuadtree::kNone; k = tree.next(k, i)) {
                    EXPECT_EQ(L[k].t0, t);
                    EXPECT_TRUE(i >= L[k].s0 && i < L[k].s1);
                    reached[k] = 1;
                    t = L[k].t1;
                }
                EXPECT_EQ(t, 1.0);
            }
            for (char r : reached) EXPECT_TRUE(r);
            // Links point exactly to the leaves touching the far edge and sharing some s.
            for (const QuadtreeLeaf& l : L) {
                size_t want = 0;
                for (const QuadtreeLeaf& n : L)
                    want += n.t0 == l.t1 && n.s0 < l.s1 && n.s1 > l.s0;
                EXPECT_EQ(size_t(l.link_end - l.link_begin), want);
            }
        }
    }
}

// A fog filling the whole blend in every column of both rigs: every cell is non-empty, so the tree
// is complete and its leaf count follows from the splitting rule alone.
TEST(CurvilinearQuadtree, OneColumnCellsSplitInTOnly) {
    std::mt19937_64 rng(5);
    test::SyntheticScene scene = test::random_scene(rng, 3, 1, 2);
    const double za = scene.blends[0].start, zb = scene.blends[0].end;
    auto fog = [&](int, int, std::vector<test::SyntheticSample>& out) {
        out.push_back({float(za * 0.5), float(zb * 2), 0.1f, {0.1f, 0.1f, 0.1f}});
    };
    const Bounds region{-3, 0, 6, 1};
    const DeepRows near = test::make_deep_rows(region, {"R", "G", "B"}, true, fog);
    const DeepRows far = test::make_deep_rows(region, {"R", "G", "B"}, true, fog);
    const BlendGeometry g(scene.camera, scene.rigs[0], scene.rigs[1], scene.blends[0]);
    // Hand count for W = 3: root [0,3) splits at sm = 1 into widths 1 and 2; width 2 splits into
    // 1 and 1; width 1 splits in t only (2 children). N(w, d) leaves below a cell of width w at
    // depth d, with max depth D: N(., D) = 1, N(1, d) = 2 N(1, d+1), N(w, d) = 2 N(w/2) + 2 N(w-w/2).
    // D = 1: 1. D = 2: 4 (2 of width 1, 2 of width 2). D = 3: 2*2 + 2*(2+2) = 12.
    // D = 4: N(1,2) = 4, N(2,2) = 2 N(1,3) + 2 N(1,3) = 8: 2*4 + 2*8 = 24.
    const std::array<size_t, 5> want{0, 1, 4, 12, 24};
    for (int D = 1; D <= 4; ++D) {
        CurvilinearQuadtree tree;
        tree.build(g, SliceInputs{&near, &far, 0, Eye::Right}, D);
        EXPECT_EQ(tree.leaves().size(), want[size_t(D)]) << "max_depth " << D;
        for (const QuadtreeLeaf& l : tree.leaves()) {
            EXPECT_FALSE(l.empty);
            EXPECT_EQ(l.depth, D);  // complete tree: every leaf at max depth
            EXPECT_GE(l.s1 - l.s0, 1);
        }
    }
    // Depth 6 on W = 3: one-column leaves keep splitting in t, so t extents reach 2^-5 with s
    // widths 1 (never 0), and there are 3 columns x 32 t-rows = 96 leaves.
    CurvilinearQuadtree tree;
    tree.build(g, SliceInputs{&near, &far, 0, Eye::Right}, 6);
    EXPECT_EQ(tree.leaves().size(), 96u);
    for (const QuadtreeLeaf& l : tree.leaves()) EXPECT_EQ(l.s1 - l.s0, 1);
}

TEST(CurvilinearQuadtree, EmptyBlendIsOneEmptyLeafAndNoTests) {
    std::mt19937_64 rng(9);
    test::SyntheticScene scene = test::random_scene(rng, 64, 1, 2);
    const double za = scene.blends[0].start, zb = scene.blends[0].end;
    // Samples in front of za and behind zb only (a volume ending well before za too).
    auto fill = [&](int, int, std::vector<test::SyntheticSample>& out) {
        out.push_back({float(za * 0.5), float(za * 0.5), 0.5f, {0.2f, 0.2f, 0.2f}});
        out.push_back({float(za * 0.2), float(za * 0.6), 0.5f, {0.2f, 0.2f, 0.2f}});
        out.push_back({float(zb * 1.5), float(zb * 1.5), 1.0f, {0.2f, 0.2f, 0.2f}});
    };
    const Bounds region{-3, 0, 67, 1};
    const DeepRows near = test::make_deep_rows(region, {"R", "G", "B"}, true, fill);
    const DeepRows far = test::make_deep_rows(region, {"R", "G", "B"}, true, fill);
    const BlendGeometry g(scene.camera, scene.rigs[0], scene.rigs[1], scene.blends[0]);
    const SliceInputs in{&near, &far, 0, Eye::Left};
    CurvilinearQuadtree tree;
    tree.build(g, in, 7);
    ASSERT_EQ(tree.leaves().size(), 1u);  // the paper's "minimum depth, i.e. 1"
    EXPECT_TRUE(tree.leaves()[0].empty);
    QuadtreeEngine engine(7);
    std::vector<std::vector<CastRayHit>> hits;
    EngineStats st;
    engine.slice_hits(g, in, std::vector<char>(64, 1), hits, st);
    EXPECT_EQ(st.rays, 64u);
    EXPECT_EQ(st.intersection_tests, 0u);
    EXPECT_EQ(st.hits, 0u);
    EXPECT_GT(st.deep_pixels_crossed, 0u);  // the curves do cross pixels, all of them empty
    const QuadtreeStats& t = st.quadtree;
    EXPECT_EQ(t.trees, 1u);
    EXPECT_EQ(t.leaves, 1u);
    EXPECT_EQ(t.empty_leaves, 1u);
    ASSERT_EQ(t.depth_histogram.size(), 8u);
    EXPECT_EQ(t.depth_histogram[1], 1u);
}

TEST(QuadtreeEngine, EveryDepthGivesTheReferenceHits) {
    auto reference = make_engine(EngineKind::Reference);
    uint64_t hits_seen = 0;
    for (uint64_t seed = 200; seed < 230; ++seed) {
        const Slice c = random_slice(seed, 2.0);
        const BlendGeometry g(c.scene.camera, c.scene.rigs[0], c.scene.rigs[1], c.scene.blends[0]);
        const int W = c.scene.camera.width;
        std::mt19937_64 rng(seed);
        std::vector<char> active(static_cast<size_t>(W));
        for (auto& a : active) a = rng() % 4 != 0;
        for (int e = 0; e < 2; ++e) {
            const SliceInputs in{&c.near[size_t(e)], &c.far[size_t(e)], 0, eye_at(e)};
            std::vector<std::vector<CastRayHit>> want, got;
            EngineStats rs;
            reference->slice_hits(g, in, active, want, rs);
            for (const auto& h : want) hits_seen += h.size();
            for (int depth = 1; depth <= 8; ++depth) {
                EngineOptions o;
                o.quadtree_depth = depth;
                auto q = make_engine(EngineKind::Quadtree, o);
                EngineStats st;
                q->slice_hits(g, in, active, got, st);
                ASSERT_EQ(got, want) << "depth " << depth << " seed " << seed;
                EXPECT_EQ(st.hits, rs.hits);
                EXPECT_EQ(st.deep_pixels_crossed, rs.deep_pixels_crossed);
                // Explicit tests: never more than the march's (all crossings of the path).
                EXPECT_LE(st.intersection_tests, rs.intersection_tests);
            }
        }
    }
    EXPECT_GT(hits_seen, 2000u);
}

TEST(QuadtreeEngine, RejectsBadDepth) {
    EngineOptions o;
    o.quadtree_depth = 0;
    EXPECT_THROW(make_engine(EngineKind::Quadtree, o), Error);
}

}  // namespace
}  // namespace multirig
