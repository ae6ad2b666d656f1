// The farm job without a farm: chunks, the scripts `farm submit` writes (run here by bash as a
// Slurm task would run them), `farm status` from stamps, and bad input.
#include "multirig/app/farm_job.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "multirig/app/farm_status.h"
#include "multirig/app/slurm.h"
#include "multirig/base/error.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/frame_stamp.h"
#include "support/frame_sequence.h"
#include "support/test_support.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;
using test::run_cli;
using test::run_shell;

namespace {
std::vector<std::string> ranges(const std::vector<FrameChunk>& chunks) {
    std::vector<std::string> r;
    for (const auto& c : chunks) r.push_back(c.range());
    return r;
}

void expect_one_line_error(const test::RunResult& r, const std::string& start) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("multirig: " + start, 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}
}  // namespace

TEST(FarmChunks, CutFramesIntoRangesThatCompositeTakes) {
    EXPECT_EQ(ranges(make_chunks({1, 2, 3, 4, 5, 6}, 2)),
              (std::vector<std::string>{"1-2", "3-4", "5-6"}));
    EXPECT_EQ(ranges(make_chunks({1, 2, 3, 4, 5}, 2)),
              (std::vector<std::string>{"1-2", "3-4", "5"}));
    // A resume's missing frames: a chunk ends where the step changes.
    EXPECT_EQ(ranges(make_chunks({1, 2, 5, 6, 7}, 5)), (std::vector<std::string>{"1-2", "5-7"}));
    EXPECT_EQ(ranges(make_chunks({10, 20, 30, 35}, 3)),
              (std::vector<std::string>{"10-30x10", "35"}));
    EXPECT_EQ(ranges(make_chunks({1001}, 5)), (std::vector<std::string>{"1001"}));
    EXPECT_EQ(frame_list_text({1, 2, 3, 5, 7, 8}), "1-3, 5, 7-8");
    EXPECT_EQ(frame_list_text({}), "none");
    EXPECT_EQ(expand_task_ids("12_[0-2,5]"),
              (std::vector<std::string>{"12_0", "12_1", "12_2", "12_5"}));
    EXPECT_EQ(expand_task_ids("12_[3-4%2]"), (std::vector<std::string>{"12_3", "12_4"}));
    EXPECT_EQ(expand_task_ids("12_7"), (std::vector<std::string>{"12_7"}));
}

TEST(FarmScripts, CarryTheSubmissionsOptions) {
    FarmJobSpec spec;
    spec.shot = "/shots/sh 010.json";
    spec.job_name = "sh010-farm";
    spec.frames = "1001-1010";
    spec.chunks = make_chunks(parse_frame_range("1001-1010", "t"), 4);
    spec.cpus_per_task = 8;
    spec.mem = "16G";
    spec.partition = "comp";
    spec.max_running = 2;
    spec.multirig = "/opt/multirig/bin/multirig";
    const std::string s = array_job_script(spec, "/shots/sh010-farm");
    for (const char* line :
         {"#SBATCH --job-name=sh010-farm\n", "#SBATCH --array=0-2%2\n",
          "#SBATCH --cpus-per-task=8\n", "#SBATCH --mem=16G\n", "#SBATCH --partition=comp\n",
          "#SBATCH --output=/shots/sh010-farm/logs/%A_%a.out\n",
          "CHUNKS=(1001-1004 1005-1008 1009-1010)\n", "THREADS=0\n", "SHOT='/shots/sh 010.json'\n",
          "--skip-done --threads \"$THREADS\"\n"})
        EXPECT_NE(s.find(line), std::string::npos) << line << "\n" << s;
    const std::string c = collect_job_script(spec, "/shots/sh010-farm");
    EXPECT_NE(c.find("farm status \"$SHOT\" --job-name 'sh010-farm' --frames '1001-1010'"),
              std::string::npos)
        << c;
    EXPECT_NE(c.find("-o '/shots/sh010-farm/report'"), std::string::npos) << c;
}

// (Job ids 9000077... are beyond what a test cluster reaches, so squeue knows none of them.)
// The script is plain bash: run as Slurm would run task 1 (no Slurm needed), it composites the
// task's chunk, skips done frames, and leaves its exit status beside its log.
TEST(FarmScripts, DryRunScriptRunsAChunkAsATaskWould) {
    test::TempDir tmp;
    const auto seq = test::make_frame_sequence(tmp.path(), 1, 4);
    auto r = run_cli("farm submit " + seq.shot.string() + " --frames 1-4 --chunk 2 --dry-run");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.out, "");  // no job id: nothing was submitted
    const fs::path folder = tmp / "shot-farm";
    ASSERT_TRUE(fs::exists(folder / "job.sh"));
    EXPECT_FALSE(fs::exists(folder / "submissions.json"));
    EXPECT_EQ(run_shell("bash -n " + (folder / "job.sh").string()).exit_code, 0);
    EXPECT_EQ(run_shell("bash -n " + (folder / "collect.sh").string()).exit_code, 0);

    const std::string task =
        "SLURM_ARRAY_JOB_ID=9000077 SLURM_ARRAY_TASK_ID=1 bash " + (folder / "job.sh").string();
    r = run_shell(task, 120);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(test::file_bytes(folder / "logs/9000077_1.exit"), "0\n");
    for (int f : {3, 4})
        for (const auto& p : seq.outputs(f)) EXPECT_TRUE(fs::exists(p)) << p;
    for (const auto& p : seq.outputs(1)) EXPECT_FALSE(fs::exists(p)) << p;
    r = run_shell(task, 120);
    EXPECT_NE(r.err.find("skipped"), std::string::npos) << r.err;

    // Without submissions, status covers the stamped frames.
    r = run_cli("farm status " + seq.shot.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.out, seq.shot.string() + ": 2 frames (3-4): 2 done\n  done     3-4\n");
    r = run_cli("farm status " + seq.shot.string() + " --frames 1-4 --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json st = json::parse(r.out);
    EXPECT_EQ(st["counts"]["done"], 2);
    EXPECT_EQ(st["counts"]["missing"], 2);
    EXPECT_EQ(st["frames"][0]["detail"], "not submitted");

    // A failing task: its frames are failed, with composite's error line from the log.
    fs::remove(seq.dir / "renders/fg.left.0001.exr");
    const fs::path sub = folder / "submissions.json";
    std::ofstream(sub) << json{
        {"submissions",
         {FarmSubmission{"9000077", "9000078", make_chunks({1, 2, 3, 4}, 2), "1-4", ""}
              .to_json()}}}.dump();
    r = run_shell("SLURM_ARRAY_JOB_ID=9000077 SLURM_ARRAY_TASK_ID=0 bash " +
                      (folder / "job.sh").string() + " >" +
                      (folder / "logs/9000077_0.out").string() + " 2>&1",
                  120);
    EXPECT_EQ(r.exit_code, 2);
    const ShotStatus status = shot_status(load_shot(seq.shot.string()), {1, 2, 3, 4}, folder);
    EXPECT_EQ(status.frames_in({FrameState::Failed}), (std::vector<int>{1, 2}));
    EXPECT_EQ(status.frames_in({FrameState::Done}), (std::vector<int>{3, 4}));
    EXPECT_NE(status.frames[0].detail.find("task 9000077_0 exit 2: multirig: "), std::string::npos)
        << status.frames[0].detail;
    EXPECT_NE(status.frames[0].detail.find("missing input"), std::string::npos)
        << status.frames[0].detail;
    EXPECT_EQ(status.to_redo(), (std::vector<int>{1, 2}));
}

TEST(FarmCli, BadInputIsOneLineAndExitTwo) {
    test::TempDir tmp;
    const std::string missing = (tmp / "nope.json").string();
    expect_one_line_error(run_cli("farm submit " + missing + " --frames 1-2"),
                          missing + ": no such shot file");
    expect_one_line_error(run_cli("farm status " + missing), missing + ": no such shot file");
    expect_one_line_error(run_cli("report " + missing + " -o " + (tmp / "r").string()),
                          missing + ": no such shot file");
    const auto seq = test::make_frame_sequence(tmp.path(), 1, 1);
    const std::string shot = seq.shot.string();
    expect_one_line_error(run_cli("farm submit " + shot + " --frames 1 --chunk 0"),
                          "--chunk: '0' must be a whole number >= 1");
    expect_one_line_error(run_cli("farm submit " + shot + " --frames 1 --chunk x"), "--chunk: 'x'");
    expect_one_line_error(run_cli("farm submit " + shot + " --frames 1 --cpus-per-task -1"),
                          "--cpus-per-task:");
    expect_one_line_error(run_cli("farm submit " + shot + " --frames 2-1"), "--frames:");
    expect_one_line_error(run_cli("farm submit " + shot),
                          shot + ": file names hold a frame pattern");
    // No sbatch on PATH: one line, and no job recorded.
    expect_one_line_error(run_shell("PATH=/nonexistent " + std::string(MULTIRIG_CLI) +
                                    " farm submit " + shot + " --frames 1"),
                          "sbatch: not found on PATH");
    EXPECT_FALSE(fs::exists(tmp / "shot-farm/submissions.json"));
}

// Issue 35: option text reaching job.sh is checked, not pasted: a newline in --partition added
// an "#SBATCH --uid=0" line. Control characters are refused in every option, the partition is
// held to Slurm's name characters, and the rest is quoted; the script's directives are exactly
// those expected.
TEST(FarmScripts, OptionTextCannotAddALineToTheScript) {
    FarmJobSpec spec;
    spec.shot = "/shots/it's \"sh\".json";
    spec.job_name = "sh010-farm";
    spec.frames = "1-4";
    spec.chunks = make_chunks(parse_frame_range("1-4", "t"), 2);
    spec.mem = "8G";
    spec.partition = "gpu,comp-2";
    spec.multirig = "/opt/multirig/bin/multirig";
    const auto refused = [&](FarmJobSpec bad, const std::string& where) {
        SCOPED_TRACE(where);
        try {
            check_farm_spec(bad);
            FAIL() << "accepted";
        } catch (const Error& e) {
            EXPECT_EQ(e.where(), where) << e.what();
            EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
        }
    };
    refused(spec, "shot");  // a '"' cannot be quoted in an #SBATCH directive
    spec.shot = "/shots/it's sh.json";
    EXPECT_NO_THROW(check_farm_spec(spec));
    FarmJobSpec bad = spec;
    bad.partition = "p\n#SBATCH --uid=0";
    refused(bad, "--partition");
    bad = spec;
    bad.partition = "p q";
    refused(bad, "--partition");
    bad = spec;
    bad.mem = "8G\n#SBATCH --uid=0";
    refused(bad, "--mem");
    bad = spec;
    bad.job_name = "j\rx";
    refused(bad, "--job-name");
    bad = spec;
    bad.multirig = "/opt/m\nrm -rf ~";
    refused(bad, "the multirig binary");
    bad = spec;
    bad.shot = "/shots/a\n#SBATCH --uid=0.json";
    refused(bad, "shot");

    const std::string s = array_job_script(spec, "/shots/sh010-farm");
    std::vector<std::string> directives, assignments;
    std::istringstream in(s);
    for (std::string line; std::getline(in, line);) {
        if (line.rfind("#SBATCH", 0) == 0) directives.push_back(line);
        if (line.rfind("SHOT=", 0) == 0 || line.rfind("MULTIRIG=", 0) == 0)
            assignments.push_back(line);
    }
    EXPECT_EQ(directives,
              (std::vector<std::string>{"#SBATCH --job-name=sh010-farm", "#SBATCH --array=0-1",
                                        "#SBATCH --cpus-per-task=1", "#SBATCH --ntasks=1",
                                        "#SBATCH --mem=8G", "#SBATCH --partition=gpu,comp-2",
                                        "#SBATCH --output=/shots/sh010-farm/logs/%A_%a.out"}))
        << s;
    EXPECT_EQ(assignments, (std::vector<std::string>{"MULTIRIG='/opt/multirig/bin/multirig'",
                                                     "SHOT='/shots/it'\\''s sh.json'"}))
        << s;
}

TEST(FarmCli, AnOptionWithANewlineIsRefusedBeforeAnythingIsWritten) {
    test::TempDir tmp;
    const auto seq = test::make_frame_sequence(tmp.path(), 1, 1);
    const std::string shot = seq.shot.string();
    expect_one_line_error(
        run_shell("PATH=/nonexistent " + std::string(MULTIRIG_CLI) + " farm submit " + shot +
                  " --frames 1 --partition \"$(printf 'p\\n#SBATCH --uid=0')\""),
        "--partition: 'p\\x0a#SBATCH --uid=0' is not a Slurm name");
    EXPECT_FALSE(fs::exists(tmp / "shot-farm"));
}

}  // namespace multirig
