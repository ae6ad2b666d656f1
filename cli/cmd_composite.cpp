// multirig composite SHOT.json [--frames A-B] [--engine E] [--threads N] [--stats FILE.json]
//                              [--allow-inconsistent] [--skip-done]
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.h"
#include "multirig/base/error.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/frame_stamp.h"
#include "multirig/io/output_file.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/io/exr_inspect.h"

namespace multirig::cli {
namespace {

struct CompositeArgs {
    std::string shot;
    std::string frames;
    std::string engine;
    int threads = 0;
    std::string stats;
    bool allow_inconsistent = false;
    bool skip_done = false;
    std::string max_memory = "4G";
    int quadtree_depth = 7;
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

void run(const CompositeArgs& a) {
    FrameJobOptions o;
    if (!a.engine.empty()) o.engine = parse_engine_kind(a.engine, "--engine");
    o.threads = use_threads(a.threads);
    o.allow_inconsistent = a.allow_inconsistent;
    o.max_memory = parse_byte_size(a.max_memory, "--max-memory");
    o.quadtree_depth = a.quadtree_depth;
    o.stamp = true;
    if (o.quadtree_depth < 1 || o.quadtree_depth > 16)
        throw Error("--quadtree-depth", "must be in [1, 16]");

    std::vector<int> frames;
    if (!a.frames.empty()) {
        frames = parse_frame_range(a.frames, "--frames");
    } else {
        if (load_shot(a.shot).has_frame_patterns())
            throw Error(a.shot, "file names hold a frame pattern: give --frames A-B");
        frames = {0};
    }
    Shot shot = load_shot_with_camera(a.shot, frames[0]);

    Progress progress;
    nlohmann::json stats = nlohmann::json::array();
    for (size_t i = 0; i < frames.size(); ++i) {
        // --skip-done: a frame whose stamp matches is kept (its statistics come from the stamp).
        if (a.skip_done) {
            StampCheck done = check_frame_stamp(shot, frames[i], o);
            if (done.state == StampState::Done) {
                progress.frame_skipped(frames[i], i, frames.size());
                nlohmann::json fj = done.stamp["stats"];
                fj["frame"] = frames[i];
                fj["seconds"] = done.stamp["seconds"];
                fj["skipped"] = true;
                stats.push_back(fj);
                continue;
            }
        }
        o.progress = [&](int done, int total) {
            progress.rows(frames[i], i, frames.size(), done, total);
        };
        FrameResult r = run_frame(shot, frames[i], o);
        for (const auto& w : r.warnings) warn(w);
        if (r.read.any_fix()) warn("frame " + std::to_string(r.frame) + ": " + r.read.to_string());
        progress.frame_done(r, i, frames.size());
        nlohmann::json fj = r.stats.to_json();
        fj["frame"] = r.frame;
        fj["seconds"] = r.seconds;
        stats.push_back(fj);
    }
    if (!a.stats.empty()) write_text_file(a.stats, stats.dump(2) + "\n");
}

void setup(CLI::App& app) {
    auto args = std::make_shared<CompositeArgs>();
    CLI::App* cmd = app.add_subcommand("composite", "Composite a shot's rigs into one stereo pair");
    cmd->add_option("shot", args->shot, "Shot file (JSON, docs/shot-file.md)")->required();
    cmd->add_option("--frames", args->frames, "Frames A-B (or A, or A-BxSTEP)");
    cmd->add_option("--engine", args->engine, "auto, reference, march, quadtree or splat");
    cmd->add_option("--threads", args->threads, "Threads (0: the CPUs this process may use: affinity mask, cgroup quota)");
    cmd->add_option("--stats", args->stats, "Write the per-frame statistics (JSON)");
    cmd->add_flag("--allow-inconsistent", args->allow_inconsistent,
                  "Proceed (with a warning) when a blend is not disparity-consistent");
    cmd->add_flag("--skip-done", args->skip_done,
                  "Skip frames whose outputs and stamp (<shot>.stamps/) are current");
    cmd->add_option("--max-memory", args->max_memory, "Cap per block of rows (e.g. 4G, 512M)");
    cmd->add_option("--quadtree-depth", args->quadtree_depth, "Quadtree max depth (default 7)");
    cmd->callback([args] { run(*args); });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(composite, setup);

}  // namespace multirig::cli
