// The tune page's keys (app/tune/tune_keys.h): the page's keys are evaluated at the frame as the
// shot file's are (a keyed frame's image is the still shot's of that frame's values, bit for
// bit), a bad key is a refusal naming its value, and Save writes exactly the page's keys (or the
// number when a value is no longer keyed), changing nothing else in the file.
#include "multirig/app/tune/tune_keys.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "multirig/app/tune/tune_session.h"
#include "support/frame_sequence.h"
#include "support/test_support.h"

namespace multirig {
namespace {

using nlohmann::json;
using test::TempDir;

class TuneKeysTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        dir_ = new TempDir;
        sequence_ = new test::FrameSequence(test::make_frame_sequence(dir_->path(), 1, 3));
        shot_ = json::parse(test::file_bytes(sequence_->shot));
    }
    static void TearDownTestSuite() {
        delete sequence_;
        delete dir_;
    }
    // The sequence's shot with blends[0].start keyed (linear 20 at frame 1 to 26 at frame 3),
    // as a file of its own.
    std::string keyed_shot() const {
        json j = shot_;
        j["blends"][0]["start"] = {{"keys", {{1, 20.0}, {3, 26.0}}}, {"interp", "linear"}};
        const std::string file = (sequence_->dir / "keyed.json").string();
        std::ofstream(file) << j.dump(2) << "\n";
        return file;
    }
    static FrameJobOptions options() {
        FrameJobOptions o;
        o.threads = 2;
        return o;
    }
    static json page_values(const TuneSession& s, int frame) {
        json v = s.state()["saved"];
        v["frame"] = frame;
        return v;
    }

    static TempDir* dir_;
    static test::FrameSequence* sequence_;
    static json shot_;
};
TempDir* TuneKeysTest::dir_ = nullptr;
test::FrameSequence* TuneKeysTest::sequence_ = nullptr;
json TuneKeysTest::shot_;

TEST_F(TuneKeysTest, TheFilesKeysAreEvaluatedAtTheFrame) {
    const std::string file = keyed_shot();
    TuneSession session(file, {1, 2, 3}, 2, options());
    const json state = session.state();
    ASSERT_EQ(state["keys"].size(), 1u);
    EXPECT_EQ(state["keys"][0]["path"], "blends[0].start");
    EXPECT_EQ(state["saved"]["blends"][0]["start"], 23.0);  // halfway
    EXPECT_EQ(session.saved_at(3)[0].start, 26.0);
    EXPECT_EQ(session.saved()[0].start, 23.0);  // at the frame tune opened at
    for (const int frame : {1, 2, 3}) {
        const TuneCheck c = session.check(page_values(session, frame));
        ASSERT_TRUE(c.ok()) << frame;
        EXPECT_EQ(c.blends[0].start, 20.0 + 3.0 * (frame - 1)) << frame;
        ASSERT_EQ(c.curves.size(), 1u);
        EXPECT_EQ(c.curves[0]["frames"], json({1, 2, 3}));
    }
    // The keyed frame's image is the still shot's with that frame's value, bit for bit.
    const TuneCheck c = session.check(page_values(session, 2));
    const auto keyed = session.composite(2, c.blends, {}, nullptr);
    Shot still = load_shot(sequence_->shot.string(), 2);
    still.output.parallax = true;
    still.blends[0].start = 23.0;
    const FrameImages want = FrameSession(still, 2, options(), SessionRows::Keep).images(still.blends);
    for (size_t k = 0; k < want.eyes[0].channels.size(); ++k)
        EXPECT_EQ(keyed->eyes[0].channels[k].values, want.eyes[0].channels[k].values) << k;
}

TEST_F(TuneKeysTest, ThePagesKeysWinAndABadKeyIsARefusal) {
    TuneSession session(sequence_->shot.string(), {1, 2, 3}, 1, options());
    json v = page_values(session, 3);
    v["keys"] = {{{"path", "blends[0].ratio"}, {"interp", "step"}, {"keys", {{1, 1.0}, {3, 2.0}}}}};
    TuneCheck c = session.check(v);
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c.blends[0].ratio, 2.0);
    v["frame"] = 2;
    EXPECT_EQ(session.check(v).blends[0].ratio, 1.0);  // step: held until the next key
    struct Bad {
        json keys;
        std::string field;
    };
    const std::vector<Bad> bad = {
        {{{{"path", "blends[0].start"}, {"keys", {{2, 20.0}, {2, 21.0}}}}}, "blends[0].start.keys[1]"},
        {{{{"path", "blends[0].start"}, {"keys", json::array()}}}, "blends[0].start"},
        {{{{"path", "blends[0].shape"}, {"keys", {{1, 1.0}}}}}, "blends[0].shape"},
        {{{{"path", "blends[1].start"}, {"keys", {{1, 1.0}}}}}, "blends[1].start"},
        {{{{"path", "rigs[0].interaxial"}, {"keys", {{1, 1.0}}}}}, "rigs[0].interaxial"},
        {{{{"path", "blends[0].start"}, {"keys", {{1, 20.0}}}, {"interp", "cubic"}}},
         "blends[0].start"},
        {{{{"path", "blends[0].start"}, {"keys", {{1, 70.0}}}}}, "blends[0]"},  // start > end
        {json::object(), "keys"},
    };
    for (const Bad& b : bad) {
        v["keys"] = b.keys;
        c = session.check(v);
        ASSERT_EQ(c.refusals.size(), 1u) << b.keys.dump();
        EXPECT_EQ(c.refusals[0].field.rfind(b.field, 0), 0u)
            << b.keys.dump() << ": " << c.refusals[0].field << ": " << c.refusals[0].message;
    }
}

TEST_F(TuneKeysTest, SaveWritesExactlyThePagesKeysAndNothingElse) {
    const std::string file = keyed_shot();
    const std::string before = test::file_bytes(file);
    TuneSession session(file, {1, 2, 3}, 1, options());
    json v = page_values(session, 1);
    // The start's second key moved, tension keyed at frame 2.
    v["keys"] = {{{"path", "blends[0].start"}, {"interp", "smooth"}, {"keys", {{1, 20.0}, {2, 24.5}}}},
                 {{"path", "blends[0].tension"}, {"interp", "linear"}, {"keys", {{2, 0.5}}}}};
    TuneCheck c = session.check(v);
    ASSERT_TRUE(c.ok()) << c.refusals[0].message;
    TuneSession::SaveDraft d = session.draft_save(c.blends, c.keys);
    ASSERT_EQ(d.changed.size(), 2u) << d.diff;
    session.save(d);
    json after = json::parse(test::file_bytes(file)), want = json::parse(before);
    want["blends"][0]["start"] = {{"keys", {{1, 20.0}, {2, 24.5}}}, {"interp", "smooth"}};
    want["blends"][0]["tension"] = {{"keys", {{2, 0.5}}}, {"interp", "linear"}};
    EXPECT_EQ(after, want);
    // The file reads back with the page's keys.
    const Shot reread = load_shot(file, 1);
    ASSERT_EQ(reread.keys.size(), 2u);
    EXPECT_EQ(tune_keys_json(reread.keys), tune_keys_json(c.keys));
    // No longer keyed: the value at the frame, as a number; a Save with nothing changed is none.
    v = page_values(session, 2);
    v["blends"][0]["start"] = 24.5;  // what the page shows at frame 2
    v["keys"] = {{{"path", "blends[0].tension"}, {"interp", "linear"}, {"keys", {{2, 0.5}}}}};
    c = session.check(v);
    ASSERT_TRUE(c.ok());
    session.save(session.draft_save(c.blends, c.keys));
    after = json::parse(test::file_bytes(file));
    EXPECT_EQ(after["blends"][0]["start"], 24.5);
    EXPECT_EQ(after["blends"][0]["tension"], want["blends"][0]["tension"]);
    EXPECT_TRUE(session.draft_save(c.blends, c.keys).changed.empty());
}

}  // namespace
}  // namespace multirig
