// multirig qc SHOT.json [--frames A-B] [--json] [--threads N] [--max-memory SIZE]
// The stereo QC of a shot's frames (docs/qc.md): a table per frame and a summary, or JSON. Each
// frame's figures come from its current stamp, else from a composite that writes nothing.
// Exit 0 when every frame is within the shot's limits, 1 when one is not, 2 on bad input.
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.h"
#include "multirig/base/error.h"
#include "multirig/io/exr_inspect.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/frame_rigs.h"
#include "multirig/pipeline/shot_qc.h"

namespace multirig::cli {
namespace {

struct QcArgs {
    std::string shot, frames;
    bool json = false;
    int threads = 0;
    std::string max_memory = "4G";
};

// "-12.34", or "-" for no figure.
std::string figure(double v, const char* format = "%+.2f") {
    if (!std::isfinite(v)) return "-";
    char text[32];
    std::snprintf(text, sizeof text, format, v);
    return text;
}

// "left 12 px (rows 3-40), top" or "none".
std::string violations_text(const FrameQc& q) {
    std::string s;
    for (const WindowViolation& v : q.window_violations) {
        if (!s.empty()) s += ", ";
        s += v.edge;
        if (v.window_px > 0) s += " " + std::to_string(v.window_px) + " px";
    }
    return s.empty() ? "none" : s;
}

void print_table(const ShotQc& qc) {
    std::printf("limits %s\n", qc.limits.to_string().c_str());
    std::printf("%6s  %9s %9s  %8s %8s %8s %8s  %8s  %-10s %-28s %s\n", "frame", "min px", "max px",
                "min %", "p0.1 %", "p99.9 %", "max %", "outside", "from", "window violations",
                "verdict");
    for (const FrameQcEntry& f : qc.frames) {
        const FrameQc& q = f.qc;
        std::printf("%6d  %9s %9s  %8s %8s %8s %8s  %7.3f%%  %-10s %-28s %s\n", f.frame,
                    figure(q.px.min).c_str(), figure(q.px.max).c_str(),
                    figure(q.pct.min, "%+.3f").c_str(), figure(q.pct.p001, "%+.3f").c_str(),
                    figure(q.pct.p999, "%+.3f").c_str(), figure(q.pct.max, "%+.3f").c_str(),
                    100.0 * q.outside_share(), f.from_stamp ? "stamp" : "composite",
                    violations_text(q).c_str(),
                    q.within_limits() ? "ok"
                    : !q.budget_ok    ? (q.window_ok ? "OUTSIDE budget" : "OUTSIDE budget+window")
                                      : "OUTSIDE window");
    }
    const nlohmann::json j = qc.to_json();
    std::string outside;
    for (const auto& f : j["frames_outside"]) outside += " " + std::to_string(f.get<int>());
    const auto pct = [&](const char* key) {
        const nlohmann::json& v = j["parallax_pct"][key];
        return v.is_number() ? figure(v.get<double>(), "%+.3f") : std::string("-");
    };
    std::printf("shot: %zu frames, parallax %s %% .. %s %% of the width; %s\n", qc.frames.size(),
                pct("min").c_str(), pct("max").c_str(),
                outside.empty() ? "every frame within the limits"
                                : ("frames outside the limits:" + outside).c_str());
}

void run(const QcArgs& a) {
    FrameJobOptions o;
    o.threads = use_threads(a.threads);
    o.max_memory = parse_byte_size(a.max_memory, "--max-memory");
    o.cancel = stop_on_signals();
    const std::vector<int> frames =
        a.frames.empty() ? std::vector<int>{0} : parse_frame_range(a.frames, "--frames");
    Shot shot = load_shot(a.shot);
    if (a.frames.empty() && shot.has_frame_patterns())
        throw Error(a.shot, "file names hold a frame pattern: give --frames A-B");
    resolve_camera(shot, frames[0]);
    validate_shot_frames(shot, frames, true);
    const ShotQc qc = shot_qc(shot, frames, o);
    for (const FrameQcEntry& f : qc.frames)
        for (const std::string& w : f.warnings) warn("frame " + std::to_string(f.frame) + ": " + w);
    if (a.json)
        std::cout << qc.to_json().dump(2) << "\n";
    else
        print_table(qc);
    std::cout.flush();
    std::fflush(stdout);
    if (!qc.within_limits()) throw ExitWith{1};
}

void setup(CLI::App& app) {
    auto args = std::make_shared<QcArgs>();
    CLI::App* cmd = app.add_subcommand(
        "qc", "Stereo QC of a shot's frames: depth budget, window violations (exit 1: outside)");
    cmd->add_option("shot", args->shot, "Shot file (JSON, docs/shot-file.md)")
        ->required()
        ->check(not_empty());
    cmd->add_option("--frames", args->frames, "Frames A-B (or A, or A-BxSTEP)");
    cmd->add_flag("--json", args->json, "JSON instead of a table");
    cmd->add_option("--threads", args->threads,
                    "Threads (0: the CPUs this process may use: affinity mask, cgroup quota)")
        ->check(not_empty());
    cmd->add_option("--max-memory", args->max_memory, "Cap per block of rows (e.g. 4G, 512M)");
    cmd->callback([args] { run(*args); });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(qc, setup);

}  // namespace multirig::cli
