// A shot on a real Slurm (scripts/slurm-up.sh starts a one-node cluster; scripts/test.sh does so
// for the suite): a 6-frame job array of 3 chunks gives the same bytes as a local composite, and
// a chunk cancelled before it ran is found missing, resumed alone, and nothing else is rewritten.
//
// Skipped, with the reason, when no slurmctld answers; with MULTIRIG_REQUIRE_FARM=1 (.ci/run)
// that is a failure instead.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <thread>

#include "multirig/io/flat_exr_reader.h"
#include "multirig/pipeline/shot_keys.h"
#include "support/frame_sequence.h"
#include "support/test_support.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;
using test::run_cli;
using test::run_shell;

namespace {

class FarmSlurm : public ::testing::Test {
  protected:
    void SetUp() override {
        const auto ping = run_shell("scontrol ping", 20);
        if (ping.out.find("is UP") != std::string::npos) {
            seq_ = test::make_frame_sequence(tmp_.path(), 1, 6);
            return;
        }
        const std::string why =
            "no slurmctld answers `scontrol ping` (SLURM_CONF=" +
            std::string(std::getenv("SLURM_CONF") ? std::getenv("SLURM_CONF") : "unset") +
            "); start one with `eval \"$(scripts/slurm-up.sh DIR)\"`, as scripts/test.sh does";
        const char* require = std::getenv("MULTIRIG_REQUIRE_FARM");
        if (require && std::string(require) == "1") FAIL() << why;
        GTEST_SKIP() << why;
    }

    // Submits and returns the array job id (the one line farm submit prints).
    std::string submit(const std::string& args) {
        auto r = run_cli("farm submit " + seq_.shot.string() + " " + args, 60);
        EXPECT_EQ(r.exit_code, 0) << r.err;
        std::string id = r.out.substr(0, r.out.find('\n'));
        EXPECT_FALSE(id.empty()) << r.out << r.err;
        return id;
    }

    // Waits until squeue lists neither job of the latest submission (array and collect job):
    // squeue's "Invalid job id" for jobs it has forgotten means finished too.
    void wait_for_jobs() {
        std::ifstream in(folder_ / "submissions.json");
        const json last = json::parse(in)["submissions"].back();
        const std::string ids = last["array_job_id"].get<std::string>() + "," +
                                last["collect_job_id"].get<std::string>();
        for (int i = 0; i < 300; ++i) {
            auto r = run_shell("squeue -h -j " + ids + " -o %i", 20);
            if (r.out.empty() &&
                (r.exit_code == 0 || r.err.find("Invalid job id") != std::string::npos))
                return;
            std::this_thread::sleep_for(std::chrono::seconds(1));
        }
        FAIL() << "jobs " << ids << " did not finish in 300 s:\n" << run_shell("squeue").out;
    }

    json status() {
        auto r = run_cli("farm status " + seq_.shot.string() + " --json");
        EXPECT_EQ(r.exit_code, 0) << r.err;
        return json::parse(r.out);
    }

    std::map<std::string, std::string> outputs_bytes() {
        std::map<std::string, std::string> b;
        for (int f = seq_.first; f <= seq_.last; ++f)
            for (const auto& p : seq_.outputs(f)) b[p.string()] = test::file_bytes(p);
        return b;
    }

    // Every output equals a local `multirig composite` of the same frames, byte for byte.
    void expect_same_as_local_composite() {
        const auto farm = outputs_bytes();
        auto r = run_cli(
            "composite " + seq_.shot.string() + " --frames " + seq_.frames() + " --threads 1", 120);
        ASSERT_EQ(r.exit_code, 0) << r.err;
        for (const auto& [path, bytes] : outputs_bytes()) {
            EXPECT_FALSE(farm.at(path).empty()) << path;
            EXPECT_TRUE(farm.at(path) == bytes) << path << " differs from the local composite";
        }
    }

    test::TempDir tmp_;
    test::FrameSequence seq_;
    fs::path folder_ = tmp_ / "shot-farm";
};

}  // namespace

TEST_F(FarmSlurm, JobArrayOfThreeChunksMatchesALocalComposite) {
    const std::string id = submit("--frames 1-6 --chunk 2 --cpus-per-task 1");
    wait_for_jobs();
    const json st = status();
    ASSERT_EQ(st["counts"]["done"], 6) << st.dump(2);
    for (const auto& f : st["frames"]) {
        // Each task ran on the one CPU Slurm bound it to: --threads 0 followed the allowance.
        EXPECT_EQ(f["threads"], 1) << f.dump();
        EXPECT_EQ(f["task"].get<std::string>().rfind(id + "_", 0), 0u) << f.dump();
    }
    for (int task = 0; task < 3; ++task)
        EXPECT_EQ(test::file_bytes(folder_ / "logs" / (id + "_" + std::to_string(task) + ".exit")),
                  "0\n");
    // The collect job wrote the report: one row per frame.
    const std::string html = test::file_bytes(folder_ / "report/index.html");
    EXPECT_EQ(test::count_of(html, "<tr class='frame'"), 6u);
    expect_same_as_local_composite();
}

TEST_F(FarmSlurm, CancelledChunkIsMissingAndResumedAlone) {
    const std::string id = submit("--frames 1-6 --chunk 2 --cpus-per-task 1 --hold");
    ASSERT_EQ(run_shell("scancel " + id + "_1").exit_code, 0);
    json st = status();
    EXPECT_EQ(st["counts"]["queued"], 4) << st.dump(2);
    EXPECT_EQ(st["counts"]["missing"], 2) << st.dump(2);
    ASSERT_EQ(run_shell("scontrol release " + id).exit_code, 0);
    wait_for_jobs();

    st = status();
    std::map<int, double> written;
    for (const auto& f : st["frames"]) {
        const int frame = f["frame"];
        const bool cancelled = frame == 3 || frame == 4;
        EXPECT_EQ(f["state"], cancelled ? "missing" : "done") << f.dump();
        if (!cancelled) written[frame] = f["written_unix"].get<double>();
    }
    ASSERT_EQ(written.size(), 4u);
    const auto before = outputs_bytes();

    const std::string resumed = submit("--resume --chunk 2");
    std::ifstream subs(folder_ / "submissions.json");
    const json all = json::parse(subs)["submissions"];
    ASSERT_EQ(all.size(), 2u);
    EXPECT_EQ(all[1]["chunks"], json::array({"3-4"}));
    EXPECT_EQ(all[1]["array_job_id"], resumed);
    wait_for_jobs();

    st = status();
    ASSERT_EQ(st["counts"]["done"], 6) << st.dump(2);
    for (const auto& f : st["frames"]) {
        const int frame = f["frame"];
        if (written.count(frame)) {
            // Written once: the same stamp, the same bytes.
            EXPECT_EQ(f["written_unix"].get<double>(), written[frame])
                << "frame " << frame << " rewritten";
            for (const auto& p : seq_.outputs(frame))
                EXPECT_TRUE(test::file_bytes(p) == before.at(p.string())) << p;
        } else {
            EXPECT_EQ(f["task"], resumed + "_0") << f.dump();
        }
    }
    expect_same_as_local_composite();
}

// Frames whose renders carry different cameras (a depth script's interaxial, rendered by
// multirig with the standard header attributes) and a shot that types no rig values: the array
// composites each frame with its own rigs, as a local composite does.
TEST_F(FarmSlurm, FramesWithTheirOwnCamerasRunAsAnArray) {
    seq_.dir = tmp_ / "own";
    seq_.shot = seq_.dir / "shot.json";
    seq_.first = 1;
    seq_.last = 3;
    folder_ = seq_.dir / "shot-farm";
    const auto interaxial = [](int frame) { return 0.15 + 0.05 * frame; };
    fs::create_directories(seq_.dir / "renders");
    for (int f = seq_.first; f <= seq_.last; ++f) {
        const fs::path rigs = seq_.dir / ("rigs." + std::to_string(f) + ".json");
        std::ofstream(rigs) << json{{"camera", {{"width", 2048}, {"height", 858}, {"focal_px", 1800}}},
                                    {"rigs",
                                     {{{"name", "fg"}, {"interaxial", interaxial(f)}, {"convergence", 10}},
                                      {{"name", "bg"}, {"interaxial", 1.0}, {"convergence", 30}}}}}
                                   .dump();
        const fs::path out = seq_.dir / "frames" / std::to_string(f);
        auto r = run_cli("render --scene castle --rigs " + rigs.string() +
                         " --size 64x28 --spp 1 --threads 1 -o " + out.string());
        ASSERT_EQ(r.exit_code, 0) << r.err;
        for (const char* n : {"fg.left", "fg.right", "bg.left", "bg.right"})
            fs::create_symlink(out / (std::string(n) + ".exr"),
                               seq_.dir / "renders" / (std::string(n) + ".000" + std::to_string(f) + ".exr"));
    }
    std::ofstream(seq_.shot) << R"({
  "rigs": [{"name": "fg", "left": "renders/fg.left.####.exr", "right": "renders/fg.right.####.exr"},
           {"name": "bg", "left": "renders/bg.left.####.exr", "right": "renders/bg.right.####.exr"}],
  "blends": [{"start": 20.0, "end": 60.0}],
  "output": {"left": "comp/left.####.exr", "right": "comp/right.####.exr",
             "preview": "comp/preview.####"}
})";
    submit("--frames 1-3 --chunk 1 --cpus-per-task 1");
    wait_for_jobs();
    const json st = status();
    ASSERT_EQ(st["counts"]["done"], 3) << st.dump(2);
    for (int f = seq_.first; f <= seq_.last; ++f) {
        std::ifstream in(seq_.dir / "shot.stamps" / ("000" + std::to_string(f) + ".json"));
        const json stamp = json::parse(in);
        const double b = stamp["rigs"]["rigs"][0]["interaxial"].get<double>();
        EXPECT_NEAR(b, interaxial(f), 1e-6 * interaxial(f)) << "frame " << f;
    }
    expect_same_as_local_composite();
}

// The castle move (a keyed shot: blend, interaxial and convergence keys over a dolly) as an
// array of chunks: each frame equals, pixel for pixel, the still shot of its own values
// (shot_json_at) composited locally, and the collect job's report charts the keyed blend.
TEST_F(FarmSlurm, TheCastleMovesKeysRunAsAnArray) {
    const fs::path dir = tmp_ / "move";
    auto r = run_cli("render --scene castle --frames 1-4 --size 64x28 --spp 1 --threads 1 -o " +
                     dir.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    seq_.shot = dir / "castle-move.shot.json";
    folder_ = dir / "castle-move.shot-farm";
    submit("--frames 1-4 --chunk 2 --cpus-per-task 1");
    wait_for_jobs();
    const json st = status();
    ASSERT_EQ(st["counts"]["done"], 4) << st.dump(2);
    const json keyed = json::parse(test::file_bytes(seq_.shot));
    std::set<double> starts;
    for (int f = 1; f <= 4; ++f) {
        SCOPED_TRACE("frame " + std::to_string(f));
        json still = shot_json_at(keyed, f);
        still["output"] = {{"left", "still/left.####.exr"}, {"right", "still/right.####.exr"},
                           {"floating_window", keyed["output"]["floating_window"]}};
        std::ofstream(dir / "still.json") << still.dump();
        r = run_cli("composite " + (dir / "still.json").string() + " --frames " +
                    std::to_string(f) + " --threads 1");
        ASSERT_EQ(r.exit_code, 0) << r.err;
        for (const char* eye : {"left", "right"}) {
            const std::string n = "000" + std::to_string(f);
            const FlatImage farm = read_flat_exr(
                (dir / "out" / ("move." + std::string(eye) + "." + n + ".exr")).string());
            const FlatImage local =
                read_flat_exr((dir / "still" / (std::string(eye) + "." + n + ".exr")).string());
            ASSERT_EQ(farm.channels.size(), local.channels.size());
            for (size_t c = 0; c < farm.channels.size(); ++c)
                EXPECT_EQ(farm.channels[c].values, local.channels[c].values) << eye << " " << c;
        }
        starts.insert(still["blends"][0]["start"].get<double>());
    }
    EXPECT_EQ(starts.size(), 4u);  // every frame has its own blend
    const std::string html = test::file_bytes(folder_ / "report/index.html");
    EXPECT_NE(html.find("class='keyed-blend'"), std::string::npos);
}

}  // namespace multirig
