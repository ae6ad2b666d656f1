// multirig farm submit SHOT.json [--frames A-B] [--chunk N] [--cpus-per-task C] [--mem M]
//                                [--partition P] [--max-running K] [--job-name NAME] [--hold]
//                                [--dry-run] [--resume]
// multirig farm status SHOT.json [--frames A-B] [--job-name NAME] [--json]
//
// A shot on a Slurm farm: app/farm_job.h (the job array and its folder), app/farm_status.h.
#include <charconv>
#include <filesystem>
#include <iostream>

#include "command.h"
#include "multirig/app/farm_job.h"
#include "multirig/app/farm_status.h"
#include "multirig/base/error.h"
#include "multirig/pipeline/frame_outputs.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/frame_rigs.h"
#include "multirig/pipeline/shot.h"

namespace multirig::cli {
namespace {
namespace fs = std::filesystem;

struct FarmArgs {
    std::string shot, frames, job_name, chunk = "5", cpus = "1", mem, partition, max_running = "0";
    std::string multirig;
    bool hold = false, dry_run = false, resume = false, json = false;
};

// Counts are read as text so that "--chunk x" is one line naming the option, like every error.
int parse_count(const std::string& text, const char* option, int min) {
    int v = 0;
    auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec != std::errc() || p != text.data() + text.size() || v < min)
        throw Error(option, "'" + text + "' must be a whole number >= " + std::to_string(min));
    return v;
}

fs::path absolute_shot(const std::string& shot) {
    if (!fs::exists(shot)) throw Error(shot, "no such shot file");
    return fs::absolute(shot).lexically_normal();
}

std::string job_name_of(const FarmArgs& a, const fs::path& shot) {
    if (a.job_name.empty()) return default_job_name(shot.string());
    if (a.job_name.find_first_of("/ \t") != std::string::npos || a.job_name[0] == '.')
        throw Error("--job-name", "'" + a.job_name + "' cannot be a folder name");
    return a.job_name;
}

// status: the frames asked for, else those the job folder and the stamps know, else frame 0.
std::vector<int> frames_of(const FarmArgs& a, const Shot& shot, const fs::path& folder) {
    if (!a.frames.empty()) return parse_frame_range(a.frames, "--frames");
    std::vector<int> frames = shot_frames(shot, folder);
    if (frames.empty())
        throw Error(shot.file, "no frame is stamped or submitted yet: give --frames A-B");
    return frames;
}

std::string self_binary() {
    std::error_code ec;
    fs::path p = fs::read_symlink("/proc/self/exe", ec);
    if (ec) throw Error("--multirig", "cannot find this program's path: give it");
    return p.string();
}

void submit(const FarmArgs& a) {
    const fs::path shot_path = absolute_shot(a.shot);
    const Shot shot = load_shot(shot_path.string());
    FarmJobSpec spec;
    spec.shot = shot_path.string();
    spec.job_name = job_name_of(a, shot_path);
    const int chunk = parse_count(a.chunk, "--chunk", 1);
    spec.cpus_per_task = parse_count(a.cpus, "--cpus-per-task", 1);
    spec.max_running = parse_count(a.max_running, "--max-running", 0);
    spec.mem = a.mem;
    spec.partition = a.partition;
    spec.hold = a.hold;
    spec.multirig = a.multirig.empty() ? self_binary() : fs::absolute(a.multirig).string();
    const fs::path folder = farm_job_folder(spec.shot, spec.job_name);

    // The shot's frames: as given, else those of the first submission (a resume), else the one
    // frame of a shot without frame patterns.
    const auto subs = read_submissions(folder);
    spec.frames = !a.frames.empty() || subs.empty() ? a.frames : subs.front().frames;
    if (spec.frames.empty() && shot.has_frame_patterns())
        throw Error(a.shot, "file names hold a frame pattern: give --frames A-B");
    std::vector<int> frames =
        spec.frames.empty() ? std::vector<int>{0} : parse_frame_range(spec.frames, "--frames");
    check_frame_range_files(shot, frames);
    // What each task's `multirig composite` checks first, checked here for the whole range, so
    // that a bad frame is refused before anything is queued.
    validate_shot_frames(shot, frames, false);
    if (a.resume) {
        const ShotStatus status = shot_status(shot, frames, folder);
        const auto busy = status.frames_in({FrameState::Queued, FrameState::Running});
        if (!busy.empty())
            warn("frames " + frame_list_text(busy) + " are queued or running: not resubmitted");
        frames = status.to_redo();
        if (frames.empty()) {
            std::cerr << "multirig: nothing to resubmit: every frame is done"
                      << (busy.empty() ? "" : " or on its way") << "\n";
            return;
        }
    }
    spec.chunks = make_chunks(frames, chunk);
    const FarmSubmission sub = submit_farm_job(spec, a.dry_run);
    const std::string what = std::to_string(spec.chunks.size()) +
                             (spec.chunks.size() == 1 ? " task, frames " : " tasks, frames ") +
                             frame_list_text(frames) + ", chunks of up to " + std::to_string(chunk);
    if (a.dry_run) {
        std::cerr << "multirig: wrote " << (folder / "job.sh").string() << " and collect.sh ("
                  << what << "); not submitted (--dry-run)\n";
        return;
    }
    std::cout << sub.array_job_id << "\n";
    std::cerr << "multirig: submitted job " << sub.array_job_id << " (" << what << ")"
              << (a.hold ? ", held (scontrol release " + sub.array_job_id + ")" : "")
              << "; collect job " << sub.collect_job_id << " writes "
              << (folder / "report").string() << "\nmultirig: follow it with: multirig farm status "
              << a.shot << (a.job_name.empty() ? "" : " --job-name " + a.job_name) << "\n";
}

void status(const FarmArgs& a) {
    const fs::path shot_path = absolute_shot(a.shot);
    const Shot shot = load_shot(shot_path.string());
    const fs::path folder = farm_job_folder(shot_path.string(), job_name_of(a, shot_path));
    const ShotStatus st = shot_status(shot, frames_of(a, shot, folder), folder);
    if (a.json)
        std::cout << status_json(st).dump(2) << "\n";
    else
        std::cout << status_text(st);
}

void setup(CLI::App& app) {
    auto args = std::make_shared<FarmArgs>();
    CLI::App* farm = app.add_subcommand("farm", "Run a shot on a Slurm farm (docs/farm.md)");
    farm->require_subcommand(1);

    CLI::App* sub = farm->add_subcommand(
        "submit",
        "Write <shot dir>/<job name>/job.sh (a job array over chunks of frames) and sbatch it");
    sub->add_option("shot", args->shot, "Shot file (JSON)")->required();
    sub->add_option("--frames", args->frames, "Frames A-B (or A, or A-BxSTEP)");
    sub->add_option("--chunk", args->chunk, "Frames per array task (default 5)");
    sub->add_option("--cpus-per-task", args->cpus, "CPUs of each task (its threads; default 1)");
    sub->add_option("--mem", args->mem, "Memory of each task (sbatch --mem, e.g. 8G)");
    sub->add_option("--partition", args->partition, "Slurm partition");
    sub->add_option("--max-running", args->max_running, "At most K tasks at once (0: no limit)");
    sub->add_option("--job-name", args->job_name, "Job name and folder (default <shot stem>-farm)");
    sub->add_option("--multirig", args->multirig, "The multirig the tasks run (default: this one)");
    sub->add_flag("--hold", args->hold, "Submit held (scontrol release ID starts it)");
    sub->add_flag("--dry-run", args->dry_run, "Write job.sh and collect.sh, do not submit");
    sub->add_flag("--resume", args->resume, "Submit only the frames missing, stale or failed");
    sub->callback([args] { submit(*args); });

    CLI::App* st =
        farm->add_subcommand("status", "Done, queued, running, failed and missing frames");
    st->add_option("shot", args->shot, "Shot file (JSON)")->required();
    st->add_option("--frames", args->frames, "Frames A-B (default: those submitted)");
    st->add_option("--job-name", args->job_name, "Job name (default <shot stem>-farm)");
    st->add_flag("--json", args->json, "JSON instead of text");
    st->callback([args] { status(*args); });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(farm, setup);

}  // namespace multirig::cli
