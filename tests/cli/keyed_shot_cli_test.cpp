// Keyed shots through the CLI: every frame checked before the first is written, stamps that
// redo only the frames a moved key changes, and hostile keys refused in one line, exit 2, in
// bounded time and memory.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "multirig/base/json.h"
#include "multirig/pipeline/shot_keys.h"
#include "support/child_run.h"
#include "support/test_support.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;
using test::run_cli;

namespace {

// The castle move's frames 1, 17, 33, 49 at 128x54, once for the suite.
class KeyedShotCli : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        dir_ = new test::TempDir();
        const auto r = run_cli("render --scene castle --frames 1-49x16 --size 128x54 --spp 1 -o " +
                               dir_->path().string());
        ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    static void TearDownTestSuite() { delete dir_; }
    static fs::path move_file() { return dir_->path() / "castle-move.shot.json"; }

    // The move with `edit` applied, written to DIR/name.
    static std::string write_shot(const std::string& name, const std::function<void(json&)>& edit) {
        json shot = load_json_file(move_file().string());
        edit(shot);
        const fs::path path = dir_->path() / name;
        std::ofstream(path) << shot.dump(2);
        return path.string();
    }

    // The frames a --skip-done run composited again.
    static std::vector<int> redone(const std::string& err) {
        std::vector<int> frames;
        const std::regex done(R"(frame (\d+) \(\d+/\d+\) done in)");
        for (std::sregex_iterator it(err.begin(), err.end(), done), end; it != end; ++it)
            frames.push_back(std::stoi((*it)[1]));
        return frames;
    }

    static test::TempDir* dir_;
};
test::TempDir* KeyedShotCli::dir_ = nullptr;

void expect_refused(const std::vector<std::string>& args, const std::string& line_start) {
    const test::ChildRun r = test::run_measured(args, 60);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line: " << r.err;
    EXPECT_EQ(r.err.rfind(line_start, 0), 0u) << r.err;
    EXPECT_LT(r.peak_mib, test::kRefusalMaxMiB) << r.err;
}

}  // namespace

// Linear keys at 1, 17, 33, 49: moving the key at 33 changes frames 18-48 only, so of the run's
// frames only 33 is composited again.
TEST_F(KeyedShotCli, MovingAKeyRedoesOnlyTheFramesItChanges) {
    const auto keyed = [](double at33) {
        return [at33](json& s) {
            s["blends"][0]["start"] = {{"keys", {{1, 20.0}, {17, 19.0}, {33, at33}, {49, 17.0}}},
                                       {"interp", "linear"}};
            s["output"] = {{"left", "stamped/l.####.exr"}};
        };
    };
    const std::string shot = write_shot("stamped.json", keyed(18.0));
    auto r = run_cli("composite " + shot + " --frames 1-49x16 --skip-done");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(redone(r.err), (std::vector<int>{1, 17, 33, 49}));
    r = run_cli("composite " + shot + " --frames 1-49x16 --skip-done");
    EXPECT_EQ(redone(r.err), std::vector<int>{}) << r.err;
    write_shot("stamped.json", keyed(17.5));
    r = run_cli("composite " + shot + " --frames 1-49x16 --skip-done");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(redone(r.err), std::vector<int>{33}) << r.err;
    const json stamp = load_json_file((dir_->path() / "stamped.stamps/0033.json").string());
    EXPECT_EQ(stamp["key"]["shot"]["blends"][0]["start"], 17.5);
    EXPECT_EQ(stamp["rigs"]["blends"][0]["start"], 17.5);
}

// A frame whose values break the blend rules stops the run before the first frame is written,
// and farm submit refuses it before anything is queued.
TEST_F(KeyedShotCli, ABadFrameIsRefusedBeforeAnythingIsWritten) {
    const std::string shot = write_shot("bad.json", [](json& s) {
        s["blends"][0]["end"] = {{"keys", {{1, 60.0}, {17, 58.0}, {33, 10.0}}}};
        s["output"] = {{"left", "bad/l.####.exr"}};
    });
    const std::vector<std::string> before = test::list_dir(dir_->path());
    for (const std::string cmd : {"composite", "farm submit"}) {
        SCOPED_TRACE(cmd);
        std::vector<std::string> args;
        std::istringstream words(cmd);
        for (std::string w; words >> w;) args.push_back(w);
        args.insert(args.end(), {shot, "--frames", "1-49x16"});
        if (cmd == "farm submit") args.push_back("--dry-run");
        expect_refused(args, "multirig: " + shot + ": blends[0]: frame 33: start (");
        EXPECT_EQ(test::list_dir(dir_->path()), before) << cmd;
    }
}

// analyze --frames against the oracle of the still shot of each frame: its start, end and the
// rigs' parallax at the blend's ends, as `analyze --frame N` of that still shot gives them.
TEST_F(KeyedShotCli, AnalyzeFramesGivesEachFramesStillAnalysis) {
    const fs::path svg = dir_->path() / "frames.svg";
    auto r = run_cli("analyze " + move_file().string() + " --frames 1-49x16 --json --svg " +
                     svg.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json frames = json::parse(r.out);
    ASSERT_EQ(frames.size(), 4u);
    std::set<double> starts;
    for (const json& f : frames) {
        const int frame = f["frame"];
        SCOPED_TRACE(frame);
        const std::string still = write_shot("still.json", [frame](json& s) {
            s = shot_json_at(s, frame);
        });
        const auto one = run_cli("analyze " + still + " --frame " + std::to_string(frame) +
                                 " --json");
        ASSERT_EQ(one.exit_code, 0) << one.err;
        const json b = json::parse(one.out)["blends"][0];
        EXPECT_EQ(f["blends"][0]["start"], b["start"]);
        EXPECT_EQ(f["blends"][0]["end"], b["end"]);
        EXPECT_NEAR(f["blends"][0]["p_start"].get<double>(), b["p_near_start"].get<double>(), 1e-9);
        EXPECT_NEAR(f["blends"][0]["p_end"].get<double>(), b["p_far_end"].get<double>(), 1e-9);
        EXPECT_EQ(f["rigs"][0]["interaxial"], shot_json_at(load_json_file(move_file().string()),
                                                            frame)["rigs"][0]["interaxial"]);
        starts.insert(f["blends"][0]["start"].get<double>());
    }
    EXPECT_EQ(starts.size(), 4u);  // the keys move the blend
    std::ifstream in(svg);
    const std::string text{std::istreambuf_iterator<char>(in), {}};
    for (const char* line : {"blend-start", "blend-end", "p-start", "p-end", "p-mid"})
        EXPECT_NE(text.find(std::string("class='") + line + "'"), std::string::npos) << line;
}

TEST_F(KeyedShotCli, HostileKeysAreOneLineAndExitTwo) {
    const std::string start = "multirig: ";
    const auto refused = [&](const std::string& name, const std::string& start_value,
                             const std::string& expected) {
        SCOPED_TRACE(name);
        const fs::path path = dir_->path() / name;
        json shot = load_json_file(move_file().string());
        const std::string marker = "\"KEYED\"";
        shot["blends"][0]["start"] = "KEYED";
        std::string text = shot.dump();
        text.replace(text.find(marker), marker.size(), start_value);
        std::ofstream(path) << text;
        expect_refused({"composite", path.string(), "--frames", "1-49x16"},
                       start + path.string() + expected);
    };
    std::string million = "{\"keys\": [";
    for (int f = 0; f < 1000000; ++f) million += (f ? ",[" : "[") + std::to_string(f) + ",20]";
    million += "]}";
    refused("million.json", million,
            ": blends[0].start.keys: lists more than 50000 elements");
    refused("nan.json", "{\"keys\": [[1, NaN]]}", ": invalid JSON");
    refused("huge-frame.json", "{\"keys\": [[1099511627776, 20]]}",
            ": blends[0].start.keys[0]: frame 1099511627776 is not a whole frame");
    refused("unsorted.json", "{\"keys\": [[10, 20], [5, 21]]}",
            ": blends[0].start.keys[1]: frame 5 is not after the previous key's 10");
    refused("duplicate.json", "{\"keys\": [[10, 20], [10, 21]]}",
            ": blends[0].start.keys[1]: frame 10 is not after the previous key's 10");
    refused("nested.json", "{\"keys\": [[1, {\"keys\": [[1, {\"keys\": [[1, 20]]}]]}]]}",
            ": blends[0].start.keys[0]: must be [frame, value], two numbers");
    std::string deep = "20";
    for (int i = 0; i < 100; ++i) deep = "{\"keys\": [[1, " + deep + "]]}";
    refused("deep.json", deep, ": nested deeper than 64 levels");
}

}  // namespace multirig
