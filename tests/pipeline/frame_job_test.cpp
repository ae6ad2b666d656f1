// run_frame on small deep files written by the test: the data-flow rules of design.md 2, 3.4 and
// 5 that the CLI tests do not reach (messy inputs, passes, views, radial depth, block size).
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/frame_session.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "multirig/base/error.h"
#include "multirig/deep/deep_merge.h"
#include "multirig/deep/deep_sample_rules.h"
#include "multirig/deep/flatten.h"
#include "multirig/io/exr_reader.h"
#include "multirig/io/exr_writer.h"
#include "multirig/io/flat_exr_reader.h"
#include "support/test_support.h"

namespace multirig {
namespace {
using nlohmann::json;

constexpr int W = 24, H = 6;
constexpr double F = 20;

struct S {
    float z, zback, a, r;
};

// Float R, A, Z, ZBack deep rows over the frame; fn gives each pixel's samples in file order.
DeepRows make_rows(const std::function<std::vector<S>(int x, int y)>& fn) {
    DeepRowsBuilder b({0, 0, W, H}, {{"A", SampleType::Float},
                                     {"R", SampleType::Float},
                                     {"Z", SampleType::Float},
                                     {"ZBack", SampleType::Float}});
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            for (const S& s : fn(x, y)) {
                size_t i = b.add_sample();
                b.set(0, i, s.a);
                b.set(1, i, s.r);
                b.set(2, i, s.z);
                b.set(3, i, s.zback);
            }
            b.end_pixel();
        }
    return std::move(b).finish();
}

class FrameJob : public ::testing::Test {
protected:
    std::string write(const std::string& name, const DeepRows& rows, double focal = F) {
        ExrAttributes a;
        a.numbers["multirig:focal_px"] = focal;
        std::string p = (dir_ / name).string();
        write_deep_exr(p, rows, {0, 0, W, H}, a);
        return p;
    }
    // Two rigs with the same interaxial and HIT (so the composite must be rig 1's flatten).
    json shot(const json& left0, const json& right0, const json& left1, const json& right1,
              const std::string& alpha = "mix") {
        return json{{"camera", {{"width", W}, {"height", H}, {"focal_px", F}}},
                    {"rigs",
                     {{{"name", "a"}, {"interaxial", 0.2}, {"hit_px", 0.0}, {"left", left0},
                       {"right", right0}},
                      {{"name", "b"}, {"interaxial", 0.2}, {"hit_px", 0.0}, {"left", left1},
                       {"right", right1}}}},
                    {"blends", {{{"start", 20.0}, {"end", 60.0}, {"alpha", alpha}}}},
                    {"output", {{"left", "out/left.exr"}, {"right", "out/right.exr"}}}};
    }
    FrameResult run(const json& j, int block_rows = 4) {
        std::string p = (dir_ / "shot.json").string();
        std::ofstream(p) << j.dump();
        FrameJobOptions o;
        o.block_rows = block_rows;
        o.threads = 1;
        return run_frame(load_shot(p), 0, o);
    }
    FlatImage out(const std::string& eye) {
        return read_flat_exr((dir_ / ("out/" + eye + ".exr")).string());
    }
    void expect_equal(const FlatImage& got, const FlatImage& want, double tol) {
        for (const char* name : {"R", "A"}) {
            int g = got.find(name), w = want.find(name);
            ASSERT_GE(g, 0);
            ASSERT_GE(w, 0);
            for (int y = 0; y < H; ++y)
                for (int x = 0; x < W; ++x) {
                    float wv = want.data_window.contains(x, y) ? want.at(w, x, y) : 0.0f;
                    EXPECT_NEAR(got.at(g, x, y), wv, tol) << name << " at " << x << "," << y;
                }
        }
    }
    test::TempDir dir_;
};

// Coincident points and overlapping volumes in one (messy) pass: the composite follows OpenEXR's
// rules (3.4) exactly as flatten() does, so identical rigs still give rig 1's flatten.
TEST_F(FrameJob, MessySinglePassFollowsTheDeepRules) {
    DeepRows messy = make_rows([](int x, int) -> std::vector<S> {
        if (x % 3 == 0) return {{5, 5, 0.5f, 0.2f}, {5, 5, 0.5f, 0.05f}};
        if (x % 3 == 1) return {{7, 11, 0.5f, 0.1f}, {5, 9, 0.5f, 0.4f}};
        return {{30, 30, 0.5f, 0.25f}, {30, 30, 0.5f, 0.1f}, {45, 45, 1.0f, 0.6f}};
    });
    std::string f = write("messy.exr", messy);
    run(shot(f, f, f, f));
    FlatImage want = flatten(messy, {0, 0, W, H});
    // Float channels throughout: only float rounding separates the two paths.
    expect_equal(out("left"), want, 2e-6);
    expect_equal(out("right"), want, 2e-6);
    // And the coincident points were merged by OpenEXR's formula (equal alphas 0.5: alpha
    // 0.75, colour (0.2 + 0.05) * 0.75 / 1.0 = 0.1875), not composited one over the other
    // (0.2 + 0.5 * 0.05 = 0.225).
    EXPECT_NEAR(out("left").at(out("left").find("R"), 0, 0), 0.1875f, 1e-6);
}

// Paper mode: the deep output, made tidy, flattens to the flat output.
TEST_F(FrameJob, PaperModeDeepOutputFlattensToTheFlatOutput) {
    DeepRows ground = make_rows([](int x, int) -> std::vector<S> {
        return {{30, 30, 0.5f, 0.1f}, {40.0f + float(x) / 4, 40.0f + float(x) / 4, 1.0f, 0.8f}};
    });
    std::string f = write("ground.exr", ground);
    json j = shot(f, f, f, f, "paper");
    j["output"]["deep"] = true;
    run(j);
    DeepRows deep = read_deep_exr((dir_ / "out/left.deep.exr").string());
    EXPECT_TRUE(is_tidy(deep));
    expect_equal(out("left"), flatten(deep, {0, 0, W, H}), 1e-5);
    // The paper's known defect is there: coverage below 1 in the blend.
    EXPECT_LT(out("left").at(out("left").find("A"), W / 2, 2), 0.99f);
}

// A multi-view file named under "left"/"right" is read at each eye's view.
TEST_F(FrameJob, MultiViewFileUnderLeftAndRightReadsEachEyesView) {
    DeepRows l = make_rows([](int, int) -> std::vector<S> { return {{5, 5, 1.0f, 0.25f}}; });
    DeepRows r = make_rows([](int, int) -> std::vector<S> { return {{5, 5, 1.0f, 0.75f}}; });
    std::string p = (dir_ / "views.exr").string();
    ExrAttributes a;
    a.numbers["multirig:focal_px"] = F;
    write_deep_exr_views(p, l, r, {0, 0, W, H}, a);
    run(shot(p, p, p, p));
    EXPECT_FLOAT_EQ(out("left").at(out("left").find("R"), 3, 3), 0.25f);
    EXPECT_FLOAT_EQ(out("right").at(out("right").find("R"), 3, 3), 0.75f);
}

// depth: radial converts distance along the ray to planar depth at the pixel centre.
TEST_F(FrameJob, RadialDepthIsConvertedAtThePixelCentre) {
    DeepRows d = make_rows([](int, int) -> std::vector<S> { return {{10, 10, 1.0f, 0.5f}}; });
    std::string f = write("radial.exr", d);
    json j = shot(f, f, f, f);
    j["depth"] = "radial";
    run(j);
    FlatImage o = out("left");
    for (int x : {0, 5, W - 1})
        for (int y : {0, H - 1}) {
            double dx = x + 0.5 - W / 2.0, dy = y + 0.5 - H / 2.0;
            double z = 10 * F / std::sqrt(F * F + dx * dx + dy * dy);
            EXPECT_NEAR(o.at(o.find("Z"), x, y), z, 1e-5 * z) << x << "," << y;
        }
}

// Several passes per eye are merged (tidy) before compositing: identical rigs give the
// flatten of the merged passes.
TEST_F(FrameJob, PassesAreMergedBeforeCompositing) {
    DeepRows p1 = make_rows([](int x, int) -> std::vector<S> {
        return {{float(5 + x), float(5 + x), 0.5f, 0.3f}};
    });
    DeepRows p2 = make_rows([](int x, int) -> std::vector<S> {
        return {{float(30 - x), float(34 - x), 0.6f, 0.2f}, {50, 50, 1.0f, 0.9f}};
    });
    std::string a = write("p1.exr", p1), b = write("p2.exr", p2);
    run(shot(json{a, b}, json{a, b}, json{a, b}, json{a, b}));
    const DeepRows* passes[] = {&p1, &p2};
    expect_equal(out("left"), flatten(merge_passes(passes), {0, 0, W, H}), 2e-6);
}

// Blocks of rows are an implementation detail: 1 row or all rows per block, same bits.
TEST_F(FrameJob, OutputDoesNotDependOnTheBlockSize) {
    DeepRows l = make_rows([](int x, int y) -> std::vector<S> {
        return {{float(10 + x + y), float(10 + x + y), 0.4f, 0.1f * float(y)},
                {float(25 + 2 * x), float(28 + 2 * x), 0.7f, 0.3f}};
    });
    DeepRows r = make_rows([](int x, int y) -> std::vector<S> {
        return {{float(26 + x), float(26 + x), 1.0f, 0.05f * float(x + y)}};
    });
    std::string a = write("l.exr", l), b = write("r.exr", r);
    json j = shot(a, b, b, a);
    j["rigs"][1]["interaxial"] = 0.6;
    j["rigs"][1]["hit_px"] = 0.4;
    run(j, 1);
    FlatImage one = out("left");
    run(j, H);
    FlatImage all = out("left");
    for (size_t c = 0; c < one.channels.size(); ++c)
        EXPECT_EQ(one.channels[c].values, all.channels[c].values) << one.channels[c].spec.name;
}

// composite_frame (no files) gives the rows run_frame writes: Float inputs give Float outputs, so
// the files hold the same bits; and it writes nothing.
TEST_F(FrameJob, CompositeFrameReturnsTheRowsRunFrameWrites) {
    DeepRows l = make_rows([](int x, int y) -> std::vector<S> {
        return {{float(10 + x + y), float(10 + x + y), 0.4f, 0.1f * float(y)},
                {float(25 + 2 * x), float(28 + 2 * x), 0.7f, 0.3f}};
    });
    DeepRows r = make_rows([](int x, int) -> std::vector<S> {
        return {{float(26 + x), float(26 + x), 1.0f, 0.5f}};
    });
    std::string a = write("l.exr", l), b = write("r.exr", r);
    json j = shot(a, b, b, a);
    j["rigs"][1]["interaxial"] = 0.6;
    j["rigs"][1]["hit_px"] = 0.4;
    j["output"]["parallax"] = true;
    const std::string p = (dir_ / "shot.json").string();
    std::ofstream(p) << j.dump();
    FrameJobOptions o;
    o.block_rows = 4;
    const FrameImages images = composite_frame(load_shot(p), 0, o);
    EXPECT_TRUE(images.result.written.empty());
    EXPECT_FALSE(std::filesystem::exists(dir_ / "out"));
    EXPECT_EQ(images.result.stats.rays, uint64_t(2 * W * H));
    run(j);
    for (int e = 0; e < 2; ++e) {
        const FlatImage file = out(e == 0 ? "left" : "right");
        const FlatImage& mem = images.eyes[size_t(e)];
        EXPECT_EQ(mem.data_window, file.data_window);
        ASSERT_EQ(mem.channels.size(), file.channels.size());
        for (const FlatChannel& c : mem.channels) {  // files list channels by name
            const int f = file.find(c.spec.name);
            ASSERT_GE(f, 0) << c.spec.name;
            EXPECT_EQ(c.values, file.channels[size_t(f)].values) << c.spec.name;
        }
    }
}

// A session that keeps its rows composites again with other blends, reading nothing, and gives
// what a new frame job on a shot with those blends gives; a row subset gives exactly those rows
// of the whole frame (each row is its own slice) and zeros elsewhere.
TEST_F(FrameJob, KeptSessionCompositesOtherBlendsAndRowSubsetsAsFreshJobs) {
    DeepRows l = make_rows([](int x, int y) -> std::vector<S> {
        return {{float(10 + x + y), float(12 + x + y), 0.4f, 0.1f * float(y)},
                {float(25 + 2 * x), float(28 + 2 * x), 0.7f, 0.3f}};
    });
    DeepRows r = make_rows([](int x, int) -> std::vector<S> {
        return {{float(26 + x), float(26 + x), 1.0f, 0.5f}};
    });
    std::string a = write("l.exr", l), b = write("r.exr", r);
    json j = shot(a, b, b, a);
    j["rigs"][1]["interaxial"] = 0.6;
    j["output"]["parallax"] = true;
    const std::string p = (dir_ / "shot.json").string();
    std::ofstream(p) << j.dump();
    const Shot first = load_shot(p);
    j["blends"][0]["start"] = 30.0;
    j["blends"][0]["shape"] = "bezier";
    std::ofstream(p) << j.dump();
    const Shot second = load_shot(p);
    FrameJobOptions o;
    o.block_rows = 4;
    o.allow_inconsistent = true;  // the pixels, not the rigs' consistency, are the point here
    const FrameImages want = composite_frame(second, 0, o);

    FrameSession session(first, 0, o, SessionRows::Keep);
    const FrameImages got = session.images(second.blends);
    const RowSubset subset{3, 1};
    const FrameImages rows = session.images(second.blends, subset);
    EXPECT_EQ(got.result.stats.rays, uint64_t(2 * W * H));
    EXPECT_EQ(rows.result.stats.rays, uint64_t(2 * W * subset.count(H)));
    for (size_t e = 0; e < 2; ++e)
        for (size_t c = 0; c < want.eyes[e].channels.size(); ++c) {
            const auto& w = want.eyes[e].channels[c].values;
            EXPECT_EQ(got.eyes[e].channels[c].values, w) << want.eyes[e].channels[c].spec.name;
            const auto& sub = rows.eyes[e].channels[c].values;
            for (int y = 0; y < H; ++y)
                for (int x = 0; x < W; ++x) {
                    const size_t i = size_t(y * W + x);
                    EXPECT_EQ(sub[i], subset.has(y) ? w[i] : 0.0f) << x << "," << y;
                }
        }
    // The blends matter: the shot's own give other pixels.
    EXPECT_NE(session.images(first.blends).eyes[0].channels[0].values,
              got.eyes[0].channels[0].values);
    EXPECT_FALSE(std::filesystem::exists(dir_ / "out"));
    EXPECT_THROW(session.images(second.blends, RowSubset{2, 2}), Error);

    CancelFlag stop{15};
    try {
        session.images(second.blends, {}, &stop);
        ADD_FAILURE() << "not cancelled";
    } catch (const Cancelled& c) {
        EXPECT_EQ(c.reason(), 15);
    }
}

// A shot without a camera takes it from its first render's header (display window,
// multirig:focal_px) when it is loaded with a frame, once: the rigs given by convergence get
// h = f*b/zc from it. Loaded without a frame, nothing is opened and the shot has no camera
// (their HIT unknown), which the frame job refuses.
TEST_F(FrameJob, CameraAndConvergenceHitComeFromTheFirstRender) {
    DeepRows d = make_rows([](int, int) -> std::vector<S> { return {{5, 5, 1.0f, 0.5f}}; });
    std::string f = write("still.exr", d);
    write("seq.0007.exr", d);
    json j = shot(f, f, f, f);
    j.erase("camera");
    j["rigs"][1].erase("hit_px");
    j["rigs"][1]["convergence"] = 8.0;
    const std::string p = (dir_ / "shot.json").string();
    std::ofstream(p) << j.dump();
    const Shot s = load_shot(p, 0);
    ASSERT_TRUE(s.camera);
    EXPECT_EQ(s.camera->width, W);
    EXPECT_EQ(s.camera->height, H);
    EXPECT_EQ(s.camera->focal_px, F);
    EXPECT_EQ(s.camera->cx, W / 2.0);
    EXPECT_EQ(s.rigs[0].rig.hit_px, 0.0);
    EXPECT_DOUBLE_EQ(s.rigs[1].rig.hit_px, F * 0.2 / 8.0);
    EXPECT_FALSE(run_frame(s, 0, {}).written.empty());

    j["rigs"][0]["left"] = (dir_ / "seq.####.exr").string();
    std::ofstream(p) << j.dump();
    const Shot names_only = load_shot(p);
    EXPECT_FALSE(names_only.camera);
    EXPECT_TRUE(std::isnan(names_only.rigs[1].rig.hit_px));
    // The frame job resolves each frame's camera from that frame's renders (frame_rigs.h).
    const FrameResult r7 = run_frame(names_only, 7, {});
    EXPECT_FALSE(r7.written.empty());
    EXPECT_EQ(r7.rigs.camera.focal_px, F);
    EXPECT_DOUBLE_EQ(r7.rigs.rigs[1].hit_px, F * 0.2 / 8.0);
    EXPECT_EQ(load_shot(p, 7).camera->focal_px, F);
    EXPECT_THROW(load_shot(p, 8), Error);  // seq.0008.exr: missing input
}

// Renders made with another focal length are refused, naming the file and both values.
TEST_F(FrameJob, AFocalLengthMismatchIsRefused) {
    DeepRows d = make_rows([](int, int) -> std::vector<S> { return {{5, 5, 1.0f, 0.5f}}; });
    std::string good = write("good.exr", d), bad = write("bad.exr", d, 2 * F);
    try {
        run(shot(good, good, bad, good));
        FAIL() << "no error";
    } catch (const Error& e) {
        // The pair's headers are read first: rig b's eyes differ (frame_rigs.h).
        EXPECT_EQ(e.where(), (dir_ / "shot.json").string() + ": rigs[1] (b), frame 0");
        EXPECT_NE(std::string(e.what()).find("focal lengths differ: 40 px and 20 px"),
                  std::string::npos)
            << e.what();
        EXPECT_NE(std::string(e.what()).find("bad.exr"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(std::filesystem::exists(dir_ / "out/left.exr"));
}

// A stop request (the CLI's SIGTERM handler sets the flag) ends the frame at the next block:
// Cancelled, and none of its outputs or temporary files is left.
TEST_F(FrameJob, CancelStopsAtTheNextBlockAndLeavesNoFile) {
    DeepRows l = make_rows([](int x, int y) -> std::vector<S> {
        return {{float(10 + x + y), float(10 + x + y), 0.4f, 0.1f}};
    });
    const std::string a = write("l.exr", l);
    std::string p = (dir_ / "shot.json").string();
    std::ofstream(p) << shot(a, a, a, a).dump();
    CancelFlag stop{0};
    FrameJobOptions o;
    o.block_rows = 2;
    o.threads = 1;
    o.cancel = &stop;
    int blocks = 0;
    o.progress = [&](int, int) {
        ++blocks;
        stop = 15;  // after the first block (SIGTERM's number)
    };
    try {
        run_frame(load_shot(p), 0, o);
        ADD_FAILURE() << "not cancelled";
    } catch (const Cancelled& c) {
        EXPECT_EQ(c.reason(), 15);
    }
    EXPECT_EQ(blocks, 1);
    EXPECT_TRUE(test::list_dir(dir_ / "out").empty()) << test::list_dir(dir_ / "out").size();
}

}  // namespace
}  // namespace multirig
