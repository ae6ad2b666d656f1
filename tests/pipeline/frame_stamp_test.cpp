// Frame stamps (frame_stamp.h): written after the outputs, current until an input, the shot, the
// engine or an output changes; `composite --skip-done` keeps current frames untouched.
#include "multirig/pipeline/frame_stamp.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <fstream>
#include <functional>
#include <thread>

#include "support/frame_sequence.h"
#include "support/test_support.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

class FrameStamp : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        tmp_ = new test::TempDir;
        seq_ = new test::FrameSequence(test::make_frame_sequence(tmp_->path(), 1, 2));
    }
    static void TearDownTestSuite() {
        delete seq_;
        delete tmp_;
    }
    void SetUp() override {
        fs::remove_all(seq_->dir / "comp");
        fs::remove_all(frame_stamp_folder(seq_->shot.string()));
    }
    static Shot shot() { return load_shot(seq_->shot.string(), 1); }
    static FrameResult write_frame(int frame) {
        FrameJobOptions o;
        o.threads = 1;
        o.stamp = true;
        return run_frame(shot(), frame, o);
    }
    static StampCheck check(int frame, FrameJobOptions o = {}) {
        return check_frame_stamp(shot(), frame, o);
    }
    // Moves a file's modification time forward (as a re-render or an edit does).
    static void touch(const fs::path& p) {
        fs::last_write_time(p, fs::last_write_time(p) + std::chrono::seconds(5));
    }

    static test::TempDir* tmp_;
    static test::FrameSequence* seq_;
};
test::TempDir* FrameStamp::tmp_ = nullptr;
test::FrameSequence* FrameStamp::seq_ = nullptr;

}  // namespace

TEST_F(FrameStamp, RecordsInputsOutputsAndStatistics) {
    EXPECT_EQ(frame_stamp_path(seq_->shot.string(), 12).filename(), "0012.json");
    EXPECT_EQ(check(1).state, StampState::Missing);
    const FrameResult r = write_frame(1);
    const StampCheck c = check(1);
    ASSERT_EQ(c.state, StampState::Done) << c.reason;
    const json& s = c.stamp;
    EXPECT_EQ(s["frame"], 1);
    EXPECT_EQ(s["key"]["version"], MULTIRIG_VERSION);
    EXPECT_EQ(s["key"]["engine"], "auto");
    EXPECT_EQ(s["key"]["inputs"].size(), 4u);  // two rigs, two eyes, one pass each
    EXPECT_EQ(s["key"]["inputs"][0]["size"].get<long long>(),
              (long long)fs::file_size(seq_->dir / "renders/fg.left.0001.exr"));
    ASSERT_EQ(s["outputs"].size(), r.written.size());
    for (const auto& out : s["outputs"]) EXPECT_TRUE(fs::exists(out["path"].get<std::string>()));
    EXPECT_EQ(s["stats"]["rays"].get<double>(), 2.0 * 64 * 28);
    EXPECT_EQ(s["threads"], 1);
    EXPECT_GT(s["written_unix"].get<double>(), 1.6e9);
    EXPECT_EQ(check(2).state, StampState::Missing);
}

TEST_F(FrameStamp, StaleWhenAnInputTheShotTheEngineOrAnOutputChanges) {
    write_frame(1);
    ASSERT_EQ(check(1).state, StampState::Done);
    FrameJobOptions splat;
    splat.engine = EngineKind::Splat;
    EXPECT_EQ(check(1, splat).state, StampState::Stale);
    EXPECT_EQ(check(1, splat).reason, "engine was auto, now splat");

    touch(seq_->dir / "comp/left.0001.exr");
    StampCheck c = check(1);
    EXPECT_EQ(c.state, StampState::Stale);
    EXPECT_NE(c.reason.find("left.0001.exr changed since it was written"), std::string::npos)
        << c.reason;
    write_frame(1);
    fs::remove(seq_->dir / "comp/preview.0001.sbs.png");
    EXPECT_NE(check(1).reason.find("is missing"), std::string::npos) << check(1).reason;

    write_frame(1);
    touch(seq_->dir / "frames/1/bg.right.exr");  // through the renders/ symlink
    c = check(1);
    EXPECT_EQ(c.state, StampState::Stale);
    EXPECT_NE(c.reason.find("input "), std::string::npos) << c.reason;
    EXPECT_NE(c.reason.find("bg.right.0001.exr changed"), std::string::npos) << c.reason;

    write_frame(1);
    const std::string text = test::file_bytes(seq_->shot);
    std::ofstream(seq_->shot) << json::parse(text).dump(4);  // the same shot, laid out anew
    EXPECT_EQ(check(1).state, StampState::Done);
    json changed = json::parse(text);
    changed["blends"][0]["end"] = 55.0;
    std::ofstream(seq_->shot) << changed.dump();
    EXPECT_EQ(check(1).reason, "the shot file changed");
    std::ofstream(seq_->shot) << text;

    std::ofstream(frame_stamp_path(seq_->shot.string(), 1)) << "{\"frame\": ";
    EXPECT_EQ(check(1).state, StampState::Stale);
    EXPECT_NE(check(1).reason.find("damaged"), std::string::npos);
}

TEST_F(FrameStamp, CompositeSkipDoneRedoesOnlyWhatChanged) {
    const std::string cmd = "composite " + seq_->shot.string() + " --frames 1-2 --threads 1";
    auto r = test::run_cli(cmd);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::vector<fs::file_time_type> before;
    for (int f : {1, 2})
        for (const auto& p : seq_->outputs(f)) before.push_back(fs::last_write_time(p));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    touch(seq_->dir / "frames/2/fg.left.exr");
    r = test::run_cli(cmd + " --skip-done --stats " + (seq_->dir / "stats.json").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.err.find("frame 1 (1/2) done before (its stamp matches), skipped"),
              std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("frame 2 (2/2) done in"), std::string::npos) << r.err;
    // Frame 1 untouched, frame 2 rewritten; both current now.
    for (size_t i = 0; i < 4; ++i) EXPECT_EQ(fs::last_write_time(seq_->outputs(1)[i]), before[i]);
    EXPECT_NE(fs::last_write_time(seq_->outputs(2)[0]), before[4]);
    EXPECT_EQ(check(1).state, StampState::Done);
    EXPECT_EQ(check(2).state, StampState::Done);
    std::ifstream sf(seq_->dir / "stats.json");
    const json stats = json::parse(sf);
    ASSERT_EQ(stats.size(), 2u);
    EXPECT_TRUE(stats[0].value("skipped", false));
    EXPECT_EQ(stats[0]["rays"].get<double>(), 2.0 * 64 * 28);  // from the stamp
    EXPECT_FALSE(stats[1].value("skipped", false));
}

}  // namespace multirig

namespace multirig {

// Issue 35: a stamp is done only if it reads through the hardened JSON reader, has the fields
// the readers use with their types, and lists every output of the frame. Anything else is a
// damaged stamp, redone, its reason naming it ("frame": "x" made --skip-done, farm status and
// the report fail with nlohmann's "type_error.306"; "outputs": [] counted as done).
TEST_F(FrameStamp, DamagedStampsAreRedoneAndNamed) {
    const std::string stamp = frame_stamp_path(seq_->shot.string(), 1).string();
    const auto damaged_by = [&](const std::function<void(json&)>& damage, const std::string& why) {
        SCOPED_TRACE(why);
        write_frame(1);
        json s = json::parse(test::file_bytes(stamp));
        damage(s);
        std::ofstream(stamp) << s.dump();
        const StampCheck c = check(1);
        EXPECT_EQ(c.state, StampState::Stale);
        EXPECT_TRUE(c.damaged);
        EXPECT_EQ(c.reason.rfind("the stamp " + stamp + " is damaged (", 0), 0u) << c.reason;
        EXPECT_NE(c.reason.find(why), std::string::npos) << c.reason;
        EXPECT_TRUE(c.stamp.is_null());
    };
    damaged_by([](json& s) { s["frame"] = "x"; }, "its frame is not 1");
    damaged_by([](json& s) { s["outputs"] = json::array(); }, "does not list the output");
    damaged_by([](json& s) { s["outputs"][0]["size"] = "big"; }, "not a list of files");
    damaged_by([](json& s) { s["seconds"] = "x"; }, "wrong type");
    write_frame(1);  // a key's fields are compared, not trusted
    json s = json::parse(test::file_bytes(stamp));
    s["key"]["version"] = 3;
    std::ofstream(stamp) << s.dump();
    EXPECT_EQ(check(1).reason, "written by multirig 3, this is " MULTIRIG_VERSION);

    fs::remove(stamp);
    ASSERT_EQ(::mkfifo(stamp.c_str(), 0600), 0);  // read without blocking
    const StampCheck c = check(1);
    EXPECT_TRUE(c.damaged);
    EXPECT_NE(c.reason.find("not a regular file"), std::string::npos) << c.reason;
    fs::remove(stamp);
}

// Through the CLI: --skip-done warns, naming the stamp, and redoes the frame; farm status says
// the frame is stale (one line each, no library text).
TEST_F(FrameStamp, CompositeSkipDoneRedoesADamagedStampWithAWarning) {
    write_frame(1);
    const std::string stamp = frame_stamp_path(seq_->shot.string(), 1).string();
    json s = json::parse(test::file_bytes(stamp));
    s["frame"] = "x";
    std::ofstream(stamp) << s.dump();
    const auto r = test::run_cli("composite " + seq_->shot.string() + " --frames 1 --skip-done");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.err.find("multirig: warning: the stamp " + stamp + " is damaged"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(r.err.find("json.exception"), std::string::npos) << r.err;
    EXPECT_EQ(check(1).state, StampState::Done);
    s = json::parse(test::file_bytes(stamp));
    s["outputs"] = json::array();
    std::ofstream(stamp) << s.dump();
    const auto st = test::run_cli("farm status " + seq_->shot.string() + " --frames 1");
    EXPECT_EQ(st.err.find("json.exception"), std::string::npos) << st.err;
    EXPECT_NE(st.out.find("damaged"), std::string::npos) << st.out;
}

}  // namespace multirig
