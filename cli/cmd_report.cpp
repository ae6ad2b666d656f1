// multirig report SHOT.json [--frames A-B] [--job-name NAME] -o DIR
// The shot report (app/shot_report.h): DIR/index.html, static, for a stereo supervisor.
#include <filesystem>
#include <iostream>

#include "command.h"
#include "multirig/app/farm_job.h"
#include "multirig/app/farm_status.h"
#include "multirig/app/shot_report.h"
#include "multirig/base/error.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/frame_pattern.h"

namespace multirig::cli {
namespace {
namespace fs = std::filesystem;

struct ReportArgs {
    std::string shot, frames, job_name, out;
};

void run(const ReportArgs& a) {
    if (!fs::exists(a.shot)) throw Error(a.shot, "no such shot file");
    const std::string shot_file = fs::absolute(a.shot).lexically_normal().string();
    const fs::path folder =
        farm_job_folder(shot_file, a.job_name.empty() ? default_job_name(shot_file) : a.job_name);
    std::vector<int> frames;
    if (!a.frames.empty()) {
        frames = parse_frame_range(a.frames, "--frames");
    } else {
        frames = shot_frames(load_shot(shot_file), folder);
        if (frames.empty())
            throw Error(a.shot, "no frame is stamped or submitted yet: give --frames A-B");
    }
    const Shot shot = load_shot_with_camera(shot_file, frames.front());
    const ShotStatus status = shot_status(shot, frames, folder);
    const fs::path index = write_shot_report(shot, status, a.out);
    std::cout << index.string() << "\n";
}

void setup(CLI::App& app) {
    auto args = std::make_shared<ReportArgs>();
    CLI::App* cmd = app.add_subcommand(
        "report", "A static HTML shot report: previews, parallax, rigs, statistics, timings");
    cmd->add_option("shot", args->shot, "Shot file (JSON)")->required();
    cmd->add_option("--frames", args->frames, "Frames A-B (default: those stamped or submitted)");
    cmd->add_option("--job-name", args->job_name, "Farm job name (default <shot stem>-farm)");
    cmd->add_option("-o,--output", args->out, "Report folder (created if missing)")->required();
    cmd->callback([args] { run(*args); });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(report, setup);

}  // namespace multirig::cli
