// The compositor end to end on synthetic deep rows (design.md 3, 3.3, 3.5).
#include "multirig/pipeline/compositor.h"

#include <gtest/gtest.h>

#include <random>

#include "multirig/base/error.h"
#include "multirig/blend/view_weights.h"
#include "multirig/deep/deep_sample_rules.h"
#include "support/synthetic_deep.h"

namespace multirig {
namespace {

using Inputs = std::vector<std::array<const DeepRows*, 2>>;
const std::vector<EngineKind> kEngines = {EngineKind::Reference, EngineKind::March};

// Plain front-to-back flatten of one deep pixel, whole samples in stored order, no early exit:
// the oracle (written here independently of view_mix.h).
void flatten_pixel(const DeepRows& r, int x, int y, const std::string& channel, double& C,
                   double& A) {
    const int c = r.find(channel), a = r.alpha_channel();
    C = A = 0;
    const size_t p = r.pixel_index(x, y);
    for (uint64_t k = r.offsets[p]; k < r.offsets[p + 1]; ++k) {
        C += (1 - A) * (c >= 0 ? r.channels[size_t(c)].values[k] : 0.0f);
        A += (1 - A) * r.channels[size_t(a)].values[k];
    }
}

std::array<Compositor::EyeRows, 2> run(const Compositor& comp, const Inputs& in, int y0, int y1,
                                       CompositeStats* stats = nullptr) {
    std::array<Compositor::EyeRows, 2> out;
    CompositeStats st;
    comp.composite_rows(in, y0, y1, out, st);
    if (stats) *stats = st;
    return out;
}

Camera small_camera(int W, int H) {
    Camera c;
    c.width = W;
    c.height = H;
    c.focal_px = 1.2 * W;
    c.cx = W / 2.0;
    c.cy = H / 2.0;
    return c;
}

// Rig 2 identical to rig 1 (same rows, b, h): mix equals the plain flatten of rig 1, in every row
// and eye, with every engine and shape, and every combination of resample and visibility. Tolerance
// 2e-6: float colour/alpha per sample, volume samples cut at za, zb (1 - (1-a)^x pieces recombine
// to a up to float rounding) and the early exit at A >= 1 - 1e-6.
TEST(Compositor, IdenticalRigsGiveThePlainFlatten) {
    for (uint64_t seed = 1; seed <= 12; ++seed) {
        std::mt19937_64 rng(seed);
        const int rig_count = 2 + int(seed % 2);  // one or two blends
        test::SyntheticScene sc = test::random_scene(rng, 0, 3, rig_count);
        for (int k = 1; k < rig_count; ++k) {
            sc.rigs[size_t(k)] = sc.rigs[0];
            sc.rigs[size_t(k)].name = "copy" + std::to_string(k);
        }
        sc.blends[0].shape = seed % 3 == 0   ? RayShape::Linear
                             : seed % 3 == 1 ? RayShape::Bezier
                                             : RayShape::Hard;
        const int W = sc.camera.width;
        const std::array<DeepRows, 2> rows = {test::random_scene_rows(rng, sc, 0, 3, false, 4),
                                              test::random_scene_rows(rng, sc, 0, 3, false, 4)};
        const Inputs in(size_t(rig_count), {&rows[0], &rows[1]});
        // Every combination of the design.md 3.6 options, over the seeds and engines.
        for (BlendSettings& b : sc.blends) {
            b.resample = seed % 2 ? Resample::Nearest : Resample::Linear;
            b.visibility = (seed / 2) % 2 == 0;
        }
        for (EngineKind k : kEngines) {
            CompositorOptions o;
            o.engine = k;
            o.threads = 1;
            const auto out = run(Compositor(sc.camera, sc.rigs, sc.blends, o), in, 0, 3);
            for (int e = 0; e < 2; ++e) {
                const FlatImage& f = out[size_t(e)].flat;
                for (int y = 0; y < 3; ++y)
                    for (int x = 0; x < W; ++x)
                        for (const char* ch : {"R", "G", "B"}) {
                            double C, A;
                            flatten_pixel(rows[size_t(e)], x, y, ch, C, A);
                            ASSERT_NEAR(f.at(f.find(ch), x, y), C, 2e-6)
                                << to_string(k) << " seed " << seed << " eye " << e << " " << x
                                << "," << y << " " << sc.to_string();
                            ASSERT_NEAR(f.at(f.find("A"), x, y), A, 2e-6);
                        }
            }
        }
    }
}

// One opaque surface at depth z in every pixel of every rig-eye (colour channel `colour`).
DeepRows surface(int W, int y0, int y1, double z, const std::string& colour, float value = 1.0f) {
    return test::make_deep_rows({0, y0, W, y1}, {colour}, false, [&](int, int, auto& px) {
        px.push_back({float(z), float(z), 1.0f, {value}});
    });
}

// Two different rigs, W = 64, blend [20, 60).
struct TwoRigs {
    Camera camera = small_camera(64, 2);
    std::vector<Rig> rigs;
    std::vector<BlendSettings> blends;
    TwoRigs(AlphaMode mode, RayShape shape = RayShape::Bezier) {
        rigs = {Rig{"near", 0.2, camera.focal_px * 0.2 / 10},
                Rig{"far", 1.0, camera.focal_px * 1.0 / 30}};
        BlendSettings b;
        b.start = 20;
        b.end = 60;
        b.alpha = mode;
        b.shape = shape;
        blends = {b};
    }
};

// Id channels: kept in deep output (copied from each sample's source), dropped from flat output
// with one warning. Z and parallax of the first visible sample in front of the blend: p_1(z).
TEST(Compositor, IdsDeepOnlyAndFrontParallax) {
    TwoRigs t(AlphaMode::Mix);
    std::vector<ChannelSpec> specs = {{"R", SampleType::Half},
                                      {"A", SampleType::Half},
                                      {"Z", SampleType::Float},
                                      {"id", SampleType::Uint}};
    DeepRowsBuilder b({0, 0, 64, 1}, specs);
    for (int x = 0; x < 64; ++x) {
        size_t s = b.add_sample();
        b.set(0, s, 0.25f);
        b.set(1, s, 0.5f);
        b.set(2, s, 12.0f);
        b.set_id(3, s, uint32_t(1000 + x));
        s = b.add_sample();
        b.set(0, s, 0.5f);
        b.set(1, s, 1.0f);
        b.set(2, s, 40.0f);
        b.set_id(3, s, 7u);
        b.end_pixel();
    }
    DeepRows n = std::move(b).finish();
    n.sorted = true;
    const DeepRows f = surface(64, 0, 1, 40, "G");
    const Inputs in = {{&n, &n}, {&f, &f}};
    CompositorOptions o;
    o.deep_output = true;
    o.parallax_channel = true;
    const Compositor comp(t.camera, t.rigs, t.blends, o);
    EXPECT_EQ(comp.channel_warnings(in).size(), 1u);
    const auto out = run(comp, in, 0, 1);
    const FlatImage& img = out[0].flat;
    EXPECT_EQ(img.find("id"), -1);
    EXPECT_EQ(img.channels[size_t(img.find("R"))].spec.type, SampleType::Half);
    EXPECT_EQ(img.channels[size_t(img.find("G"))].spec.type, SampleType::Float);
    EXPECT_EQ(img.at(img.find("Z"), 20, 0), 12.0f);
    EXPECT_NEAR(img.at(img.find("parallax"), 20, 0), t.rigs[0].parallax(t.camera, 12.0), 1e-4);
    const DeepRows& d = *out[0].deep;
    const int id = d.find("id");
    ASSERT_GE(id, 0);
    EXPECT_TRUE(d.channels[size_t(id)].is_uint());
    ASSERT_GE(d.sample_count(20, 0), 2u);
    EXPECT_EQ(d.channels[size_t(id)].ids[d.first_sample(20, 0)], 1020u);
    EXPECT_EQ(d.channels[size_t(id)].ids[d.first_sample(20, 0) + 1], 7u);
}

// One channel-union rule (deep/channel_union.h), as merge_passes has it: a channel that is an id
// (uint) in one rig and a colour in another is refused, naming the input, before any row is
// composited; no output could hold both.
TEST(Compositor, AChannelThatIsUintInOneRigAndFloatInAnotherIsRefused) {
    TwoRigs t(AlphaMode::Mix);
    DeepRowsBuilder b(
        {0, 0, 64, 1},
        {{"A", SampleType::Half}, {"Z", SampleType::Float}, {"id", SampleType::Uint}});
    for (int x = 0; x < 64; ++x) {
        const size_t s = b.add_sample();
        b.set(0, s, 1.0f);
        b.set(1, s, 12.0f);
        b.set_id(2, s, 3u);
        b.end_pixel();
    }
    DeepRows n = std::move(b).finish();
    n.sorted = true;
    const DeepRows f = surface(64, 0, 1, 40, "id");  // "id" a float colour channel here
    const Inputs in = {{&n, &n}, {&f, &f}};
    const Compositor comp(t.camera, t.rigs, t.blends, CompositorOptions{});
    try {
        comp.output_channels(in);
        ADD_FAILURE() << "the clash was accepted";
    } catch (const Error& e) {
        EXPECT_NE(
            std::string(e.what()).find("channel id is float here but uint in an earlier input"),
            std::string::npos)
            << e.what();
    }
}

TEST(Compositor, IdenticalRigsPaperModeDiffers) {
    TwoRigs t(AlphaMode::Paper);
    t.rigs[1] = t.rigs[0];
    const DeepRows s = surface(64, 0, 2, 40, "R");
    const Inputs in = {{&s, &s}, {&s, &s}};
    const auto out = run(Compositor(t.camera, t.rigs, t.blends, {}), in, 0, 2);
    // The plain flatten is A = 1; paper gives 1 - w(1-w) = 0.75 at mid-blend.
    const FlatImage& f = out[0].flat;
    EXPECT_NEAR(f.at(f.find("A"), 32, 0), 0.75, 1e-6);
}

// Paper's 1 - w(1 - w) = 0.75 at mid-blend is its two-sample (nearest) defect; with linear taps
// paper overs up to four views' samples and dips lower. Mix keeps coverage 1 either way.
TEST(Compositor, OpaqueSurfaceCoverage) {
    for (RayShape shape : {RayShape::Linear, RayShape::Bezier}) {
        for (AlphaMode mode : {AlphaMode::Mix, AlphaMode::Paper})
            for (Resample resample : {Resample::Linear, Resample::Nearest}) {
                if (mode == AlphaMode::Paper && resample == Resample::Linear) continue;
                TwoRigs t(mode, shape);
                t.blends[0].resample = resample;
                const DeepRows s = surface(64, 0, 2, 40, "R");
                const Inputs in = {{&s, &s}, {&s, &s}};
                for (EngineKind k : kEngines) {
                    CompositorOptions o;
                    o.engine = k;
                    o.parallax_channel = true;
                    const Compositor comp(t.camera, t.rigs, t.blends, o);
                    const auto out = run(comp, in, 0, 2);
                    for (int e = 0; e < 2; ++e) {
                        const FlatImage& f = out[size_t(e)].flat;
                        for (int x = 0; x < 64; ++x) {
                            const double A = f.at(f.find("A"), x, 1);
                            if (mode == AlphaMode::Mix) {
                                EXPECT_GE(A, 0.999) << x;
                            } else if (x >= 16 && x < 48) {  // both rigs' columns in the frame
                                EXPECT_NEAR(A, 0.75, 0.02) << x;
                            }
                        }
                        EXPECT_EQ(f.at(f.find("Z"), 32, 1), 40.0f);
                        EXPECT_NEAR(f.at(f.find("parallax"), 32, 1),
                                    comp.geometry(0).composite_parallax(40), 1e-4);
                    }
                }
            }
    }
}

// Frame edge (design.md 3.3): where the other rig's curve point is outside [0, W), this rig's
// weight is 1. The near rig carries only R, the far rig only G (output: the union R, G).
TEST(Compositor, FrameEdgeWeights) {
    TwoRigs t(AlphaMode::Paper, RayShape::Linear);
    t.blends[0].resample = Resample::Nearest;  // the oracle is column_of (nearest taps)
    // Rigs with very large interaxials (steep parallax, still disparity-consistent:
    // p_near(20) = 0 < p_far(60) = 1 px): at z = 40 the near rig's column is ~9 px to one side
    // of the ray and the far rig's ~6 px to the other, so the outer rays leave one frame or the
    // other.
    t.rigs[0] = Rig{"near", 10, t.camera.focal_px * 10 / 20};
    t.rigs[1] = Rig{"far", 20, 1 + t.camera.focal_px * 20 / 60};
    const double z = 40;
    const DeepRows n = surface(64, 0, 1, z, "R"), f = surface(64, 0, 1, z, "G");
    const Inputs in = {{&n, &n}, {&f, &f}};
    for (EngineKind k : kEngines) {
        CompositorOptions o;
        o.engine = k;
        const Compositor comp(t.camera, t.rigs, t.blends, o);
        const auto out = run(comp, in, 0, 1);
        int near_only = 0, far_only = 0, both = 0;
        for (int e = 0; e < 2; ++e) {
            const FlatImage& img = out[size_t(e)].flat;
            ASSERT_EQ(img.channels.size(), 4u);  // R, G, A, Z
            for (int x = 0; x < 64; ++x) {
                const double s = x + 0.5;
                const int cn = comp.geometry(0).column_of(0, eye_at(e), s, z);
                const int cf = comp.geometry(0).column_of(1, eye_at(e), s, z);
                const bool in_n = cn >= 0 && cn < 64, in_f = cf >= 0 && cf < 64;
                const double R = img.at(img.find("R"), x, 0), G = img.at(img.find("G"), x, 0),
                             A = img.at(img.find("A"), x, 0);
                if (in_n && !in_f) {
                    ++near_only;
                    EXPECT_NEAR(R, 1.0, 1e-6);  // weight 1: the whole opaque near surface
                    EXPECT_NEAR(G, 0.0, 1e-6);
                } else if (in_f && !in_n) {
                    ++far_only;
                    EXPECT_NEAR(G, 1.0, 1e-6);
                    EXPECT_NEAR(R, 0.0, 1e-6);
                } else if (in_n && in_f) {
                    ++both;
                    EXPECT_NEAR(R, 0.5, 1e-6);  // paper: w = 1/2 over w = 1/2
                    EXPECT_NEAR(G, 0.25, 1e-6);
                    EXPECT_NEAR(A, 0.75, 1e-6);
                }
            }
        }
        // The case must exist on both sides of the frame.
        EXPECT_GT(near_only, 0);
        EXPECT_GT(far_only, 0);
        EXPECT_GT(both, 40);
    }
}

// Visibility (design.md 3.6): the near rig has a post at z = 25 in columns [30, 34) with nothing
// stored behind it (opaque), and an opaque ground at z = 55 elsewhere; the far rig has the ground
// everywhere. The near rig's delta goes from 0.003 px at z = 25 to -1.15 px at 55 (f = 200, rigs
// b 0.2 zc 10 and b 4 zc 40), so some rays pass beside the post and read, at the ground's depth, a
// near column whose camera saw only the post. With visibility their weight goes to the views that
// saw the ground: every ray ends opaque. Without, those rays have a hole (the test is not vacuous).
TEST(Compositor, VisibilityTakesAnOccludedSurfaceFromTheViewsThatSawIt) {
    Camera cam = small_camera(64, 1);
    cam.focal_px = 200;
    const std::vector<Rig> rigs = {Rig{"near", 0.2, 200 * 0.2 / 10}, Rig{"far", 4, 200 * 4.0 / 40}};
    const DeepRows near =
        test::make_deep_rows({0, 0, 64, 1}, {"R"}, false, [](int x, int, auto& px) {
            if (x >= 30 && x < 34)
                px.push_back({25.0f, 25.0f, 1.0f, {0.9f}});
            else
                px.push_back({55.0f, 55.0f, 1.0f, {0.5f}});
        });
    const DeepRows far = surface(64, 0, 1, 55, "R", 0.5f);
    const Inputs in = {{&near, &near}, {&far, &far}};
    for (Resample resample : {Resample::Linear, Resample::Nearest})
        for (EngineKind k : {EngineKind::Reference, EngineKind::Auto}) {
            int holes[2] = {0, 0};
            for (bool visibility : {false, true}) {
                BlendSettings b;
                b.start = 20;
                b.end = 60;
                b.resample = resample;
                b.visibility = visibility;
                CompositorOptions o;
                o.engine = k;
                CompositeStats st;
                const auto out = run(Compositor(cam, rigs, {b}, o), in, 0, 1, &st);
                for (int e = 0; e < 2; ++e)
                    for (int x = 0; x < 64; ++x) {
                        const double A =
                            out[size_t(e)].flat.at(out[size_t(e)].flat.find("A"), x, 0);
                        holes[visibility] += A < 0.999;
                    }
                if (visibility) {
                    EXPECT_GT(st.hits_reweighted, 0u);
                }
            }
            EXPECT_GT(holes[0], 0) << to_string(resample) << " " << to_string(k);
            EXPECT_EQ(holes[1], 0) << to_string(resample) << " " << to_string(k);
        }
}

// A volume sample straddling za is split there: alpha of the pieces by 1 - (1-a)^x.
TEST(Compositor, VolumeStraddlingBlendStartIsSplit) {
    TwoRigs t(AlphaMode::Mix);
    t.rigs[1] = t.rigs[0];  // no shift: the ray stays in its column
    t.blends[0].start = 20;
    t.blends[0].end = 30;
    // Volume [19, 21), a = 0.75, colour 0.75 (unpremultiplied 1), in rig 1 only.
    const DeepRows v = test::make_deep_rows({0, 0, 8, 1}, {"R"}, true, [](int, int, auto& px) {
        px.push_back({19.0f, 21.0f, 0.75f, {0.75f}});
    });
    const DeepRows empty = test::make_deep_rows({0, 0, 8, 1}, {"R"}, true, [](int, int, auto&) {});
    t.camera = small_camera(8, 1);
    t.rigs = {Rig{"a", 0.2, t.camera.focal_px * 0.02}, Rig{"a", 0.2, t.camera.focal_px * 0.02}};
    for (EngineKind k : kEngines) {
        CompositorOptions o;
        o.engine = k;
        o.deep_output = true;
        const Compositor comp(t.camera, t.rigs, t.blends, o);
        // Rig 2 without the volume: front half a1 = 1 - 0.25^0.5 = 0.5; blend half [20, 21) has
        // a1 = 0.5 too, weighted by w_near averaged over its opacity: 1 - u with
        // E[u] = (1/10) E[s], E[s] = 1/ln 2 - 1 = 0.442695 (blend_geometry.h), so w = 0.955730:
        // A = 0.5 + 0.5 * 0.955730 * 0.5 = 0.738933; the deep sample 0.955730 * 0.5 = 0.477865.
        const Inputs in1 = {{&v, &v}, {&empty, &empty}};
        auto out = run(comp, in1, 0, 1);
        const FlatImage& f = out[0].flat;
        EXPECT_NEAR(f.at(f.find("A"), 3, 0), 0.738933, 1e-6);
        EXPECT_NEAR(f.at(f.find("R"), 3, 0), 0.738933, 1e-6);  // colour scales with alpha
        const DeepRows& d = *out[0].deep;
        ASSERT_EQ(d.sample_count(3, 0), 2u);
        const uint64_t s0 = d.first_sample(3, 0);
        EXPECT_EQ(d.channels[size_t(d.find("Z"))].values[s0], 19.0f);
        EXPECT_EQ(d.channels[size_t(d.find("ZBack"))].values[s0], 20.0f);
        EXPECT_NEAR(d.channels[size_t(d.find("A"))].values[s0], 0.5, 1e-6);
        EXPECT_EQ(d.channels[size_t(d.find("Z"))].values[s0 + 1], 20.0f);
        EXPECT_EQ(d.channels[size_t(d.find("ZBack"))].values[s0 + 1], 21.0f);
        EXPECT_NEAR(d.channels[size_t(d.find("A"))].values[s0 + 1], 0.477865, 1e-6);
        // Both rigs with the volume: the pieces recombine to the whole sample, A = 0.75.
        const Inputs in2 = {{&v, &v}, {&v, &v}};
        out = run(comp, in2, 0, 1);
        EXPECT_NEAR(out[1].flat.at(out[1].flat.find("A"), 3, 0), 0.75, 1e-6);
    }
}

// Homogeneous fog filling the frame, [16, 64) with a = 0.8534 (density 0.04), seen by two rigs:
// its alpha depends on the z extent alone, so every cast ray must get the straight flatten
// (A = a, R = colour) whatever columns its curve crosses. The two rigs' curves change column at
// different depths, so one rig's piece may span the whole blend while the other's are short;
// mixing is exact only if a piece's weight is averaged over its opacity (blend_geometry.h). With
// the weight at the piece's middle this was off by 0.07-0.085 (A 0.768-0.782 instead of 0.853).
// Tolerance 4e-6: float pieces 1 - (1-a)^x recombined, through up to four views' equivalent
// samples (linear taps). Rays whose taps leave either frame are skipped (the frame-edge rule is
// applied per piece, at its middle: there a long piece's renormalization is approximate, 0.04 of
// alpha at the outermost rays; docs/quality.md).
TEST(Compositor, MixKeepsHomogeneousFogWhateverTheColumnCrossings) {
    const Camera cam = small_camera(384, 1);
    const std::vector<Rig> rigs = {Rig{"near", 0.2, cam.focal_px * 0.2 / 10},
                                   Rig{"far", 1.0, cam.focal_px * 1.0 / 30}};
    const float a = 0.8534f, col = 0.6f;
    const DeepRows fog = test::make_deep_rows({0, 0, 384, 1}, {"R"}, true, [&](int, int, auto& px) {
        px.push_back({16.0f, 64.0f, a, {a * col}});
    });
    const Inputs in = {{&fog, &fog}, {&fog, &fog}};
    for (RayShape shape : {RayShape::Bezier, RayShape::Linear})
        for (WeightCurve curve : {WeightCurve::Linear, WeightCurve::Smooth})
            for (EngineKind k : kEngines) {
                BlendSettings b;
                b.start = 20;
                b.end = 60;
                b.shape = shape;
                b.weights = curve;
                CompositorOptions o;
                o.engine = k;
                const Compositor comp(cam, rigs, {b}, o);
                const BlendGeometry& g = comp.geometry(0);
                const auto out = run(comp, in, 0, 1);
                int checked = 0, uneven = 0;
                for (int e = 0; e < 2; ++e) {
                    const FlatImage& img = out[size_t(e)].flat;
                    for (int x = 0; x < 384; ++x) {
                        bool inside = true;
                        int crossings[2] = {0, 0};
                        for (int side = 0; side < 2; ++side) {
                            int last = g.taps(side, eye_at(e), 20).n;
                            for (double z = 20; z < 60; z += 0.2) {
                                const int n = g.taps(side, eye_at(e), z).n;
                                inside = inside && x + n >= 0 && x + n + 1 < 384;  // both taps
                                crossings[side] += n != last;
                                last = n;
                            }
                        }
                        if (!inside) continue;
                        ++checked;
                        uneven += crossings[0] != crossings[1];
                        EXPECT_NEAR(img.at(img.find("A"), x, 0), a, 4e-6)
                            << b.to_string() << " " << to_string(k) << " eye " << e << " x " << x;
                        EXPECT_NEAR(img.at(img.find("R"), x, 0), a * col, 4e-6);
                    }
                }
                EXPECT_GT(checked, 700);
                EXPECT_GT(uneven, 300);  // the case is not the trivial one
            }
}

// A piece that fills a tap-path segment takes its views from the compositor's per-segment table
// (Compositor::segment_views): they are the views piece_views finds from the piece alone (taps at
// its middle, blend weight from its depths), bit for bit, for every segment of every path, shape
// and weight curve, at opacities from none to opaque. The hits carry float depths, so a table
// built from the bounds in double would fail here.
TEST(Compositor, SegmentViewsAreThePiecesOwn) {
    const Camera cam = small_camera(384, 1);
    const std::vector<Rig> rigs = {Rig{"near", 0.2, cam.focal_px * 0.2 / 10},
                                   Rig{"far", 1.0, cam.focal_px * 1.0 / 30}};
    int segments = 0;
    for (RayShape shape : {RayShape::Bezier, RayShape::Linear, RayShape::Hard})
        for (WeightCurve curve : {WeightCurve::Linear, WeightCurve::Smooth}) {
            BlendSettings b;
            b.start = 20.3;
            b.end = 59.7;
            b.shape = shape;
            b.weights = curve;
            const Compositor comp(cam, rigs, {b}, CompositorOptions{});
            const BlendGeometry& g = comp.geometry(0);
            for (Eye e : {Eye::Left, Eye::Right})
                for (int side = 0; side < 2; ++side) {
                    const std::vector<double>& bounds = comp.path(0, e, side).bounds();
                    const auto& views = comp.segment_views(0, e, side);
                    ASSERT_EQ(views.size() + 1, bounds.size());
                    for (size_t j = 0; j < views.size(); ++j) {
                        CastRayHit h;
                        h.side = int16_t(side);
                        h.z0 = float(bounds[j]);
                        h.z1 = float(bounds[j + 1]);
                        if (!(h.z0 < h.z1)) continue;
                        const int shift = views[j].taps[size_t(side)].n;
                        for (double a : {0.0, 0.3, 0.97, 1.0}) {
                            const PieceOpacity op = piece_opacity(a);
                            const PieceViews table = piece_views(g, h, shift, op, views[j].taps,
                                                                 views[j].u0, views[j].u1);
                            const PieceViews own = piece_views(g, e, h, shift, op);
                            for (int k = 0; k < 2; ++k) {
                                ASSERT_EQ(table.blend_weight[k], own.blend_weight[k])
                                    << b.to_string() << " segment " << j << " a " << a;
                                ASSERT_EQ(table.taps[k].n, own.taps[k].n);
                                ASSERT_EQ(table.taps[k].f, own.taps[k].f);
                            }
                        }
                        ++segments;
                    }
                }
        }
    EXPECT_GT(segments, 4 * 24);  // the paths cross columns: several segments each, not one
}

std::vector<std::array<DeepRows, 2>> random_inputs(std::mt19937_64& rng,
                                                   const test::SyntheticScene& sc, int H,
                                                   bool messy) {
    std::vector<std::array<DeepRows, 2>> rows;
    for (size_t k = 0; k < sc.rigs.size(); ++k)
        rows.push_back({test::random_scene_rows(rng, sc, 0, H, messy, 4),
                        test::random_scene_rows(rng, sc, 0, H, messy, 4)});
    return rows;
}

TEST(Compositor, ThreadCountDoesNotChangeTheResult) {
    std::mt19937_64 rng(99);
    const test::SyntheticScene sc = test::random_scene(rng, 64, 16, 3);
    const auto rows = random_inputs(rng, sc, 16, true);
    Inputs in;
    for (const auto& r : rows) in.push_back({&r[0], &r[1]});
    CompositorOptions o;
    o.deep_output = true;
    o.parallax_channel = true;
    o.threads = 1;
    CompositeStats s1, s2;
    const auto a = run(Compositor(sc.camera, sc.rigs, sc.blends, o), in, 0, 16, &s1);
    o.threads = 2;
    const auto b = run(Compositor(sc.camera, sc.rigs, sc.blends, o), in, 0, 16, &s2);
    for (int e = 0; e < 2; ++e) {
        for (size_t c = 0; c < a[size_t(e)].flat.channels.size(); ++c)
            EXPECT_EQ(a[size_t(e)].flat.channels[c].values, b[size_t(e)].flat.channels[c].values);
        EXPECT_EQ(a[size_t(e)].deep->offsets, b[size_t(e)].deep->offsets);
        for (size_t c = 0; c < a[size_t(e)].deep->channels.size(); ++c)
            EXPECT_EQ(a[size_t(e)].deep->channels[c].values, b[size_t(e)].deep->channels[c].values);
    }
    EXPECT_EQ(s1.to_json()["engine"], s2.to_json()["engine"]);
    EXPECT_EQ(s1.rays, 2u * 64 * 16);
}

// Deep output flattens (plain over) to the flat output, tolerance 1e-5 (float samples, double
// accumulation in the compositor).
TEST(Compositor, DeepOutputFlattensToFlatOutput) {
    for (uint64_t seed = 5; seed < 15; ++seed) {
        std::mt19937_64 rng(seed);
        const test::SyntheticScene sc = test::random_scene(
            rng, 0, 4, 2 + int(seed % 2), seed % 2 ? AlphaMode::Mix : AlphaMode::Paper);
        const auto rows = random_inputs(rng, sc, 4, seed % 3 == 0);
        Inputs in;
        for (const auto& r : rows) in.push_back({&r[0], &r[1]});
        CompositorOptions o;
        o.deep_output = true;
        const Compositor comp(sc.camera, sc.rigs, sc.blends, o);
        const auto out = run(comp, in, 0, 4);
        for (int e = 0; e < 2; ++e) {
            const FlatImage& f = out[size_t(e)].flat;
            const DeepRows& d = *out[size_t(e)].deep;
            EXPECT_TRUE(d.sorted);
            for (int y = 0; y < 4; ++y)
                for (int x = 0; x < sc.camera.width; ++x)
                    for (const char* ch : {"R", "G", "B"}) {
                        double C, A;
                        flatten_pixel(d, x, y, ch, C, A);
                        ASSERT_NEAR(f.at(f.find(ch), x, y), C, 1e-5) << seed;
                        ASSERT_NEAR(f.at(f.find("A"), x, y), A, 1e-5) << seed;
                    }
        }
    }
}

// Flat output in mix mode composites each blend interval's totals behind its front segment
// (design.md 3.3); with deep output on, the same hits become equivalent samples composited one by
// one. The two flat outputs agree to 2e-6 (float equivalent samples against double totals). Z and
// the parallax, the first visible sample's, agree exactly, and so do the counts of the stop (the
// hits weighed, samples composited, early exits): a ray within ~1e-7 of the threshold could stop
// one sample apart, and none of these does.
TEST(Compositor, FlatTotalsAgreeWithEquivalentSamples) {
    for (uint64_t seed = 20; seed < 36; ++seed) {
        std::mt19937_64 rng(seed);
        test::SyntheticScene sc = test::random_scene(rng, 0, 4, 2 + int(seed % 2), AlphaMode::Mix);
        for (BlendSettings& b : sc.blends) {
            b.resample = (seed / 4) % 2 ? Resample::Nearest : Resample::Linear;
            b.visibility = (seed / 2) % 2 == 0;
        }
        const auto rows = random_inputs(rng, sc, 4, seed % 3 == 0);
        Inputs in;
        for (const auto& r : rows) in.push_back({&r[0], &r[1]});
        CompositorOptions o;
        o.parallax_channel = true;
        CompositeStats totals_stats, samples_stats;
        const auto totals =
            run(Compositor(sc.camera, sc.rigs, sc.blends, o), in, 0, 4, &totals_stats);
        o.deep_output = true;
        const auto samples =
            run(Compositor(sc.camera, sc.rigs, sc.blends, o), in, 0, 4, &samples_stats);
        int visible = 0;
        for (int e = 0; e < 2; ++e) {
            const FlatImage &t = totals[size_t(e)].flat, &s = samples[size_t(e)].flat;
            for (int y = 0; y < 4; ++y)
                for (int x = 0; x < sc.camera.width; ++x) {
                    for (const char* ch : {"R", "G", "B", "A"})
                        ASSERT_NEAR(t.at(t.find(ch), x, y), s.at(s.find(ch), x, y), 2e-6)
                            << "seed " << seed << " eye " << e << " " << x << "," << y << " " << ch;
                    for (const char* ch : {"Z", "parallax"})
                        ASSERT_EQ(t.at(t.find(ch), x, y), s.at(s.find(ch), x, y))
                            << "seed " << seed << " eye " << e << " " << x << "," << y << " " << ch;
                    visible += t.at(t.find("A"), x, y) > 0.0f ? 1 : 0;
                }
        }
        EXPECT_GT(visible, 0) << seed;
        EXPECT_EQ(totals_stats.samples_composited, samples_stats.samples_composited) << seed;
        EXPECT_EQ(totals_stats.hits_reweighted, samples_stats.hits_reweighted) << seed;
        EXPECT_EQ(totals_stats.early_exits, samples_stats.early_exits) << seed;
        EXPECT_EQ(totals_stats.rays_blend_empty, samples_stats.rays_blend_empty) << seed;
        EXPECT_GT(totals_stats.engine.hits, 0u) << seed;
    }
}

// Mix mode merges the contributions of hits with the same depth range into one equivalent sample,
// so tidy inputs seen identically by both rigs give tidy deep output (checked with
// deep_sample_rules' is_tidy), which still flattens to the flat output.
TEST(Compositor, MixDeepOutputOfTidyInputsIsTidy) {
    for (uint64_t seed = 30; seed < 36; ++seed) {
        std::mt19937_64 rng(seed);
        test::SyntheticScene sc = test::random_scene(rng, 0, 2, 2);
        sc.rigs[1] = sc.rigs[0];
        const std::array<DeepRows, 2> rows = {test::random_scene_rows(rng, sc, 0, 2, false, 4),
                                              test::random_scene_rows(rng, sc, 0, 2, false, 4)};
        ASSERT_TRUE(is_tidy(rows[0]) && is_tidy(rows[1]));
        const Inputs in = {{&rows[0], &rows[1]}, {&rows[0], &rows[1]}};
        CompositorOptions o;
        o.deep_output = true;
        const auto out = run(Compositor(sc.camera, sc.rigs, sc.blends, o), in, 0, 2);
        for (int e = 0; e < 2; ++e) {
            const DeepRows& d = *out[size_t(e)].deep;
            EXPECT_TRUE(is_tidy(d)) << seed;
            const FlatImage& f = out[size_t(e)].flat;
            for (int x = 0; x < sc.camera.width; ++x) {
                double C, A;
                flatten_pixel(d, x, 1, "G", C, A);
                ASSERT_NEAR(f.at(f.find("G"), x, 1), C, 1e-5);
                ASSERT_NEAR(f.at(f.find("A"), x, 1), A, 1e-5);
            }
        }
    }
}

TEST(Compositor, StatsCountOpaqueAndEmptyRays) {
    TwoRigs t(AlphaMode::Mix);
    // Left half of the frame: opaque wall at z 10 in rig 1 (before za = 20); right half: nothing
    // in the blend, a background at z 100 in rig 2.
    const DeepRows n = test::make_deep_rows({0, 0, 64, 2}, {"R"}, false, [](int x, int, auto& px) {
        if (x < 32) px.push_back({10.0f, 10.0f, 1.0f, {1.0f}});
    });
    const DeepRows f = test::make_deep_rows({0, 0, 64, 2}, {"R"}, false, [](int, int, auto& px) {
        px.push_back({100.0f, 100.0f, 1.0f, {0.5f}});
    });
    const Inputs in = {{&n, &n}, {&f, &f}};
    CompositeStats st;
    run(Compositor(t.camera, t.rigs, t.blends, {}), in, 0, 2, &st);
    EXPECT_EQ(st.rays, 2u * 64 * 2);
    EXPECT_EQ(st.rays_opaque_before_blend, 2u * 32 * 2);
    EXPECT_EQ(st.rays_blend_empty, 2u * 32 * 2);
    EXPECT_EQ(st.early_exits, st.rays);
    EXPECT_EQ(st.engine.rays, 2u * 32 * 2);
    const auto j = st.to_json();
    EXPECT_DOUBLE_EQ(j["fraction_opaque_before_blend"].get<double>(), 0.5);
}

TEST(Compositor, ErrorsNameTheProblem) {
    TwoRigs t(AlphaMode::Mix);
    t.rigs[1].hit_px = -50;  // p_far(60) < p_near(20): disparity-inconsistent
    try {
        Compositor(t.camera, t.rigs, t.blends, {}, "shot.json:");
        ADD_FAILURE() << "inconsistent blend accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("blends[0]"), std::string::npos) << e.what();
    }
    CompositorOptions o;
    o.allow_inconsistent = true;
    EXPECT_FALSE(Compositor(t.camera, t.rigs, t.blends, o, "shot.json:").warnings().empty());
    TwoRigs u(AlphaMode::Mix);
    o = {};
    o.engine = EngineKind::Quadtree;
    o.engine_options.quadtree_depth = 0;  // make_engine refuses it (engine_quadtree.h)
    EXPECT_THROW(Compositor(u.camera, u.rigs, u.blends, o), Error);
    // Input rows that do not cover the requested rows.
    const Compositor comp(u.camera, u.rigs, u.blends, {});
    const DeepRows s = surface(64, 0, 2, 40, "R");
    const Inputs in = {{&s, &s}, {&s, &s}};
    std::array<Compositor::EyeRows, 2> out;
    CompositeStats st;
    EXPECT_THROW(comp.composite_rows(in, 0, 3, out, st), Error);
}

}  // namespace
}  // namespace multirig
