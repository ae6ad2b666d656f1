#include "multirig/app/farm_status.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "multirig/app/farm_job.h"
#include "multirig/app/slurm.h"
#include "multirig/base/error.h"
#include "multirig/base/regular_file.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/frame_stamp.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The last non-empty line of a task's log: the error composite printed when it failed. Read from
// the log's end, and never from a FIFO (regular_file.h): a log is the task's, not trusted.
std::string last_log_line(const fs::path& log) {
    std::string text;
    try {
        text = read_regular_file_tail(log.string(), 64 << 10);
    } catch (const Error&) {
        return "";
    }
    std::istringstream in(text);
    std::string line, last;
    while (std::getline(in, line))
        if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
    return printable(last);
}

// The exit code a task's wrapper wrote, or `fallback` (no file, unreadable, not a number).
int exit_code_file(const fs::path& file, int fallback) {
    try {
        std::istringstream in(read_regular_file(file.string(), 64, "an exit-code file"));
        int code = fallback;
        return in >> code ? code : fallback;
    } catch (const Error&) {
        return fallback;
    }
}

std::string done_detail(const json& stamp) {
    std::ostringstream s;
    char secs[32];
    std::snprintf(secs, sizeof secs, "%.2f", stamp.value("seconds", 0.0));
    // "2024-05-01T10:20:30.123Z" -> "2024-05-01 10:20:30 UTC"
    std::string when = stamp.value("written_at", "?");
    if (when.size() >= 19 && when[10] == 'T')
        when = when.substr(0, 10) + " " + when.substr(11, 8) + " UTC";
    s << "written " << when << " on " << stamp.value("host", "?") << " in " << secs << " s";
    if (stamp.contains("slurm")) {
        const json& t = stamp["slurm"];
        if (t.contains("array_job_id"))
            s << " by task " << t.value("array_job_id", "") << "_" << t.value("array_task_id", "");
        else
            s << " by job " << t.value("job_id", "");
    }
    return s.str();
}

bool is_one_of(const std::string& state, std::initializer_list<const char*> states) {
    return std::any_of(states.begin(), states.end(), [&](const char* s) { return state == s; });
}

// What the frame's latest task says about it; false when it says nothing (ended cleanly, or
// the frame was never submitted): the stamp decides then.
bool task_state(const std::string& task, const fs::path& logs, const SlurmTasks& slurm,
                FrameStatus& f) {
    const auto it = slurm.tasks.find(task);
    const SlurmTask st = it == slurm.tasks.end() ? SlurmTask{} : it->second;
    const fs::path exit_file = logs / (task + ".exit");
    const bool started = fs::exists(f.log);
    int exit_code = st.exit_code;
    if (fs::exists(exit_file)) exit_code = exit_code_file(exit_file, exit_code);
    const std::string why = started ? ": " + last_log_line(f.log) : "";
    if (is_one_of(st.state, {"PENDING", "REQUEUED", "REQUEUE_HOLD", "CONFIGURING", "SUSPENDED"})) {
        f.state = FrameState::Queued;
        f.detail = "task " + task + " pending" + (st.reason.empty() ? "" : " (" + st.reason + ")");
    } else if (is_one_of(st.state, {"RUNNING", "COMPLETING"})) {
        f.state = FrameState::Running;
        f.detail = "task " + task + " running";
    } else if (slurm.source.empty() && started && !fs::exists(exit_file)) {
        // Started, not finished, and no scheduler to ask: taken as running, so that a resume
        // does not run the frame twice.
        f.state = FrameState::Running;
        f.detail = "task " + task + " started (Slurm could not be asked whether it still runs)";
    } else if (fs::exists(exit_file) && exit_code != 0) {
        f.state = FrameState::Failed;
        f.detail = "task " + task + " exit " + std::to_string(exit_code) + why;
    } else if (is_one_of(st.state, {"FAILED", "TIMEOUT", "OUT_OF_MEMORY", "NODE_FAIL", "BOOT_FAIL",
                                    "DEADLINE", "PREEMPTED"}) ||
               (started && !fs::exists(exit_file))) {
        f.state = FrameState::Failed;
        f.detail = "task " + task + " " +
                   (st.state.empty() ? "was killed (it left no exit status)" : st.state) + why;
    } else if (st.state == "CANCELLED") {
        f.state = FrameState::Missing;
        f.detail = "task " + task + " cancelled before it ran";
    } else if (!started) {
        f.state = FrameState::Missing;
        f.detail = "task " + task + " never ran (cancelled while pending, or purged by Slurm)";
    } else {
        return false;
    }
    return true;
}

}  // namespace

const char* to_string(FrameState s) {
    switch (s) {
        case FrameState::Done:
            return "done";
        case FrameState::Running:
            return "running";
        case FrameState::Queued:
            return "queued";
        case FrameState::Failed:
            return "failed";
        case FrameState::Stale:
            return "stale";
        case FrameState::Missing:
            return "missing";
    }
    return "?";
}

std::vector<int> ShotStatus::frames_in(std::initializer_list<FrameState> states) const {
    std::vector<int> out;
    for (const auto& f : frames)
        if (std::find(states.begin(), states.end(), f.state) != states.end())
            out.push_back(f.frame);
    return out;
}

std::vector<int> ShotStatus::to_redo() const {
    return frames_in({FrameState::Failed, FrameState::Stale, FrameState::Missing});
}

std::vector<int> shot_frames(const Shot& shot, const fs::path& job_folder) {
    std::set<int> frames;
    for (const auto& sub : read_submissions(job_folder)) {
        if (!sub.frames.empty())
            for (int f : parse_frame_range(sub.frames, (job_folder / "submissions.json").string()))
                frames.insert(f);
        for (const auto& c : sub.chunks) frames.insert(c.frames.begin(), c.frames.end());
    }
    if (frames.empty() && fs::is_directory(frame_stamp_folder(shot.file))) {
        for (const auto& e : fs::directory_iterator(frame_stamp_folder(shot.file))) {
            const std::string name = e.path().filename().string();
            if (e.path().extension() != ".json") continue;
            try {
                frames.insert(parse_frame_range(e.path().stem().string(), name)[0]);
            } catch (const std::exception&) {
                // not a stamp: ignored
            }
        }
    }
    if (frames.empty() && !shot.has_frame_patterns()) frames.insert(0);
    return {frames.begin(), frames.end()};
}

ShotStatus shot_status(const Shot& shot, const std::vector<int>& frames,
                       const fs::path& job_folder) {
    ShotStatus status;
    status.shot = shot.file;
    const std::vector<FarmSubmission> subs = read_submissions(job_folder);
    std::vector<std::string> ids;
    for (const auto& s : subs)
        if (!s.array_job_id.empty()) ids.push_back(s.array_job_id);
    const SlurmTasks slurm = slurm_tasks(ids);
    status.scheduler = slurm.source;
    status.scheduler_note = slurm.note;
    const fs::path logs = job_folder / "logs";

    for (int frame : frames) {
        FrameStatus f;
        f.frame = frame;
        const StampCheck stamp = check_frame_stamp(shot, frame, FrameJobOptions{});
        f.stamp = stamp.stamp;
        // The latest submission that holds the frame names its task.
        for (auto s = subs.rbegin(); s != subs.rend() && f.task.empty(); ++s)
            for (size_t i = 0; i < s->chunks.size(); ++i) {
                const auto& fr = s->chunks[i].frames;
                if (std::find(fr.begin(), fr.end(), frame) == fr.end()) continue;
                f.task = s->array_job_id + "_" + std::to_string(i);
                f.log = (logs / (f.task + ".out")).string();
            }
        if (stamp.state == StampState::Done) {
            f.state = FrameState::Done;
            f.detail = done_detail(stamp.stamp);
        } else if (!f.task.empty() && task_state(f.task, logs, slurm, f)) {
            // the task's word stands
        } else if (stamp.state == StampState::Stale) {
            f.state = FrameState::Stale;
            f.detail = stamp.reason;
        } else {
            f.state = FrameState::Missing;
            f.detail =
                f.task.empty() ? "not submitted" : "task " + f.task + " ended without writing it";
        }
        status.frames.push_back(std::move(f));
    }
    return status;
}

std::string status_text(const ShotStatus& status) {
    constexpr FrameState order[] = {FrameState::Done,   FrameState::Running, FrameState::Queued,
                                    FrameState::Failed, FrameState::Stale,   FrameState::Missing};
    std::vector<int> all;
    for (const auto& f : status.frames) all.push_back(f.frame);
    std::ostringstream s;
    s << status.shot << ": " << status.frames.size() << " frames (" << frame_list_text(all) << "):";
    std::string sep = " ";
    for (FrameState st : order) {
        const auto frames = status.frames_in({st});
        if (frames.empty() && st != FrameState::Done) continue;
        s << sep << frames.size() << " " << to_string(st);
        sep = ", ";
    }
    s << "\n";
    for (FrameState st : order) {
        const auto frames = status.frames_in({st});
        if (!frames.empty())
            s << "  " << to_string(st) << std::string(9 - std::string(to_string(st)).size(), ' ')
              << frame_list_text(frames) << "\n";
    }
    for (const auto& f : status.frames)
        if (f.state != FrameState::Done)
            s << "frame " << f.frame << ": " << to_string(f.state) << ": " << f.detail << "\n";
    // Where the task states came from matters only while some frame is not done.
    if (status.frames_in({FrameState::Done}).size() == status.frames.size()) return s.str();
    s << "task states from " << (status.scheduler.empty() ? "nowhere" : status.scheduler)
      << (status.scheduler_note.empty() ? "" : " (" + status.scheduler_note + ")") << "\n";
    return s.str();
}

json status_json(const ShotStatus& status) {
    json frames = json::array(), counts = json::object();
    for (FrameState st : {FrameState::Done, FrameState::Running, FrameState::Queued,
                          FrameState::Failed, FrameState::Stale, FrameState::Missing})
        counts[to_string(st)] = status.frames_in({st}).size();
    for (const auto& f : status.frames) {
        json j = {{"frame", f.frame},
                  {"state", to_string(f.state)},
                  {"detail", f.detail},
                  {"task", f.task},
                  {"log", f.log}};
        if (f.stamp.is_object())
            for (const char* k : {"written_at", "written_unix", "seconds", "threads", "host"})
                if (f.stamp.contains(k)) j[k] = f.stamp[k];
        frames.push_back(j);
    }
    return {{"shot", status.shot},
            {"scheduler", status.scheduler},
            {"scheduler_note", status.scheduler_note},
            {"counts", counts},
            {"frames", frames}};
}

}  // namespace multirig
