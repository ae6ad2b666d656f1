// Hostile input to the CLI (issue 13's table): absurd values, huge files, output names that would
// overwrite. Each is refused with exit code 2 and one line naming the file or JSON path, in bounded
// time and memory (a child process measured with wait4), nothing written and nothing replaced.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/child_run.h"
#include "support/frame_sequence.h"
#include "support/test_support.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;
using test::run_measured;

namespace {

// Generous bounds, the machine is shared: a refusal on the shot takes milliseconds and a few MiB.
constexpr int kTimeout = 30;

std::string signal_name(int signal) {
    return signal == SIGINT ? "SIGINT" : signal == SIGHUP ? "SIGHUP" : "SIGTERM";
}
constexpr double kMaxSeconds = 10.0;
constexpr double kMaxMiB = test::kRefusalMaxMiB;

class HostileInput : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        renders_ = new test::TempDir;
        const auto r = test::run_cli("render --scene castle --size 64x28 --spp 1 -o " +
                                     (renders_->path() / "r").string());
        ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    static void TearDownTestSuite() {
        delete renders_;
        renders_ = nullptr;
    }

    static std::string render(const std::string& name) {
        return (renders_->path() / "r" / name).string();
    }

    json shot() const {
        return json{
            {"rigs",
             {{{"name", "fg"}, {"interaxial", 0.2}, {"convergence", 10.0},
               {"left", render("fg.left.exr")}, {"right", render("fg.right.exr")}},
              {{"name", "bg"}, {"interaxial", 1.0}, {"convergence", 30.0},
               {"left", render("bg.left.exr")}, {"right", render("bg.right.exr")}}}},
            {"blends", {{{"start", 20.0}, {"end", 60.0}}}},
            {"output", {{"left", "comp/left.exr"}, {"right", "comp/right.exr"}}}};
    }

    std::string write_shot(const json& j) const {
        const fs::path p = dir_ / "shot.json";
        std::ofstream(p) << j.dump(2);
        return p.string();
    }

    // Exit 2, one line starting "multirig: <where>: ", in bounded time and memory, and the shot's
    // folder holds nothing but what it held before (no output, no temp file, no folder made).
    void expect_refused(const std::vector<std::string>& args, const std::string& where) const {
        std::string text;
        for (const auto& a : args) text += a + " ";
        SCOPED_TRACE(text);
        const auto before = test::list_dir(dir_.path());
        const test::ChildRun r = run_measured(args, kTimeout);
        EXPECT_EQ(r.exit_code, 2) << r.err;
        ASSERT_FALSE(r.err.empty());
        EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line: " << r.err;
        EXPECT_EQ(r.err.rfind("multirig: " + where + ": ", 0), 0u) << r.err;
        EXPECT_LT(r.seconds, kMaxSeconds);
        EXPECT_LT(r.peak_mib, kMaxMiB);
        EXPECT_EQ(test::list_dir(dir_.path()), before);
    }

    void expect_shot_refused(const json& j, const std::string& key, const std::string& more = "") {
        const std::string path = write_shot(j);
        std::vector<std::string> args{"composite", path};
        if (!more.empty()) args.push_back(more);
        expect_refused(args, path + ": " + key);
    }

    test::TempDir dir_;
    static test::TempDir* renders_;
};
test::TempDir* HostileInput::renders_ = nullptr;

}  // namespace

TEST_F(HostileInput, OutputNamesThatWouldOverwriteOrMislead) {
    json j = shot();
    j["output"]["right"] = "comp/left.exr";
    expect_shot_refused(j, "output.right");
    j["output"]["right"] = "comp/../comp/./left.exr";
    expect_shot_refused(j, "output.right");
    j = shot();
    j["output"]["left"] = "";
    expect_shot_refused(j, "output.left");
    j["output"]["left"] = std::string("comp/a\0b.exr", 12);
    expect_shot_refused(j, "output.left");
    j["output"]["left"] = "comp/left.txt";
    expect_shot_refused(j, "output.left");
    j["output"]["left"] = "comp/left.png";
    expect_shot_refused(j, "output.left");
    j = shot();
    j["output"]["stereo"] = render("bg.left.exr");  // an input of the shot
    expect_shot_refused(j, "output.stereo");
    j["output"]["stereo"] = "shot.json.exr";
    j["output"]["left"] = "shot.json";
    expect_shot_refused(j, "output.left");
}

// --stats is an output too: naming the shot file or a frame's output with it is refused before
// anything is written, and the shot file keeps its bytes.
TEST_F(HostileInput, StatsFileThatIsTheShotOrAnOutputIsRefused) {
    const std::string path = write_shot(shot());
    const std::string shot_bytes = test::file_bytes(path);
    expect_refused({"composite", path, "--stats", path}, "--stats");
    EXPECT_EQ(test::file_bytes(path), shot_bytes);
    expect_refused({"composite", path, "--stats", (dir_ / "comp" / "left.exr").string()},
                   "--stats");
}

// Through a symlinked folder the names differ but the file is one: refused, and what the folder
// held before is untouched.
TEST_F(HostileInput, OutputsMeetingThroughASymlinkReplaceNothing) {
    fs::create_directories(dir_ / "comp");
    fs::create_directory_symlink("comp", dir_ / "link");
    std::ofstream(dir_ / "comp" / "left.exr") << "the user's file";
    json j = shot();
    j["output"]["right"] = "link/left.exr";
    expect_shot_refused(j, "output.right");
    EXPECT_EQ(test::file_bytes(dir_ / "comp" / "left.exr"), "the user's file");
    EXPECT_EQ(test::list_dir(dir_ / "comp"), std::vector<std::string>{"left.exr"});
}

TEST_F(HostileInput, FlattenNeverReplacesItsInputAndMakesFoldersAsCompositeDoes) {
    const std::string in = (dir_ / "in.exr").string();
    fs::copy_file(render("fg.left.exr"), in);
    const std::string bytes = test::file_bytes(in);
    expect_refused({"flatten", in, "-o", in}, "-o");
    expect_refused({"flatten", in, "-o", (dir_ / "." / "in.exr").string()}, "-o");
    expect_refused({"flatten", in, "-o", ""}, "-o");
    expect_refused({"flatten", in, "-o", (dir_ / "out.txt").string()}, "-o");
    expect_refused({"flatten", in, "-o", (dir_ / "a\x1b[2J.exr").string()}, "-o");
    EXPECT_EQ(test::file_bytes(in), bytes);
    // A missing folder is made, by flatten as by composite and render.
    const test::ChildRun r = run_measured({"flatten", in, "-o", (dir_ / "new/dir/x.exr").string()}, kTimeout);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(test::list_dir(dir_ / "new" / "dir"), std::vector<std::string>{"x.exr"});
    json j = shot();
    j["output"] = {{"left", "made/for/composite/left.exr"}};
    const test::ChildRun c = run_measured({"composite", write_shot(j)}, kTimeout);
    EXPECT_EQ(c.exit_code, 0) << c.err;
    EXPECT_EQ(test::list_dir(dir_ / "made/for/composite"), std::vector<std::string>{"left.exr"});
}

// Interaxials whose parallax leaves the frame by far ran for minutes with growing memory, on
// every engine; they are refused on the shot, even with --allow-inconsistent.
TEST_F(HostileInput, AbsurdInteraxialIsRefusedFast) {
    // (The renders' headers say otherwise: "override" lets the shot's values reach the check.)
    for (const double b : {1e6, 1e9, 1e308}) {
        json j = shot();
        j["header_cameras"] = "override";
        j["rigs"][1]["interaxial"] = b;
        expect_shot_refused(j, "blends[0]", "--allow-inconsistent");
    }
    json j = shot();
    j["header_cameras"] = "override";
    j["rigs"][0].erase("convergence");
    j["rigs"][0]["hit_px"] = 1e308;
    expect_shot_refused(j, "blends[0]", "--allow-inconsistent");
}

TEST_F(HostileInput, AbsurdNumbersAreRefusedWithTheirPath) {
    json j = shot();
    j["camera"] = {{"width", 64}, {"height", 28}, {"focal_px", 56.25}, {"cx", 1e308}};
    expect_shot_refused(j, "camera.cx");
    j = shot();
    j["blends"][0]["ratio"] = 1e308;
    expect_shot_refused(j, "blends[0].ratio");
    j = shot();
    j["rigs"][1]["name"] = "x";
    std::string text = j.dump();
    text.replace(text.find("\"name\":\"x\""), 10, "\"name\":\"x\",\"name\":\"y\"");
    const std::string path = (dir_ / "shot.json").string();
    std::ofstream(path) << text;
    expect_refused({"composite", path}, path + ": rigs[1].name");
    std::ofstream(path) << R"({"rigs": [], "blends": [{"start": 1, "end": 1e999}]})";
    expect_refused({"composite", path}, path);
}

// A 100 MB shot used 2.2 GB to refuse; it is refused before it is read whole.
TEST_F(HostileInput, HugeShotFileIsRefusedBeforeParsing) {
    const std::string path = (dir_ / "shot.json").string();
    {
        std::string text = shot().dump();
        text.pop_back();
        std::ofstream f(path, std::ios::binary);
        f << text << ", \"padding\": \"";
        const std::string mib(size_t(1) << 20, ' ');
        for (int i = 0; i < 100; ++i) f << mib;
        f << "\"}";
    }
    expect_refused({"composite", path}, path);
}

// The issue's case: a valid render whose dataWindow is rewritten to (0,0)-(8000000,30). flatten
// allocated 4.85 GB in 59 s before refusing; both commands refuse it on the header now.
TEST_F(HostileInput, HugeDataWindowIsRefusedFastByFlattenAndComposite) {
    std::string bytes = test::file_bytes(render("fg.left.exr"));
    const std::string key("dataWindow\0box2i\0", 17);
    const size_t at = bytes.find(key);
    ASSERT_NE(at, std::string::npos);
    const int32_t box[4] = {0, 0, 8000000, 30};
    std::memcpy(&bytes[at + key.size() + 4], box, sizeof box);
    const std::string wide = (dir_ / "wide.exr").string();
    std::ofstream(wide, std::ios::binary) << bytes;
    expect_refused({"flatten", wide, "-o", (dir_ / "out.exr").string(), "--max-memory", "256M"},
                   wide);
    json j = shot();
    j["rigs"][0]["left"] = wide;
    const std::string path = write_shot(j);
    expect_refused({"composite", path}, wide);
}

// Farm preemption and Ctrl-C: the job stops at the next block of rows, removes its temporary
// files and exits 128 + the signal with one line. A shot whose inputs have no frame pattern
// (the same renders every frame), run over many frames, keeps it busy; the signal comes once it
// writes (run_signalled_while_writing).
TEST_F(HostileInput, SigtermAndSigintStopCleanly) {
    for (const int signal : {SIGTERM, SIGINT, SIGHUP}) {
        SCOPED_TRACE(signal);
        json j = shot();
        j["output"] = {{"left", "comp/left.####.exr"}, {"right", "comp/right.####.exr"}};
        const std::string path = write_shot(j);
        const test::ChildRun r = test::run_signalled_while_writing(
            {"composite", path, "--frames", "1-100000"}, dir_.path(), {signal}, kTimeout);
        ASSERT_TRUE(r.signalled) << r.err;
        EXPECT_EQ(r.exit_code, 128 + signal) << r.err;
        const size_t last = r.err.rfind("multirig: ");
        ASSERT_NE(last, std::string::npos) << r.err;
        EXPECT_EQ(r.err.substr(last), "multirig: stopped by " + signal_name(signal) +
                                          "; the unfinished output's temporary files are removed\n");
        EXPECT_LT(r.seconds, kMaxSeconds);
        // The frames done before are in place; no temporary file is left anywhere.
        for (const auto& entry : fs::recursive_directory_iterator(dir_.path()))
            EXPECT_NE(entry.path().filename().string().rfind(".", 0), 0u) << entry.path();
    }
}

// render too: the signal comes while the first file is written.
TEST_F(HostileInput, RenderStopsCleanlyOnASignal) {
    for (const int signal : {SIGTERM, SIGINT}) {
        SCOPED_TRACE(signal);
        const fs::path out = dir_ / ("render-" + std::to_string(signal));
        const test::ChildRun r = test::run_signalled_while_writing(
            {"render", "--scene", "castle", "--size", "4096x1716", "--spp", "2", "-o", out.string()},
            dir_.path(), {signal}, kTimeout);
        ASSERT_TRUE(r.signalled) << r.err;
        EXPECT_EQ(r.exit_code, 128 + signal) << r.err;
        EXPECT_NE(r.err.find("multirig: stopped by " + signal_name(signal) +
                             "; the unfinished output's temporary files are removed\n"),
                  std::string::npos)
            << r.err;
        EXPECT_LT(r.seconds, kMaxSeconds);
        for (const auto& entry : fs::recursive_directory_iterator(out))
            EXPECT_NE(entry.path().filename().string().rfind(".", 0), 0u) << entry.path();
    }
}

namespace {
std::string host_field() {
    char name[256] = {};
    gethostname(name, sizeof name - 1);
    std::string s(name);
    for (char& c : s)
        if (c == '-' || c == '/') c = '_';
    return s;
}

pid_t dead_pid() {
    const pid_t pid = fork();
    if (pid == 0) _exit(0);
    waitpid(pid, nullptr, 0);
    return pid;
}
}  // namespace

// Temp files of a process killed outright (SIGKILL, OOM) are removed when the output is written
// next; a live process's and another host's are theirs.
TEST_F(HostileInput, StaleTempFilesOfDeadProcessesAreRemovedOnTheNextRun) {
    fs::create_directories(dir_ / "comp");
    const std::string host = host_field();
    const std::string dead = ".left.tmp-" + host + "-" + std::to_string(dead_pid()) + "-0.exr";
    const std::string live = ".left.tmp-" + host + "-" + std::to_string(getpid()) + "-0.exr";
    const std::string other = ".left.tmp-elsewhere-" + std::to_string(dead_pid()) + "-0.exr";
    const std::string unrelated = ".right.extra.tmp-" + host + "-1-0.exr";
    for (const auto& name : {dead, live, other, unrelated}) std::ofstream(dir_ / "comp" / name) << "x";
    const test::ChildRun r = run_measured({"composite", write_shot(shot())}, kTimeout);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::vector<std::string> want{live, other, unrelated, "left.exr", "right.exr"};
    std::sort(want.begin(), want.end());
    EXPECT_EQ(test::list_dir(dir_ / "comp"), want);
}


// The issue's `ulimit -v 200000` row: a valid file used to fail with "out of memory (damaged
// file?)" at two threads (per-thread buffers of the C++ reader). The streaming reader keeps a
// block's chunks only, so a composite and a flatten now run under that limit. ASan reserves
// terabytes of address space, so the limit cannot apply there.
TEST_F(HostileInput, ValidInputsRunUnderAVirtualMemoryLimit) {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "address-space limits do not apply under AddressSanitizer";
#endif
    const std::string limit = "ulimit -v 200000 && ";
    const std::string shot = write_shot(this->shot());
    const auto composite =
        test::run_shell(limit + MULTIRIG_CLI + " composite " + shot + " --threads 2", 120);
    EXPECT_EQ(composite.exit_code, 0) << composite.err;
    EXPECT_TRUE(fs::exists(dir_ / "comp" / "left.exr"));
    const fs::path trunks = test::data_dir() / "openexr-images" / "LowResLeftView" / "Trunks.exr";
    const auto flatten = test::run_shell(limit + MULTIRIG_CLI + " flatten " + trunks.string() +
                                             " -o " + (dir_ / "flat.exr").string() + " --threads 2",
                                         120);
    EXPECT_EQ(flatten.exit_code, 0) << flatten.err;
    EXPECT_TRUE(fs::exists(dir_ / "flat.exr"));
}

// Below what two threads need (`ulimit -v 30000`: a worker thread cannot get its stack), the
// error is one line that says which knob to turn, exit 2, and no output is left behind.
TEST_F(HostileInput, AThreadThatCannotStartNamesTheThreadsOption) {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "address-space limits do not apply under AddressSanitizer";
#endif
    const std::string shot = write_shot(this->shot());
    const auto r = test::run_shell("ulimit -v 30000 && " + std::string(MULTIRIG_CLI) +
                                       " composite " + shot + " --threads 2",
                                   120);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    const bool thread = r.err.find("try fewer --threads") != std::string::npos;
    const bool memory = r.err.find("out of memory") != std::string::npos;
    EXPECT_TRUE(thread || memory) << r.err;  // which allocation fails first depends on the libc
    EXPECT_FALSE(fs::exists(dir_ / "comp" / "left.exr"));
}

// A damaged deep scanline file (tests/data/README.md) declaring a data window 8,166,272 pixels
// wide whose chunks hold 6: flatten used to allocate its flat block of rows (3.6 GB) before
// reading the first chunk, and took seconds to refuse it. Every command refuses it from the
// first chunk now, before anything of that width is allocated: the peak memory shows it. The
// time is only bounded against a hang (kMaxSeconds), as the machine may be slow or loaded.
TEST_F(HostileInput, AWindowWiderThanItsChunksIsRefusedFromTheFirstChunk) {
    const std::string wide = (test::data_dir() / "damaged/multirig-wide-data-window.exr").string();
    ASSERT_TRUE(fs::is_regular_file(wide)) << "missing test data file " << wide;
    json j = shot();
    j["header_cameras"] = "override";  // one file for both eyes: its headers make no rig
    for (auto& rig : j["rigs"]) rig["left"] = rig["right"] = wide;
    const std::vector<std::vector<std::string>> commands{
        {"inspect", wide},
        {"flatten", wide, "-o", (dir_ / "flat.exr").string()},
        {"flatten", wide, "-o", (dir_ / "flat.png").string()},
        {"composite", write_shot(j)}};
    for (const auto& args : commands) {
        SCOPED_TRACE(args[0] + " " + args.back());
        const auto before = test::list_dir(dir_.path());
        const test::ChildRun r = run_measured(args, kTimeout);
        EXPECT_EQ(r.exit_code, 2) << r.err;
        EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line: " << r.err;
        EXPECT_NE(r.err.find("damaged file"), std::string::npos) << r.err;
        EXPECT_LT(r.seconds, kMaxSeconds);
        EXPECT_LT(r.peak_mib, kMaxMiB);
        // The composite has made its output folder when the first block is read; it is left
        // empty (no output, no temporary).
        if (fs::exists(dir_ / "comp")) {
            EXPECT_TRUE(test::list_dir(dir_ / "comp").empty());
        }
        std::vector<std::string> now = test::list_dir(dir_.path());
        now.erase(std::remove(now.begin(), now.end(), "comp"), now.end());
        EXPECT_EQ(now, before);
    }
}

// Every command-line parse error is one line, `multirig: <option>: <problem>`, exit 2 (CLI11's own
// text named the option anywhere, without the prefix, and a missing option added a second line).
TEST_F(HostileInput, ParseErrorsAreOneLineNamingTheOption) {
    const std::string shot = write_shot(this->shot());
    expect_refused({"composite", shot, "--threads", "abc"}, "--threads");
    expect_refused({"composite", shot, "--bogus"}, "--bogus");
    expect_refused({"composite"}, "shot");
    expect_refused({"flatten", render("fg.left.exr")}, "--output");
    expect_refused({}, "command");
    expect_refused({"farm"}, "farm: command");
    const test::ChildRun r = run_measured({"farm"}, kTimeout);
    EXPECT_NE(r.err.find("submit, status"), std::string::npos) << r.err;
}

}  // namespace multirig

namespace multirig {

// Issue 35, items 8 and 9: option values checked before anything is written. `--stats renders`
// (a folder) wrote and stamped the frame, then exited 2; `--stats ''`, `--threads ''` and
// `--engine ''` were taken as the defaults; `--stats $'st\x01ats.json'` was accepted; render
// --seed -1 was accepted by the CLI and refused by Python.
TEST_F(HostileInput, OptionValuesAreCheckedBeforeAnythingIsWritten) {
    const std::string path = write_shot(shot());
    fs::create_directories(dir_ / "renders");
    expect_refused({"composite", path, "--stats", (dir_ / "renders").string()}, "--stats");
    expect_refused({"composite", path, "--stats",
                    (dir_ / "st\x01"
                            "ats.json")
                        .string()},
                   "--stats");
    for (const char* option : {"--stats", "--threads", "--engine"}) {
        SCOPED_TRACE(option);
        const auto before = test::list_dir(dir_.path());
        const test::ChildRun r = run_measured({"composite", path, option, ""}, kTimeout);
        EXPECT_EQ(r.exit_code, 2) << r.err;
        EXPECT_NE(r.err.find(option), std::string::npos) << r.err;
        EXPECT_EQ(test::list_dir(dir_.path()), before);
    }
    const test::ChildRun empty = run_measured({"composite", ""}, kTimeout);
    EXPECT_EQ(empty.exit_code, 2) << empty.err;
    EXPECT_NE(empty.err.find("shot: must not be empty"), std::string::npos) << empty.err;
    const test::ChildRun seed = run_measured({"render", "--scene", "castle", "--size", "8x4",
                                              "--seed", "-1", "-o", (dir_ / "seed").string()},
                                             kTimeout);
    EXPECT_EQ(seed.exit_code, 2) << seed.err;
    EXPECT_NE(seed.err.find("--seed"), std::string::npos) << seed.err;
    EXPECT_FALSE(fs::exists(dir_ / "seed"));
}

// Item 8: a rig name with a control character, from a shot.
TEST_F(HostileInput, RigNamesWithAControlCharacterAreRefused) {
    json j = shot();
    j["rigs"][0]["name"] = "f\x01g";
    expect_shot_refused(j, "rigs[0].name");
}

// Item 4: a FIFO as the shot file hung composite, analyze, report and farm status forever.
TEST_F(HostileInput, AFifoAsTheShotFileIsRefusedWithoutBlocking) {
    const std::string fifo = (dir_ / "fifo.json").string();
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    for (const std::vector<std::string>& args :
         std::vector<std::vector<std::string>>{{"composite", fifo},
                                               {"analyze", fifo},
                                               {"report", fifo, "-o", (dir_ / "rep").string()},
                                               {"farm", "status", fifo}})
        expect_refused(args, fifo);
}

// Item 10: messages in the one-line format, naming the file, cut when they echo a huge value.
TEST_F(HostileInput, MessagesNameTheFileAndStayShort) {
    const std::string loop = (dir_ / "loop.json").string();
    fs::create_symlink("loop.json", loop);
    for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
             {"composite", loop}, {"report", loop, "-o", (dir_ / "rep").string()}}) {
        SCOPED_TRACE(args[0]);
        const test::ChildRun r = run_measured(args, kTimeout);
        EXPECT_EQ(r.exit_code, 2) << r.err;
        EXPECT_EQ(r.err.rfind("multirig: " + loop + ": ", 0), 0u) << r.err;
        EXPECT_EQ(r.err.find("filesystem error"), std::string::npos) << r.err;
    }
    json j = shot();
    j["rigs"][0]["left"] = (dir_ / "loop.exr").string();
    fs::create_symlink("loop.exr", dir_ / "loop.exr");
    expect_refused({"composite", write_shot(j)}, (dir_ / "loop.exr").string());

    // (An argument is at most 128 KiB: the number comes in a file.)
    const fs::path digits = dir_ / "digits.json";
    std::ofstream(digits) << "{\"rigs\": [{\"interaxial\": " << std::string(5000000, '7') << "}]}";
    const test::ChildRun big = run_measured({"composite", digits.string()}, kTimeout);
    EXPECT_EQ(big.exit_code, 2);
    EXPECT_EQ(big.err.rfind("multirig: " + digits.string() + ": invalid JSON: ", 0), 0u)
        << big.err.substr(0, 400);
    EXPECT_LT(big.err.size(), 400u) << big.err.substr(0, 400);
    const std::string frames(100000, '7');  // the longest argument there is
    const test::ChildRun range =
        run_measured({"composite", write_shot(shot()), "--frames", frames}, kTimeout);
    EXPECT_EQ(range.exit_code, 2);
    EXPECT_LT(range.err.size(), 400u) << range.err.substr(0, 400);

    const test::ChildRun many =
        run_measured({"composite", write_shot(shot()), "--threads", "1024"}, kTimeout);
    EXPECT_EQ(many.exit_code, 0) << many.err;
    EXPECT_EQ(many.err.find("TBB Warning"), std::string::npos) << many.err;
}

}  // namespace multirig
