// The shared weight rule of blend hits (blend/view_weights.h, design.md 3.6), against values
// computed by hand from BlendGeometry's taps and weights: known_until per column, the weights left
// bit-exact where every weighted view knows the depth, renormalized over the views that know it
// otherwise, and the frame edge per slot.
#include "multirig/blend/view_weights.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "multirig/engines/slice_path.h"
#include "support/synthetic_deep.h"

namespace multirig {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(ViewWeights, KnownUntilIsTheBackOfAnOpaquePixelElseInfinity) {
    // Pixel 0: opaque point at 10 then a sample behind at 12; 1: half-transparent volume [5, 8);
    // 2: empty; 3: two half-transparent samples whose over is 0.75; 4: alpha 1 - 1e-7 (opaque).
    const DeepRows rows = test::make_deep_rows({0, 0, 5, 1}, {"R"}, true, [](int x, int, auto& px) {
        if (x == 0) {
            px.push_back({10.0f, 10.0f, 1.0f, {0.1f}});
            px.push_back({12.0f, 12.0f, 0.5f, {0.1f}});
        } else if (x == 1) {
            px.push_back({5.0f, 8.0f, 0.5f, {0.1f}});
        } else if (x == 3) {
            px.push_back({5.0f, 5.0f, 0.5f, {0.1f}});
            px.push_back({6.0f, 6.0f, 0.5f, {0.1f}});
        } else if (x == 4) {
            px.push_back({7.0f, 9.0f, 1.0f - 1e-7f, {0.1f}});
        }
    });
    std::vector<float> k;
    known_until_row(rows, 0, 5, k);
    EXPECT_EQ(k, (std::vector<float>{12.0f, kInf, kInf, kInf, 9.0f}));
}

struct Fixture {
    Camera cam;
    std::vector<Rig> rigs;
    BlendSettings b;
    Fixture() {
        cam.width = 64;
        cam.height = 1;
        cam.focal_px = 200;
        cam.cx = 32;
        cam.cy = 0.5;
        rigs = {Rig{"near", 0.2, 200 * 0.2 / 10}, Rig{"far", 4, 200 * 4.0 / 40}};
        b.start = 20;
        b.end = 60;
    }
};

TEST(ViewWeights, EveryViewKnowsTheDepthGivesBlendTimesSlotWeightExactly) {
    Fixture fx;
    const BlendGeometry g(fx.cam, fx.rigs[0], fx.rigs[1], fx.b);
    const RowKnowledge all{{nullptr, nullptr}, 64};
    for (double z : {20.0, 27.5, 40.0, 59.0})
        for (int side = 0; side < 2; ++side)
            for (int slot = 0; slot < 2; ++slot) {
                const BlendGeometry::Taps t = g.taps(side, Eye::Right, z);
                CastRayHit h;
                h.side = int16_t(side);
                h.slot = int16_t(slot);
                h.column = 32 + t.n + slot;  // the column the engines give ray 32's hit
                h.z0 = h.z1 = float(z);
                const HitWeight w =
                    hit_weight(g, Eye::Right, 32, h, PieceOpacity{1.0, INFINITY}, all);
                EXPECT_FALSE(w.reweighted);
                EXPECT_EQ(w.weight, g.weight(side, double(h.z0)) * (slot ? t.f : 1.0 - t.f));
            }
}

TEST(ViewWeights, ViewsThatDoNotKnowTheDepthLoseTheirWeightToTheOthers) {
    Fixture fx;
    const BlendGeometry g(fx.cam, fx.rigs[0], fx.rigs[1], fx.b);
    const float z = 40.0f;
    const auto taps = g.taps_both(Eye::Right, z);
    ASSERT_GT(taps[0].f, 0.05);  // both near slots carry weight
    // The near rig's slot-0 column is opaque in front of z (it saw something nearer): K = 0.
    std::vector<float> near_k(64, kInf), far_k(64, kInf);
    const int ray = 30, blocked = ray + taps[0].n;
    near_k[size_t(blocked)] = 30.0f;
    const RowKnowledge know{{near_k.data(), far_k.data()}, 64};
    double W[2][2];
    for (int side = 0; side < 2; ++side)
        for (int slot = 0; slot < 2; ++slot)
            W[side][slot] = g.weight(side, double(z)) *
                            (slot ? taps[size_t(side)].f : 1.0 - taps[size_t(side)].f);
    const double known = W[0][1] + W[1][0] + W[1][1];
    double sum = 0;
    for (int side = 0; side < 2; ++side)
        for (int slot = 0; slot < 2; ++slot) {
            if (side == 0 && slot == 0) continue;  // that view has no sample at z to weigh
            CastRayHit h;
            h.side = int16_t(side);
            h.slot = int16_t(slot);
            h.column = ray + taps[size_t(side)].n + slot;
            h.z0 = h.z1 = z;
            const HitWeight w =
                hit_weight(g, Eye::Right, ray, h, PieceOpacity{1.0, INFINITY}, know);
            EXPECT_TRUE(w.reweighted);
            EXPECT_NEAR(w.weight, W[side][slot] / known, 1e-15);
            sum += w.weight;
        }
    EXPECT_NEAR(sum, 1.0, 1e-15);  // renormalized: the knowing views carry the whole weight
    // Visibility off is the frame-edge rule alone: the same column knows (it is in the frame).
    CastRayHit h;
    h.side = 1;
    h.column = ray + taps[1].n;
    h.z0 = h.z1 = z;
    EXPECT_FALSE(hit_weight(g, Eye::Right, ray, h, PieceOpacity{1.0, INFINITY},
                            RowKnowledge{{nullptr, nullptr}, 64})
                     .reweighted);
    // ... and a slot whose column is outside the frame knows nothing: at the last ray, the
    // near slot-1 column is W when n = 0 (or beyond).
    const int last = 63 - taps[0].n;
    h.column = last + taps[1].n;
    const HitWeight edge = hit_weight(g, Eye::Right, last, h, PieceOpacity{1.0, INFINITY},
                                      RowKnowledge{{nullptr, nullptr}, 64});
    EXPECT_TRUE(edge.reweighted);
    EXPECT_NEAR(edge.weight, W[1][0] / (W[0][0] + W[1][0] + W[1][1]), 1e-15);
}

// The hit's own side reads the shift the engine chose (its column): a hit whose column says
// n - 1 where taps(z) says n (a float midpoint rounded across a crossing) keeps the slot weight
// of its column, continued across the crossing (f + 1, clamped), not the other side of it.
TEST(ViewWeights, TheHitsOwnSideReadsTheEnginesShift) {
    Fixture fx;
    const BlendGeometry g(fx.cam, fx.rigs[0], fx.rigs[1], fx.b);
    const float z = 40.0f;
    const auto taps = g.taps_both(Eye::Right, z);
    const RowKnowledge all{{nullptr, nullptr}, 64};
    CastRayHit h;
    h.side = 0;
    h.slot = 1;
    h.column = 30 + (taps[0].n - 1) + 1;  // slot 1 of shift n - 1: the column slot 0 reads at n
    h.z0 = h.z1 = z;
    const HitWeight w = hit_weight(g, Eye::Right, 30, h, PieceOpacity{1.0, INFINITY}, all);
    EXPECT_EQ(w.weight, g.weight(0, double(z)) * std::min(1.0, taps[0].f + 1.0));
}

// rays_knowing_blend flags a ray only where the full rule would reweight none of its hits: for
// every flagged ray, at depths across the whole blend (to float(zb)), every view's hit gets its own
// view's weight from hit_weight with the lookups, exactly what the flag gives without them. Linear
// and nearest taps; a column that knows all but float(zb) itself is not known to the blend's end.
TEST(ViewWeights, FlaggedRaysHaveNoHitReweighted) {
    Fixture fx;
    for (Resample resample : {Resample::Linear, Resample::Nearest}) {
        fx.b.resample = resample;
        const BlendGeometry g(fx.cam, fx.rigs[0], fx.rigs[1], fx.b);
        for (Eye e : {Eye::Left, Eye::Right}) {
            const SlicePath near(g, 0, e), far(g, 1, e);
            const int shifts[2][2] = {{near.min_shift(), near.max_shift()},
                                      {far.min_shift(), far.max_shift()}};
            // Opaque pixels: in front of the blend, inside it, just before float(zb), behind zb.
            std::vector<float> near_k(64, kInf), far_k(64, kInf);
            near_k[10] = 15.0f;
            far_k[20] = std::nextafter(float(g.zb()), 0.0f);
            far_k[40] = 45.0f;
            far_k[50] = 61.0f;
            const RowKnowledge know{{near_k.data(), far_k.data()}, 64};
            std::vector<char> flags;
            rays_knowing_blend(know, shifts, g.slots(), float(g.zb()), 64, flags);
            RowKnowledge flagged_know = know;
            flagged_know.knows_blend = flags.data();
            const int flagged = int(std::count(flags.begin(), flags.end(), 1));
            EXPECT_GT(flagged, 5);
            EXPECT_LT(flagged, 40);  // the frame edges and the three pixels opaque before zb
            EXPECT_EQ(flags[size_t(10 - near.min_shift())], 0);
            EXPECT_EQ(flags[size_t(20 - far.min_shift())], 0);
            for (int ray = 0; ray < 64; ++ray) {
                if (!flags[size_t(ray)]) continue;
                for (int k = 0; k <= 400; ++k) {
                    const float z =
                        k < 400 ? float(g.za() + (g.zb() - g.za()) * k / 400.0) : float(g.zb());
                    const auto taps = g.taps_both(e, z);
                    for (int side = 0; side < 2; ++side)
                        for (int slot = 0; slot < g.slots(); ++slot) {
                            CastRayHit h;
                            h.side = int16_t(side);
                            h.slot = int16_t(slot);
                            h.column = ray + taps[size_t(side)].n + slot;
                            h.z0 = h.z1 = z;
                            const PieceOpacity point{1.0, INFINITY};
                            const HitWeight full = hit_weight(g, e, ray, h, point, know);
                            const HitWeight fast = hit_weight(g, e, ray, h, point, flagged_know);
                            ASSERT_FALSE(full.reweighted) << ray << " " << z;
                            ASSERT_EQ(full.weight, fast.weight);
                        }
                }
            }
        }
    }
}

TEST(ViewWeights, TapsBothEqualsTapsOfEachSide) {
    Fixture fx;
    for (RayShape shape : {RayShape::Bezier, RayShape::Linear, RayShape::Hard}) {
        fx.b.shape = shape;
        const BlendGeometry g(fx.cam, fx.rigs[0], fx.rigs[1], fx.b);
        for (Eye e : {Eye::Left, Eye::Right})
            for (double z = 15; z < 65; z += 0.37) {
                const auto both = g.taps_both(e, z);
                for (int side = 0; side < 2; ++side) {
                    EXPECT_EQ(both[size_t(side)].n, g.taps(side, e, z).n);
                    EXPECT_EQ(both[size_t(side)].f, g.taps(side, e, z).f);
                }
            }
    }
}

}  // namespace
}  // namespace multirig
