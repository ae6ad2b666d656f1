#include "multirig/pipeline/frame_stamp.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "multirig/base/error.h"
#include "multirig/base/utc_time.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/frame_outputs.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/shot_keys.h"
#include "multirig/base/json.h"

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

// A key's field as text, whatever its type: a stamp's key is compared, not trusted.
std::string field_text(const json& key, const char* field) {
    const json v = key.value(field, json("?"));
    return v.is_string() ? v.get<std::string>() : v.dump();
}

// Why two keys differ, in the user's words (the first difference found).
std::string key_difference(const json& was, const json& now) {
    if (was.value("version", json()) != now.value("version", json()))
        return "written by multirig " + field_text(was, "version") + ", this is " +
               field_text(now, "version");
    if (was.value("shot", json()) != now.value("shot", json())) return "the shot file changed";
    if (was.value("engine", json()) != now.value("engine", json()))
        return "engine was " + field_text(was, "engine") + ", now " + field_text(now, "engine");
    const json a = was.value("inputs", json::array()), b = now.value("inputs", json::array());
    if (!a.is_array() || a.size() != b.size()) return "the shot's inputs changed";
    for (size_t i = 0; i < a.size(); ++i)
        if (a[i] != b[i]) return "input " + field_text(b[i], "path") + " changed";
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
                // Its keys at this frame: moving a key redoes only the frames it changes.
                {"shot", shot_json_at(load_json_file(shot.file), frame)},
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
    if (result.qc) stamp["qc"] = result.qc->to_json();
    stamp["rigs"] = result.rigs.to_json();
    const fs::path path = frame_stamp_path(shot.file, result.frame);
    make_output_folder(path.parent_path());
    write_text_file(path, stamp.dump(1) + "\n");
}

namespace {
bool is_file_info(const json& j) {
    return j.is_object() && j.contains("path") && j["path"].is_string() && j.contains("size") &&
           j["size"].is_number_integer() && j.contains("mtime_ns") &&
           j["mtime_ns"].is_number_integer();
}

// Whether `key` of `stamp` is missing (when optional) or has the type `is` checks.
template <class Is>
bool field_is(const json& stamp, const char* key, Is is, bool optional = false) {
    return stamp.contains(key) ? is(stamp[key]) : optional;
}

// Why `stamp` is not one written_frame_stamp writes for `frame` with `outputs` (its final names,
// absolute), or "" when it is: every field the readers (composite --skip-done, farm status,
// the shot report) use has its type, and every output of the frame is listed.
std::string stamp_problem(const json& stamp, int frame, const std::vector<std::string>& outputs) {
    if (!stamp.is_object() || stamp.value("multirig_stamp", json()) != json(1))
        return "not a multirig stamp";
    if (!field_is(stamp, "frame",
                  [&](const json& f) { return f.is_number_integer() && f == frame; }))
        return "its frame is not " + std::to_string(frame);
    const auto is_number = [](const json& j) { return j.is_number(); };
    const auto is_string = [](const json& j) { return j.is_string(); };
    if (!field_is(stamp, "key", [](const json& j) { return j.is_object(); }) ||
        !field_is(stamp, "stats", [](const json& j) { return j.is_object(); }) ||
        !field_is(stamp, "seconds", is_number) || !field_is(stamp, "written_at", is_string) ||
        !field_is(stamp, "host", is_string) ||
        !field_is(stamp, "warnings", [](const json& j) { return j.is_array(); }) ||
        !field_is(
            stamp, "slurm", [](const json& j) { return j.is_object(); }, true))
        return "a field is missing or of the wrong type";
    if (!field_is(stamp, "outputs", [](const json& j) {
            return j.is_array() && std::all_of(j.begin(), j.end(), is_file_info);
        }))
        return "its outputs are not a list of files";
    for (const std::string& name : outputs) {
        const json& listed = stamp["outputs"];
        if (std::none_of(listed.begin(), listed.end(),
                         [&](const json& o) { return o["path"] == name; }))
            return "it does not list the output " + name;
    }
    return "";
}
}  // namespace

StampCheck check_frame_stamp(const Shot& shot, int frame, const FrameJobOptions& options) {
    StampCheck c;
    const fs::path path = frame_stamp_path(shot.file, frame);
    std::error_code ec;
    if (fs::symlink_status(path, ec).type() == fs::file_type::not_found) return c;
    c.state = StampState::Stale;
    // A damaged stamp (unreadable, a FIFO, not JSON, a field of the wrong type, an output
    // missing from it) never counts as done: the frame is redone.
    const auto damaged = [&](const std::string& problem) {
        c.reason =
            "the stamp " + path.string() + " is damaged (" + problem + "): the frame is redone";
        c.damaged = true;
        c.stamp = json();
        return c;
    };
    std::vector<std::string> outputs;
    for (const std::string& f : plan_outputs(shot, frame).files())
        outputs.push_back(fs::absolute(f).lexically_normal().string());
    try {
        c.stamp = load_json_file(path.string());
    } catch (const Error& e) {
        return damaged(e.problem());
    }
    if (const std::string problem = stamp_problem(c.stamp, frame, outputs); !problem.empty())
        return damaged(problem);
    const json key = frame_stamp_key(shot, frame, options);
    if (c.stamp["key"] != key) {
        c.reason = key_difference(c.stamp["key"], key);
        return c;
    }
    for (const auto& out : c.stamp["outputs"]) {
        const std::string p = out["path"].get<std::string>();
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
