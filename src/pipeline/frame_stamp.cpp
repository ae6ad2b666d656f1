#include "multirig/pipeline/frame_stamp.h"

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "multirig/base/error.h"
#include "multirig/base/utc_time.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/frame_pattern.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Absolute path, size and modification time (ns since the epoch) of a file; size -1 when it does
// not exist. Absolute, so that a stamp reads the same from any working directory.
json file_info(const std::string& name) {
    const std::string path = fs::absolute(name).lexically_normal().string();
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) return {{"path", path}, {"size", -1}, {"mtime_ns", 0}};
    const long long mtime = (long long)st.st_mtim.tv_sec * 1000000000LL + st.st_mtim.tv_nsec;
    return {{"path", path}, {"size", (long long)st.st_size}, {"mtime_ns", mtime}};
}

json read_json_file(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw Error(path, "cannot read the file");
    try {
        return json::parse(in);
    } catch (const json::exception& e) {
        throw Error(path, std::string("invalid JSON: ") + e.what());
    }
}

std::string host_name() {
    char name[256] = "";
    if (gethostname(name, sizeof name - 1) != 0) return "";
    return name;
}

// The Slurm task that wrote the frame, if any (farm status and the report show it).
json slurm_task() {
    json j = json::object();
    for (const auto& [key, var] : {std::pair{"job_id", "SLURM_JOB_ID"},
                                   {"array_job_id", "SLURM_ARRAY_JOB_ID"},
                                   {"array_task_id", "SLURM_ARRAY_TASK_ID"}})
        if (const char* v = std::getenv(var)) j[key] = v;
    return j;
}

// Why two keys differ, in the user's words (the first difference found).
std::string key_difference(const json& was, const json& now) {
    if (was.value("version", "") != now.value("version", ""))
        return "written by multirig " + was.value("version", "?") + ", this is " +
               now.value("version", "?");
    if (was.value("shot", json()) != now.value("shot", json())) return "the shot file changed";
    if (was.value("engine", "") != now.value("engine", ""))
        return "engine was " + was.value("engine", "?") + ", now " + now.value("engine", "?");
    const json a = was.value("inputs", json::array()), b = now.value("inputs", json::array());
    if (a.size() != b.size()) return "the shot's inputs changed";
    for (size_t i = 0; i < a.size(); ++i)
        if (a[i] != b[i]) return "input " + b[i].value("path", "?") + " changed";
    return "the stamp's key differs";
}

}  // namespace

const char* to_string(StampState s) {
    switch (s) {
        case StampState::Missing:
            return "missing";
        case StampState::Stale:
            return "stale";
        case StampState::Done:
            return "done";
    }
    return "?";
}

fs::path frame_stamp_folder(const std::string& shot_file) {
    const fs::path p(shot_file);
    return p.parent_path() / (p.stem().string() + ".stamps");
}

fs::path frame_stamp_path(const std::string& shot_file, int frame) {
    return frame_stamp_folder(shot_file) / (expand_frame("####", frame) + ".json");
}

json frame_stamp_key(const Shot& shot, int frame, const FrameJobOptions& options) {
    json inputs = json::array();
    for (const auto& rig : shot.rigs)
        for (const auto& eye : rig.eyes)
            for (const auto& pattern : eye.passes)
                inputs.push_back(file_info(shot.name_at(pattern, frame)));
    json key = {{"version", MULTIRIG_VERSION},
                {"shot", read_json_file(shot.file)},
                {"engine", to_string(options.engine.value_or(shot.engine))},
                {"inputs", inputs}};
    // Another display transform (--ocio, $OCIO) makes other previews: the frame is redone.
    if (options.display && !options.display->builtin())
        key["display"] = options.display->description();
    return key;
}

void write_frame_stamp(const Shot& shot, const FrameResult& result, const json& key) {
    if (shot.file.empty()) return;
    json outputs = json::array();
    for (const auto& w : result.written) outputs.push_back(file_info(w));
    const auto now = std::chrono::system_clock::now();
    json stamp = {{"multirig_stamp", 1},
                  {"frame", result.frame},
                  {"shot", shot.file},
                  {"key", key},
                  {"outputs", outputs},
                  {"written_at", utc_time_text(now)},
                  {"written_unix", std::chrono::duration<double>(now.time_since_epoch()).count()},
                  {"seconds", result.seconds},
                  {"threads", result.stats.threads},
                  {"host", host_name()},
                  {"stats", result.stats.to_json()},
                  {"display", result.display},
                  {"warnings", result.warnings}};
    if (json s = slurm_task(); !s.empty()) stamp["slurm"] = s;
    if (result.read.any_fix()) stamp["read_fixes"] = result.read.to_string();
    const fs::path path = frame_stamp_path(shot.file, result.frame);
    make_output_folder(path.parent_path());
    write_text_file(path, stamp.dump(1) + "\n");
}

StampCheck check_frame_stamp(const Shot& shot, int frame, const FrameJobOptions& options) {
    StampCheck c;
    const fs::path path = frame_stamp_path(shot.file, frame);
    if (!fs::exists(path)) return c;
    c.state = StampState::Stale;
    try {
        std::ifstream in(path);
        c.stamp = json::parse(in);
    } catch (const json::exception&) {
        c.reason = "the stamp " + path.string() + " is damaged";
        c.stamp = json();
        return c;
    }
    const json key = frame_stamp_key(shot, frame, options);
    if (c.stamp.value("key", json()) != key) {
        c.reason = key_difference(c.stamp.value("key", json::object()), key);
        return c;
    }
    for (const auto& out : c.stamp.value("outputs", json::array())) {
        const std::string p = out.value("path", "");
        const json now = file_info(p);
        if (now["size"] == -1) {
            c.reason = "output " + p + " is missing";
            return c;
        }
        if (now != out) {
            c.reason = "output " + p + " changed since it was written";
            return c;
        }
    }
    c.state = StampState::Done;
    return c;
}

}  // namespace multirig
