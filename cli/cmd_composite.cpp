// multirig composite SHOT.json [--frames A-B] [--engine E] [--threads N] [--stats FILE.json]
//                              [--allow-inconsistent] [--skip-done] [--max-memory SIZE]
//                              [--quadtree-depth D] [--ocio CONFIG]
// Parses the flags, loads the shot once, runs its frames (frame_job.h), prints.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "command.h"
#include "multirig/base/echoed.h"
#include "multirig/base/error.h"
#include "multirig/io/exr_inspect.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/frame_outputs.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/frame_rigs.h"
#include "multirig/pipeline/frame_sequence.h"
#include "multirig/pipeline/frame_stamp.h"

namespace multirig::cli {
namespace {

struct CompositeArgs {
    std::string shot;
    std::string frames;
    std::string engine;
    std::string stats;
    bool skip_done = false;
    std::string max_memory = "4G";
    std::string ocio;
    FrameJobOptions job;  // --threads, --allow-inconsistent, --quadtree-depth bind straight here
};

// A progress bar on a terminal; one line per frame otherwise (logs stay readable).
class Progress {
  public:
    Progress() : tty_(isatty(STDERR_FILENO) != 0) {}
    void rows(int frame, size_t index, size_t count, int done, int total) {
        if (!tty_) return;
        int width = 30, filled = total ? done * width / total : width;
        std::fprintf(stderr, "\rframe %d (%zu/%zu) [%.*s%*s] %3d%%", frame, index + 1, count,
                     filled, "##############################", width - filled, "",
                     total ? done * 100 / total : 100);
        std::fflush(stderr);
    }
    void frame_done(const FrameResult& r, size_t index, size_t count) {
        if (tty_) std::fprintf(stderr, "\r\033[K");
        std::fprintf(stderr, "multirig: frame %d (%zu/%zu) done in %.2f s: %s\n", r.frame,
                     index + 1, count, r.seconds, r.written.empty() ? "" : r.written[0].c_str());
        for (size_t i = 1; i < r.written.size(); ++i)
            std::fprintf(stderr, "    %s\n", r.written[i].c_str());
    }

    void frame_skipped(int frame, size_t index, size_t count) {
        std::fprintf(stderr,
                     "multirig: frame %d (%zu/%zu) done before (its stamp matches), skipped\n",
                     frame, index + 1, count);
    }

  private:
    bool tty_;
};

// The shot, loaded once, and its frames. Without --frames the shot must be one frame (no
// pattern in its names); the first frame's render gives the camera when the shot has none.
Shot load_frames(const CompositeArgs& a, std::vector<int>& frames) {
    frames = a.frames.empty() ? std::vector<int>{0} : parse_frame_range(a.frames, "--frames");
    Shot shot = load_shot(a.shot);
    if (a.frames.empty() && shot.has_frame_patterns())
        throw Error(a.shot, "file names hold a frame pattern: give --frames A-B");
    check_frame_range_files(shot, frames);
    resolve_camera(shot, frames[0]);
    // Every frame's values (keys, headers) are checked before the first is written; each frame
    // prints its own warnings as it runs.
    validate_shot_frames(shot, frames, a.job.allow_inconsistent);
    return shot;
}

// --stats is one more output: it may be none of a frame's inputs (the shot file itself) or outputs.
void check_stats_file(const std::string& stats, const Shot& shot, int frame) {
    if (stats.empty()) return;
    ShotFiles files = shot_files(shot, frame);
    files.outputs.push_back({"--stats", stats, stats});
    check_distinct_files(files.outputs, files.inputs);
}

void run(const CompositeArgs& a) {
    // Before anything is read or written: a folder, or a name with a control character, is no
    // --stats file (found only after the frames were written and stamped, it left them behind).
    if (!a.stats.empty()) {
        check_output_name(a.stats, {}, "--stats");
        std::error_code ec;
        if (std::filesystem::is_directory(a.stats, ec))
            throw Error("--stats", echoed(a.stats) + " is a folder");
    }
    FrameJobOptions o = a.job;
    if (!a.engine.empty()) o.engine = parse_engine_kind(a.engine, "--engine");
    o.threads = use_threads(a.job.threads);
    o.max_memory = parse_byte_size(a.max_memory, "--max-memory");
    o.stamp = true;
    o.cancel = stop_on_signals();
    std::vector<int> frames;
    const Shot shot = load_frames(a, frames);
    o.display = open_display(a.ocio, shot.output.ocio);

    if (!a.stats.empty()) check_range_side_file(shot, frames, {"--stats", a.stats, a.stats});

    Progress progress;
    int frame = 0;
    size_t index = 0;
    o.progress = [&](int done, int total) {
        progress.rows(frame, index, frames.size(), done, total);
    };
    FrameSequenceEvents events;
    events.starting = [&](int f, size_t i, size_t) {
        check_stats_file(a.stats, shot, f);
        frame = f, index = i;
    };
    events.skipped = [&](int f, size_t i, size_t n) { progress.frame_skipped(f, i, n); };
    events.warn = [](const std::string& message) { warn(message); };
    events.done = [&](const FrameResult& r, size_t i, size_t n) {
        for (const auto& w : r.warnings) warn(w);
        if (r.read.any_fix()) warn("frame " + std::to_string(r.frame) + ": " + r.read.to_string());
        progress.frame_done(r, i, n);
    };
    const nlohmann::json stats = composite_frames(shot, frames, o, a.skip_done, events);
    if (!a.stats.empty()) write_text_file(a.stats, stats.dump(2) + "\n");
}

void setup(CLI::App& app) {
    auto args = std::make_shared<CompositeArgs>();
    CLI::App* cmd = app.add_subcommand("composite", "Composite a shot's rigs into one stereo pair");
    cmd->add_option("shot", args->shot, "Shot file (JSON, docs/shot-file.md)")
        ->required()
        ->check(not_empty());
    cmd->add_option("--frames", args->frames, "Frames A-B (or A, or A-BxSTEP)");
    cmd->add_option("--engine", args->engine, engine_names_text())->check(not_empty());
    cmd->add_option("--threads", args->job.threads,
                    "Threads (0: the CPUs this process may use: affinity mask, cgroup quota)")
        ->check(not_empty());
    cmd->add_option("--stats", args->stats, "Write the per-frame statistics (JSON)")
        ->check(not_empty());
    cmd->add_flag("--allow-inconsistent", args->job.allow_inconsistent,
                  "Proceed (with a warning) when a blend is not disparity-consistent");
    cmd->add_flag("--skip-done", args->skip_done,
                  "Skip frames whose outputs and stamp (<shot>.stamps/) are current");
    cmd->add_option("--max-memory", args->max_memory, "Cap per block of rows (e.g. 4G, 512M)");
    cmd->add_option("--quadtree-depth", args->job.engine_options.quadtree_depth,
                    "Quadtree max depth (default 7)");
    add_ocio_option(cmd, args->ocio);
    cmd->callback([args] { run(*args); });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(composite, setup);

}  // namespace multirig::cli
