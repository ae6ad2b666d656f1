#include "multirig/app/farm_job.h"

#include <algorithm>
#include <cctype>
#include <regex>
#include <sstream>

#include "multirig/app/slurm.h"
#include "multirig/base/echoed.h"
#include "multirig/base/error.h"
#include "multirig/base/utc_time.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/base/json.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A word for bash: single quotes, with ' written as '\''.
std::string sh_quote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

// A value in an #SBATCH line (sbatch splits those on blanks unless double-quoted).
std::string directive_value(const std::string& s) {
    return s.find_first_of(" \t") == std::string::npos ? s : "\"" + s + "\"";
}

// What may be in an option that reaches a script: no control character (a newline would start a
// line of its own, an #SBATCH directive or a command) and no '"' (a directive's quote).
void check_script_text(const std::string& text, const std::string& where) {
    if (holds_control_character(text) || text.find('"') != std::string::npos)
        throw Error(where, echoed(text) +
                               " holds a control character or a '\"', which cannot go into the "
                               "job script");
}

// Slurm's names (partitions, accounts, QOS): letters, digits, '_', '-', '.'; `list` allows
// several separated by ',' (sbatch --partition=a,b).
void check_slurm_name(const std::string& name, const std::string& where, bool list) {
    const bool ok = std::all_of(name.begin(), name.end(), [&](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' ||
               (list && c == ',');
    });
    if (!ok)
        throw Error(where, echoed(name) + " is not a Slurm name (letters, digits, '_', '-', '.'" +
                               (list ? "; several separated by ','" : "") + ")");
}

// sbatch --mem: a number of megabytes, or with a unit K, M, G or T.
void check_slurm_memory(const std::string& mem, const std::string& where) {
    static const std::regex size("[0-9]+[KMGTkmgt]?");
    if (!std::regex_match(mem, size))
        throw Error(where, echoed(mem) + " is not a memory size for sbatch (e.g. 8G, 500M)");
}

std::string header_comment(const FarmJobSpec& spec, const std::string& what) {
    std::ostringstream s;
    s << "#!/bin/bash\n"
      << "# " << what << "\n"
      << "# Shot " << spec.shot << (spec.frames.empty() ? "" : ", frames " + spec.frames) << ".\n"
      << "# Written by `multirig farm submit` (multirig " << MULTIRIG_VERSION << "), "
      << utc_time_text() << ".\n"
      << "# docs/farm.md: the same command per chunk on OpenCue, Deadline or Tractor.\n";
    return s.str();
}

std::string common_directives(const FarmJobSpec& spec) {
    std::ostringstream s;
    if (!spec.partition.empty())
        s << "#SBATCH --partition=" << directive_value(spec.partition) << "\n";
    return s.str();
}

std::string chunk_count_text(size_t n) {
    return std::to_string(n) + (n == 1 ? " chunk" : " chunks");
}

}  // namespace

std::string FrameChunk::range() const {
    if (frames.empty()) return "";
    if (frames.size() == 1) return std::to_string(frames[0]);
    const int step = frames[1] - frames[0];
    std::string r = std::to_string(frames.front()) + "-" + std::to_string(frames.back());
    return step == 1 ? r : r + "x" + std::to_string(step);
}

std::vector<FrameChunk> make_chunks(const std::vector<int>& frames, int chunk_size) {
    std::vector<FrameChunk> chunks;
    for (int f : frames) {
        // A chunk takes the next frame while it has room and the frame keeps the chunk's step.
        const FrameChunk* c = chunks.empty() ? nullptr : &chunks.back();
        const bool fits =
            c && int(c->frames.size()) < chunk_size &&
            (c->frames.size() < 2 || f - c->frames.back() == c->frames[1] - c->frames[0]);
        if (!fits) chunks.push_back({});
        chunks.back().frames.push_back(f);
    }
    return chunks;
}

std::string frame_list_text(const std::vector<int>& frames) {
    if (frames.empty()) return "none";
    std::string s;
    for (size_t i = 0; i < frames.size();) {
        size_t j = i;
        while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1) ++j;
        s.append(s.empty() ? "" : ", ").append(std::to_string(frames[i]));
        if (j > i) s.append("-").append(std::to_string(frames[j]));
        i = j + 1;
    }
    return s;
}

std::string default_job_name(const std::string& shot_file) {
    return fs::path(shot_file).stem().string() + "-farm";
}

fs::path farm_job_folder(const std::string& shot_file, const std::string& job_name) {
    return fs::path(shot_file).parent_path() / job_name;
}

std::string array_job_script(const FarmJobSpec& spec, const fs::path& folder) {
    std::ostringstream s;
    s << header_comment(spec, "multirig farm job: " + chunk_count_text(spec.chunks.size()) +
                                  " of the shot, one Slurm array task each.")
      << "# Resubmit by hand (every task skips the frames whose stamp is current):\n"
      << "#   sbatch " << (folder / "job.sh").string() << "\n"
      << "#SBATCH --job-name=" << directive_value(spec.job_name) << "\n"
      << "#SBATCH --array=0-" << spec.chunks.size() - 1
      << (spec.max_running > 0 ? std::string("%").append(std::to_string(spec.max_running)) : "")
      << "\n"
      << "#SBATCH --cpus-per-task=" << spec.cpus_per_task << "\n"
      << "#SBATCH --ntasks=1\n"
      << (spec.mem.empty() ? "" : "#SBATCH --mem=" + directive_value(spec.mem) + "\n")
      << common_directives(spec)
      << "#SBATCH --output=" << directive_value((folder / "logs" / "%A_%a.out").string()) << "\n"
      << "set -u\n"
      << "MULTIRIG=" << sh_quote(spec.multirig) << "\n"
      << "SHOT=" << sh_quote(spec.shot) << "\n"
      << "LOGS=" << sh_quote((folder / "logs").string()) << "\n"
      << "# Array task i composites CHUNKS[i] (frames A-B, A or A-BxSTEP).\n"
      << "CHUNKS=(";
    for (size_t i = 0; i < spec.chunks.size(); ++i) s << (i ? " " : "") << spec.chunks[i].range();
    s << ")\n"
      << "# 0: the task's CPU allowance (the affinity mask Slurm's task binding sets from\n"
      << "# --cpus-per-task, and the cgroup quota). On a cluster without task binding\n"
      << "# (TaskPlugin=task/none) set THREADS=$SLURM_CPUS_PER_TASK.\n"
      << "THREADS=0\n\n"
      << "frames=${CHUNKS[$SLURM_ARRAY_TASK_ID]}\n"
      << "echo \"multirig farm: task ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID} on $(hostname): "
         "frames $frames\"\n"
      << "\"$MULTIRIG\" composite \"$SHOT\" --frames \"$frames\" --skip-done --threads "
         "\"$THREADS\"\n"
      << "status=$?\n"
      << "# The exit status, for `multirig farm status` on clusters without accounting (sacct).\n"
      << "echo \"$status\" > \"$LOGS/${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}.exit\"\n"
      << "exit \"$status\"\n";
    return s.str();
}

std::string collect_job_script(const FarmJobSpec& spec, const fs::path& folder) {
    const std::string frames = spec.frames.empty() ? "" : " --frames " + sh_quote(spec.frames);
    const std::string name = " --job-name " + sh_quote(spec.job_name);
    std::ostringstream s;
    s << header_comment(spec,
                        "multirig collect job: after every task of the array, the shot's "
                        "status and report.")
      << "#SBATCH --job-name=" << directive_value(spec.job_name + "-collect") << "\n"
      << "#SBATCH --cpus-per-task=1\n"
      << "#SBATCH --ntasks=1\n"
      << common_directives(spec)
      << "#SBATCH --output=" << directive_value((folder / "logs" / "collect_%j.out").string())
      << "\n"
      << "set -u\n"
      << "MULTIRIG=" << sh_quote(spec.multirig) << "\n"
      << "SHOT=" << sh_quote(spec.shot) << "\n"
      << "\"$MULTIRIG\" farm status \"$SHOT\"" << name << frames << "\n"
      << "\"$MULTIRIG\" report \"$SHOT\"" << name << frames << " -o "
      << sh_quote((folder / "report").string()) << "\n";
    return s.str();
}

json FarmSubmission::to_json() const {
    json c = json::array();
    for (const auto& chunk : chunks) c.push_back(chunk.range());
    return {{"array_job_id", array_job_id},
            {"collect_job_id", collect_job_id},
            {"chunks", c},
            {"frames", frames},
            {"submitted_at", submitted_at}};
}

FarmSubmission FarmSubmission::from_json(const json& j) {
    FarmSubmission s;
    s.array_job_id = j.at("array_job_id").get<std::string>();
    s.collect_job_id = j.value("collect_job_id", "");
    s.frames = j.value("frames", "");
    s.submitted_at = j.value("submitted_at", "");
    for (const auto& c : j.at("chunks"))
        s.chunks.push_back({parse_frame_range(c.get<std::string>(), "submissions.json: chunks")});
    return s;
}

std::vector<FarmSubmission> read_submissions(const fs::path& folder) {
    const fs::path file = folder / "submissions.json";
    std::vector<FarmSubmission> out;
    if (!fs::exists(file)) return out;
    const json all = load_json_file(file.string());  // a FIFO or a damaged file: an Error
    try {
        for (const auto& j : all.at("submissions")) out.push_back(FarmSubmission::from_json(j));
    } catch (const json::exception& e) {
        throw Error(file.string(), std::string("damaged: ") + e.what());
    }
    return out;
}

void check_farm_spec(const FarmJobSpec& spec) {
    check_script_text(spec.shot, "shot");
    check_script_text(spec.multirig, "the multirig binary");
    check_script_text(spec.job_name, "--job-name");
    check_script_text(spec.frames, "--frames");
    if (!spec.partition.empty()) check_slurm_name(spec.partition, "--partition", true);
    if (!spec.mem.empty()) check_slurm_memory(spec.mem, "--mem");
}

FarmSubmission submit_farm_job(const FarmJobSpec& spec, bool dry_run) {
    check_farm_spec(spec);
    if (spec.chunks.empty()) throw Error(spec.shot, "no frames to submit");
    const fs::path folder = farm_job_folder(spec.shot, spec.job_name);
    make_output_folder(folder / "logs");
    write_text_file(folder / "job.sh", array_job_script(spec, folder));
    write_text_file(folder / "collect.sh", collect_job_script(spec, folder));
    fs::permissions(folder / "job.sh", fs::perms::owner_exec | fs::perms::group_exec,
                    fs::perm_options::add);
    fs::permissions(folder / "collect.sh", fs::perms::owner_exec | fs::perms::group_exec,
                    fs::perm_options::add);
    FarmSubmission sub;
    sub.chunks = spec.chunks;
    sub.frames = spec.frames;
    sub.submitted_at = utc_time_text();
    if (dry_run) return sub;

    std::vector<std::string> args;
    if (spec.hold) args.push_back("--hold");
    sub.array_job_id = sbatch_submit(args, (folder / "job.sh").string());
    // Recorded before the collect job is submitted: the array runs whatever happens next.
    std::vector<FarmSubmission> all = read_submissions(folder);
    auto save = [&] {
        json list = json::array();
        for (const auto& s : all) list.push_back(s.to_json());
        write_text_file(folder / "submissions.json", json{{"submissions", list}}.dump(2) + "\n");
    };
    all.push_back(sub);
    save();
    sub.collect_job_id =
        sbatch_submit({"--dependency=afterany:" + sub.array_job_id, "--kill-on-invalid-dep=yes"},
                      (folder / "collect.sh").string());
    all.back() = sub;
    save();
    return sub;
}

}  // namespace multirig
