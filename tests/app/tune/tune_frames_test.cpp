// `multirig tune` across a shot's frames (app/tune/tune_frames.h, docs/tune.md "Frames"): each
// frame's image is that frame's own composite (the frames differ, so a wrong frame fails), the
// kept frames are bounded and hold the current one and its neighbours, a frame outside the range
// is refused, and over HTTP a frame switch under a change in flight gives the new frame's image.
#include "multirig/app/tune/tune_frames.h"

#include <gtest/gtest.h>
#include <httplib.h>

#include <chrono>
#include <cstring>
#include <nlohmann/json.hpp>
#include <thread>

#include "multirig/app/tune/tune_server.h"
#include "multirig/app/tune/tune_session.h"
#include "multirig/base/error.h"
#include "support/frame_sequence.h"
#include "support/test_support.h"

namespace multirig {
namespace {

using nlohmann::json;
using test::TempDir;

class TuneFramesTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        dir_ = new TempDir;
        sequence_ = new test::FrameSequence(test::make_frame_sequence(dir_->path(), 1, 6));
    }
    static void TearDownTestSuite() {
        delete sequence_;
        delete dir_;
    }
    static std::vector<int> range() { return {1, 2, 3, 4, 5, 6}; }
    static FrameJobOptions options() {
        FrameJobOptions o;
        o.threads = 2;
        return o;
    }
    // The frame composited on its own, as the session composites it (with the heat map's
    // parallax channel): the expected image.
    static FrameImages alone(int frame, const std::vector<BlendSettings>& blends) {
        Shot shot = load_shot(sequence_->shot.string(), frame);
        shot.output.parallax = true;
        FrameSession s(shot, frame, options(), SessionRows::Keep);
        return s.images(blends);
    }
    static std::vector<float> left_values(const FrameImages& images) {
        std::vector<float> out;
        for (const FlatChannel& c : images.eyes[0].channels)
            out.insert(out.end(), c.values.begin(), c.values.end());
        return out;
    }
    // Waits (a hang guard, not a timing) until the session keeps exactly `frames`.
    static void wait_until_kept(const TuneSession& s, const std::vector<int>& frames) {
        const auto t0 = std::chrono::steady_clock::now();
        while (s.kept_frames() != frames &&
               std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        EXPECT_EQ(s.kept_frames(), frames);
    }

    // A render's answer: its status, meta header and body (status 0: no answer).
    struct Answer {
        int status = 0;
        json meta;
        std::string body;
    };
    static Answer render(httplib::Client& c, const json& values) {
        const auto r = c.Post("/api/render?view=left&step=1", values.dump(), "application/json");
        if (!r) return {};
        Answer a{r->status, nullptr, r->body};
        if (r->status == 200) a.meta = json::parse(r->get_header_value("X-Multirig-Meta"));
        return a;
    }

    static TempDir* dir_;
    static test::FrameSequence* sequence_;
};
TempDir* TuneFramesTest::dir_ = nullptr;
test::FrameSequence* TuneFramesTest::sequence_ = nullptr;

TEST_F(TuneFramesTest, EachFrameIsItsOwnComposite) {
    TuneSession session(sequence_->shot.string(), range(), 2, options());
    std::vector<BlendSettings> blends = session.saved();
    blends[0].start = 25;
    for (const int frame : {2, 5, 3}) {
        const auto got = session.composite(frame, blends, {}, nullptr);
        EXPECT_EQ(session.frame(), frame);
        EXPECT_EQ(left_values(*got), left_values(alone(frame, blends))) << frame;
        EXPECT_TRUE(session.histogram(frame).is_object()) << frame;
    }
    // The frames differ (each its own jitter seed): a wrong frame would fail above.
    EXPECT_NE(left_values(alone(2, blends)), left_values(alone(3, blends)));
}

TEST_F(TuneFramesTest, KeepsTheCurrentFrameAndItsNeighboursBounded) {
    TuneSession session(sequence_->shot.string(), range(), 1, options(), 3);
    wait_until_kept(session, {1, 2, 3});  // at the range's start: the two after it
    for (const int frame : {4, 6, 2}) {
        session.composite(frame, session.saved(), RowSubset{4, 0}, nullptr);
        const std::vector<int> kept = session.kept_frames();
        EXPECT_LE(kept.size(), 3u);
        EXPECT_NE(std::find(kept.begin(), kept.end(), frame), kept.end()) << frame;
    }
    wait_until_kept(session, {1, 2, 3});
    session.composite(4, session.saved(), RowSubset{4, 0}, nullptr);
    wait_until_kept(session, {3, 4, 5});
    session.composite(6, session.saved(), RowSubset{4, 0}, nullptr);
    wait_until_kept(session, {4, 5, 6});  // at the range's end: the two before it
}

TEST_F(TuneFramesTest, AFrameOutsideTheRangeIsRefused) {
    TuneSession session(sequence_->shot.string(), {2, 3, 4}, 3, options());
    json values = json::parse(session.state().dump())["saved"];
    for (const json& frame : {json(1), json(7), json("3"), json(3.5), json(1e12)}) {
        values["frame"] = frame;
        const TuneCheck c = session.check(values);
        ASSERT_EQ(c.refusals.size(), 1u) << frame;
        EXPECT_EQ(c.refusals[0].field, "frame") << frame;
    }
    values["frame"] = 4;
    const TuneCheck c = session.check(values);
    EXPECT_TRUE(c.ok());
    EXPECT_EQ(c.frame, 4);
    EXPECT_EQ(c.rigs.size(), 2u);
    EXPECT_EQ(session.state()["frames"], json({2, 3, 4}));
    EXPECT_THROW(TuneSession(sequence_->shot.string(), {2, 3, 4}, 5, options()), Error);
}

// A change at one frame, then at once a switch to another frame with other values (neither
// kept: a session that keeps one frame): the newest answer is the new frame's image with its
// values, and the older one is either its own frame's or superseded (409), never a mix.
TEST_F(TuneFramesTest, AFrameSwitchUnderAChangeInFlightGivesThatFramesImage) {
    TuneSession session(sequence_->shot.string(), range(), 1, options(), 1);
    TuneServer server(session, {});
    std::thread serving([&] { server.serve(); });
    auto client = [&] {
        auto c = std::make_unique<httplib::Client>("127.0.0.1", server.port());
        c->set_read_timeout(60);
        c->set_default_headers({{"X-Multirig-Token", server.token()}});
        return c;
    };
    auto c1 = client(), c2 = client();
    json a = json::parse(session.state().dump())["saved"], b = a;
    b["blends"][0]["start"] = 30.0;
    for (const auto& [from, to] : std::vector<std::pair<int, int>>{{3, 6}, {6, 2}, {2, 5}}) {
        a["frame"] = from;
        b["frame"] = to;
        Answer first, newest;
        // The older request is sent first; should the newer one still reach the server first
        // (the threads' order is the system's), it is superseded (409) and the pair is sent
        // again.
        for (int attempt = 0; attempt < 20 && newest.status != 200; ++attempt) {
            std::thread older([&] { first = render(*c1, a); });
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
            newest = render(*c2, b);
            older.join();
        }
        ASSERT_EQ(newest.status, 200) << newest.body;
        EXPECT_EQ(newest.meta["frame"], to);
        if (first.status == 200) EXPECT_EQ(first.meta["frame"], from);
        else EXPECT_EQ(first.status, 409) << first.body;
        // The last whole frame composited is the newest one's, if the older one did not finish
        // after it: ask for the newest again (cached), then compare its raw rows.
        ASSERT_EQ(c2->Post("/api/render?view=left&step=1", b.dump(), "application/json")->status,
                  200);
        const auto raw = c2->Get("/api/raw?eye=left");
        ASSERT_EQ(raw->status, 200);
        const std::vector<float> want = left_values(alone(to, session.check(b).blends));
        ASSERT_EQ(raw->body.size(), want.size() * sizeof(float));
        EXPECT_EQ(std::memcmp(raw->body.data(), want.data(), raw->body.size()), 0) << to;
    }
    server.stop();
    serving.join();
}

}  // namespace
}  // namespace multirig
