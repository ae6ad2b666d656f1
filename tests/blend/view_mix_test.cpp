// View mixing in a blend interval (design.md 3.3): the worked numbers of the design, the "over"
// equivalence of the deep equivalents, the depth-mismatch bound and single-rig fading.
// Values are hand-computed in the comments; tolerance 1e-3 where the design quotes 3 decimals,
// 1e-9 elsewhere (double accumulation of a handful of float values).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "multirig/blend/blend_geometry.h"
#include "multirig/blend/view_mix.h"

namespace multirig {
namespace {

// design.md 3.1's example rigs, blend [20, 60), linear weights: u = (z - 20)/40.
BlendGeometry design_geometry() {
    Camera cam;
    cam.width = 2048;
    cam.height = 858;
    cam.focal_px = 1800;
    cam.cx = 1024;
    cam.cy = 429;
    Rig r1{"near", 0.2, 1800 * 0.2 / 10};
    Rig r2{"far", 1.0, 1800 * 1.0 / 30};
    BlendSettings b;
    b.start = 20;
    b.end = 60;
    return BlendGeometry(cam, r1, r2, b);
}

struct Hit {
    int side;
    double z, alpha, colour;
};

// One colour channel; weights from the geometry (both rigs' curve points inside the frame).
RaySamples hits_of(const BlendGeometry& g, const std::vector<Hit>& hits) {
    RaySamples r;
    r.reset(1);
    for (const Hit& h : hits) {
        RaySample s;
        s.z = s.zback = float(h.z);
        s.alpha = float(h.alpha);
        s.side = int16_t(h.side);
        s.weight = g.weight(h.side, h.z);
        r.colour_of(r.push(s))[0] = float(h.colour);
    }
    return r;
}

// Depth order, the near rig first at one depth (the canonical order of hits).
void sort_by_depth(std::vector<Hit>& hs) {
    std::sort(hs.begin(), hs.end(),
              [](const Hit& x, const Hit& y) { return x.z != y.z ? x.z < y.z : x.side < y.side; });
}

// Plain front-to-back over, written out here as the oracle (no early exit).
std::pair<double, double> over(const RaySamples& s) {
    double A = 0, C = 0;
    for (size_t i = 0; i < s.size(); ++i) {
        C += (1 - A) * s.colour_of(i)[0];
        A += (1 - A) * s.samples[i].alpha;
    }
    return {A, C};
}

std::pair<double, double> composite(AlphaMode mode, const RaySamples& hits,
                                    IntervalTotals* totals = nullptr) {
    RaySamples out;
    out.reset(hits.colours);
    IntervalTotals t = mix_blend_interval(mode, hits, out);
    const auto r = over(out);
    EXPECT_NEAR(r.first, t.alpha, 1e-6);
    EXPECT_NEAR(r.second, t.colour[0], 1e-6);
    if (totals) *totals = t;
    return r;
}

TEST(ViewMix, GeometryWeightsAreTheText) {
    const BlendGeometry g = design_geometry();
    // The erratum: the near rig loses influence along z.
    EXPECT_DOUBLE_EQ(g.weight(0, 20), 1.0);
    EXPECT_DOUBLE_EQ(g.weight(1, 20), 0.0);
    EXPECT_DOUBLE_EQ(g.weight(0, 30), 0.75);
    EXPECT_DOUBLE_EQ(g.weight(1, 45), 0.625);
}

TEST(ViewMix, OpaqueGroundAtMidBlend) {
    const BlendGeometry g = design_geometry();
    // Both rigs see opaque ground at z = 40 (w = 1/2 each), colours 0.8 and 0.2.
    const RaySamples hits = hits_of(g, {{0, 40, 1, 0.8}, {1, 40, 1, 0.2}});
    // paper: 0.5 over 0.5 -> A = 0.75; C = 0.4 + 0.5 * 0.1 = 0.45 (the background shows).
    auto [Ap, Cp] = composite(AlphaMode::Paper, hits);
    EXPECT_NEAR(Ap, 0.750, 1e-3);
    EXPECT_NEAR(Cp, 0.450, 1e-3);
    // mix: dA = 0.5 + 0.5 * T_far(=1) * 1 = 1; C = 0.4 + 0.1 = 0.5.
    auto [Am, Cm] = composite(AlphaMode::Mix, hits);
    EXPECT_NEAR(Am, 1.000, 1e-3);
    EXPECT_NEAR(Cm, 0.500, 1e-3);
}

TEST(ViewMix, SackInFrontOfGround) {
    const BlendGeometry g = design_geometry();
    // Sack z 30 (u = 0.25), a 0.5, c 0.3; ground z 45 (u = 0.625), opaque, c 0.6; both rigs.
    // Canonical order: by depth, then side.
    const RaySamples hits =
        hits_of(g, {{0, 30, 0.5, 0.3}, {1, 30, 0.5, 0.3}, {0, 45, 1, 0.6}, {1, 45, 1, 0.6}});
    // Plain flatten of either rig: A = 1, C = 0.3 + 0.5 * 0.6 = 0.6.
    // mix: sack 0.375 + 0.125, ground 0.375*0.5 + 0.625*0.5 = 0.5 -> A = 1;
    //      C = 0.225 + 0.075 + 0.1125 + 0.1875 = 0.6.
    auto [Am, Cm] = composite(AlphaMode::Mix, hits);
    EXPECT_NEAR(Am, 1.0, 1e-9);
    EXPECT_NEAR(Cm, 0.6, 1e-6);
    // paper: over of alphas 0.375, 0.125, 0.375, 0.625 -> A = 0.872, C = 0.523.
    auto [Ap, Cp] = composite(AlphaMode::Paper, hits);
    EXPECT_NEAR(Ap, 0.872, 1e-3);
    EXPECT_NEAR(Cp, 0.523, 1e-3);
}

// The equivalents flatten with plain over to the mix definition, written here directly.
TEST(ViewMix, EquivalentsFlattenToTheDefinition) {
    const BlendGeometry g = design_geometry();
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> U(0, 1);
    for (int trial = 0; trial < 300; ++trial) {
        std::vector<Hit> hs;
        const int n = 1 + int(rng() % 8);
        for (int k = 0; k < n; ++k) {
            const double a = U(rng) < 0.2 ? 1.0 : U(rng);
            hs.push_back({int(rng() % 2), 20 + 40 * U(rng), a, a * U(rng)});
        }
        sort_by_depth(hs);
        const RaySamples hits = hits_of(g, hs);
        // Definition: dA = w T_k a, dC = w T_k c, T_k *= 1 - a, clamp so A <= 1.
        double T[2] = {1, 1}, A = 0, C = 0;
        for (size_t i = 0; i < hits.size(); ++i) {
            const auto& s = hits.samples[i];
            double dA = s.weight * T[s.side] * s.alpha, dC = s.weight * T[s.side] * hits.colour_of(i)[0];
            if (A + dA > 1) {
                dC *= (1 - A) / dA;
                dA = 1 - A;
            }
            A += dA;
            C += dC;
            T[s.side] *= 1 - s.alpha;
        }
        auto [Am, Cm] = composite(AlphaMode::Mix, hits);
        ASSERT_NEAR(Am, A, 1e-6) << trial;
        ASSERT_NEAR(Cm, C, 1e-6) << trial;
        ASSERT_LE(Am, 1 + 1e-6);
    }
}

// A depth mismatch dz between the two rigs' samples of one surface changes coverage by at most
// dz/(zb - za) (design.md 3.3).
TEST(ViewMix, DepthMismatchBound) {
    const BlendGeometry g = design_geometry();
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> U(0, 1);
    double worst = 0;
    for (int trial = 0; trial < 500; ++trial) {
        const double a = U(rng) < 0.3 ? 1.0 : U(rng);
        const double z = 20 + 40 * U(rng), dz = 5 * U(rng) * (U(rng) < 0.5 ? -1 : 1);
        const double z2 = std::clamp(z + dz, 20.0, 59.999);
        const auto same = composite(AlphaMode::Mix, hits_of(g, {{0, z, a, a}, {1, z, a, a}}));
        const RaySamples mism = z2 >= z ? hits_of(g, {{0, z, a, a}, {1, z2, a, a}})
                                        : hits_of(g, {{1, z2, a, a}, {0, z, a, a}});
        const auto m = composite(AlphaMode::Mix, mism);
        const double bound = std::abs(z2 - z) / 40;
        EXPECT_NEAR(same.first, a, 1e-6);
        EXPECT_LE(std::abs(m.first - same.first), bound + 1e-6) << a << " " << z << " " << z2;
        worst = std::max(worst, std::abs(m.first - same.first) / std::max(bound, 1e-12));
    }
    // The bound is reached (far sample in front of an opaque near one): 1 - u1 + u2.
    EXPECT_GT(worst, 0.99);
    const auto m = composite(AlphaMode::Mix, hits_of(g, {{1, 38, 1, 1}, {0, 42, 1, 1}}));
    EXPECT_NEAR(m.first, 1 - 4.0 / 40, 1e-6);
}

// An object only one rig's renders contain fades with that rig's weight, in both modes.
TEST(ViewMix, SingleRigObjectFades) {
    const BlendGeometry g = design_geometry();
    for (double z : {20.0, 30.0, 40.0, 55.0}) {
        for (AlphaMode mode : {AlphaMode::Mix, AlphaMode::Paper}) {
            const auto n = composite(mode, hits_of(g, {{0, z, 0.8, 0.4}}));
            EXPECT_NEAR(n.first, 0.8 * (1 - (z - 20) / 40), 1e-6);
            EXPECT_NEAR(n.second, 0.4 * (1 - (z - 20) / 40), 1e-6);
            const auto f = composite(mode, hits_of(g, {{1, z, 0.8, 0.4}}));
            EXPECT_NEAR(f.first, 0.8 * (z - 20) / 40, 1e-6);
        }
    }
}

// The compositor's way with one interval (deep output): hits mixed one at a time, each equivalent
// sample composited onto `acc` as it completes, stopping once `acc` is opaque. Returns the hits
// weighed (mixed), the stopping one included.
size_t composite_one_at_a_time(AlphaMode mode, const RaySamples& hits, OverAccumulator& acc) {
    IntervalMixer mixer;
    mixer.reset(mode, hits.colours);
    size_t weighed = 0;
    for (size_t i = 0; i < hits.size() && !acc.opaque(); ++i) {
        weighed = i + 1;
        if (mixer.add(hits.samples[i], hits.colour_of(i)))
            acc.add(mixer.ready(), mixer.ready_colour());
    }
    if (!acc.opaque() && mixer.finish()) acc.add(mixer.ready(), mixer.ready_colour());
    return weighed;
}

// The compositor mixes one hit at a time (IntervalMixer) and stops once the ray is opaque. That
// must composite exactly (bit for bit) what the whole list's equivalents composite, and hits at
// one depth (both rigs' samples of one surface) must still give one equivalent sample.
TEST(ViewMix, OneHitAtATimeStoppingAtOpacityIsTheWholeList) {
    const BlendGeometry g = design_geometry();
    std::mt19937_64 rng(23);
    std::uniform_real_distribution<double> U(0, 1);
    int stopped_early = 0;
    for (int trial = 0; trial < 400; ++trial) {
        std::vector<Hit> hs;
        const int n = 2 + int(rng() % 10);
        for (int k = 0; k < n; ++k) {
            const double a = U(rng) < 0.3 ? 1.0 : U(rng);
            // Depths on a coarse grid, so that some hits share a depth.
            hs.push_back({int(rng() % 2), 20 + 4 * double(rng() % 10), a, a * U(rng)});
        }
        sort_by_depth(hs);
        const RaySamples hits = hits_of(g, hs);
        for (AlphaMode mode : {AlphaMode::Mix, AlphaMode::Paper}) {
            RaySamples list;
            list.reset(1);
            mix_blend_interval(mode, hits, list);
            for (size_t q = 1; q < list.size(); ++q)  // one equivalent per depth
                ASSERT_FALSE(list.samples[q].z == list.samples[q - 1].z) << trial;
            OverAccumulator whole;
            whole.reset(1);
            whole.add_all(list);

            OverAccumulator acc;
            acc.reset(1);
            const size_t taken = composite_one_at_a_time(mode, hits, acc);
            stopped_early += taken < hits.size() ? 1 : 0;
            ASSERT_EQ(acc.alpha, whole.alpha) << trial;
            ASSERT_EQ(acc.colour[0], whole.colour[0]) << trial;
            ASSERT_EQ(acc.taken, whole.taken) << trial;
        }
    }
    EXPECT_GT(stopped_early, 20);  // the stop itself was exercised (45 of 800 runs)
}

// add_to_totals (flat output) against add() with "over" of each equivalent sample behind a front
// (the deep path), hit by hit: the same hits weighed before the stop, the same samples counted,
// the same Z; A and C within 1e-6 (float equivalent samples against double totals). Exact stop
// equality assumes no ray ends within ~1e-7 of the threshold (none of these do).
TEST(ViewMix, TotalsStopWhereTheEquivalentSamplesStop) {
    const BlendGeometry g = design_geometry();
    std::mt19937_64 rng(29);
    std::uniform_real_distribution<double> U(0, 1);
    int stopped_early = 0, late_first = 0;
    for (int trial = 0; trial < 600; ++trial) {
        std::vector<Hit> hs;
        const int n = 2 + int(rng() % 12);
        for (int k = 0; k < n; ++k) {
            // Opaque, nearly opaque, empty (alpha 0, colour: emission) or partial. In mix mode
            // an interval whose alpha reaches 1 takes no more hits, so the stop needs a front
            // and an interval short of 1 by less than the threshold: nearly opaque hits.
            const double r = U(rng);
            const double a = r < 0.15 ? 1.0 : r < 0.4 ? 1.0 - 1e-6 : r < 0.5 ? 0.0 : U(rng);
            hs.push_back({int(rng() % 2), 20 + 4 * double(rng() % 10), a, U(rng) * (a + 0.1)});
        }
        sort_by_depth(hs);
        const RaySamples hits = hits_of(g, hs);
        OverAccumulator front;  // what the front segment left
        front.reset(1);
        if (trial % 3 != 0) {
            RaySample f;
            f.z = f.zback = 10.0f;
            f.alpha = float(0.9 * U(rng));
            const float c = float(U(rng));
            front.add(f, &c);
        }

        OverAccumulator samples = front;
        const size_t weighed = composite_one_at_a_time(AlphaMode::Mix, hits, samples);

        OverAccumulator totals = front;
        IntervalMixer tmixer;
        tmixer.reset(AlphaMode::Mix, 1);
        size_t tweighed = 0;
        uint64_t opened = 0;
        for (size_t i = 0; i < hits.size(); ++i) {
            tweighed = i + 1;
            const IntervalMixer::TotalsStep t =
                tmixer.add_to_totals(hits.samples[i], hits.colour_of(i), front);
            if (t.stopped) break;
            opened += t.opens ? 1 : 0;
            if (!totals.has_first && t.shows()) {
                totals.has_first = true;
                totals.first_z = hits.samples[i].z;
                late_first += front.has_first ? 0 : 1;
            }
        }
        totals.add_interval(tmixer.totals(), opened);

        stopped_early += weighed < hits.size() ? 1 : 0;
        ASSERT_EQ(tweighed, weighed) << trial;
        ASSERT_EQ(totals.taken, samples.taken) << trial;
        ASSERT_EQ(totals.has_first, samples.has_first) << trial;
        ASSERT_EQ(totals.first_z, samples.first_z) << trial;
        ASSERT_NEAR(totals.alpha, samples.alpha, 1e-6) << trial;
        ASSERT_NEAR(totals.colour[0], samples.colour[0], 1e-6) << trial;
    }
    EXPECT_GT(stopped_early, 30);  // the stop was exercised (46 of 600 runs)
    EXPECT_GT(late_first, 30);     // and Z found inside the interval (200)
}

TEST(ViewMix, OverAccumulatorStopsAtOpacity) {
    RaySamples s;
    s.reset(1);
    RaySample a;
    a.alpha = 1.0f;
    a.z = 5;
    s.colour_of(s.push(a))[0] = 0.5f;
    a.z = 6;
    s.colour_of(s.push(a))[0] = 1.0f;
    OverAccumulator acc;
    acc.reset(1);
    EXPECT_EQ(acc.add_all(s), 1u);
    EXPECT_TRUE(acc.opaque());
    EXPECT_EQ(acc.colour[0], 0.5);
    EXPECT_EQ(acc.first_z, 5.0f);
}

}  // namespace
}  // namespace multirig
