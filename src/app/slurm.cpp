#include "multirig/app/slurm.h"

#include <cstdlib>
#include <regex>
#include <sstream>

#include "multirig/base/error.h"
#include "multirig/base/run_program.h"

namespace multirig {

namespace {

std::string first_line(const std::string& text) {
    std::string line = text.substr(0, text.find('\n'));
    return line.empty() ? text : line;
}

std::string join(const std::vector<std::string>& ids) {
    std::string s;
    for (const auto& id : ids) s += (s.empty() ? "" : ",") + id;
    return s;
}

std::vector<std::string> split(const std::string& text, char sep) {
    std::vector<std::string> out;
    std::stringstream in(text);
    for (std::string part; std::getline(in, part, sep);) out.push_back(part);
    return out;
}

// Adds "ID|STATE|..." lines; `exit_field` is the index of sacct's "code:signal" field (-1: none).
void add_task_lines(const std::string& text, int reason_field, int exit_field, SlurmTasks& t) {
    for (const auto& line : split(text, '\n')) {
        const auto f = split(line, '|');
        if (f.size() < 2) continue;
        SlurmTask task;
        task.state = f[1].substr(0, f[1].find(' '));  // "CANCELLED by 0" -> CANCELLED
        if (reason_field >= 0 && size_t(reason_field) < f.size())
            task.reason = f[size_t(reason_field)];
        if (exit_field >= 0 && size_t(exit_field) < f.size())
            task.exit_code = std::atoi(f[size_t(exit_field)].c_str());
        for (const auto& id : expand_task_ids(f[0])) t.tasks[id] = task;
    }
}

}  // namespace

std::string sbatch_submit(const std::vector<std::string>& args, const std::string& script) {
    if (!program_on_path("sbatch"))
        throw Error("sbatch",
                    "not found on PATH (install slurm-client, or use --dry-run to only "
                    "write the job script)");
    std::vector<std::string> argv{"sbatch", "--parsable"};
    argv.insert(argv.end(), args.begin(), args.end());
    argv.push_back(script);
    const ProgramRun run = run_program(argv, 120);
    if (run.exit_code != 0)
        throw Error("sbatch",
                    "refused the job: " + first_line(run.err.empty() ? run.out : run.err));
    // --parsable prints "ID" or "ID;CLUSTER".
    static const std::regex id(R"(^\s*(\d+)(;\S+)?\s*$)");
    std::smatch m;
    if (!std::regex_match(run.out, m, id))
        throw Error("sbatch", "printed '" + first_line(run.out) + "', not a job id");
    return m.str(1);
}

std::vector<std::string> expand_task_ids(const std::string& id) {
    static const std::regex bracket(R"(^(\d+)_\[([0-9,\-]+)(%\d+)?\]$)");
    std::smatch m;
    if (!std::regex_match(id, m, bracket)) return {id};
    std::vector<std::string> out;
    for (const auto& range : split(m.str(2), ',')) {
        const auto dash = range.find('-');
        const int a = std::atoi(range.substr(0, dash).c_str());
        const int b = dash == std::string::npos ? a : std::atoi(range.substr(dash + 1).c_str());
        for (int i = a; i <= b && out.size() < 1000000; ++i)
            out.push_back(m.str(1) + "_" + std::to_string(i));
    }
    return out;
}

SlurmTasks slurm_tasks(const std::vector<std::string>& job_ids) {
    SlurmTasks t;
    if (job_ids.empty()) return t;
    const std::string ids = join(job_ids);
    try {
        if (program_on_path("sacct")) {
            const ProgramRun run = run_program(
                {"sacct", "-n", "-P", "-X", "-j", ids, "--format=JobID,State,ExitCode"}, 30);
            if (run.exit_code == 0) {
                add_task_lines(run.out, -1, 2, t);
                t.source = "sacct";
                return t;
            }
            t.note = "sacct: " + first_line(run.err);
        }
        if (!program_on_path("squeue")) {
            t.note += (t.note.empty() ? "" : "; ") + std::string("squeue not found on PATH");
            return t;
        }
        const ProgramRun run =
            run_program({"squeue", "-h", "-r", "--states=all", "-j", ids, "-o", "%i|%T|%r"}, 30);
        // One id the controller no longer knows (finished longer ago than MinJobAge) is an
        // error for squeue; it is an empty answer here.
        if (run.exit_code == 0 || run.err.find("Invalid job id") != std::string::npos) {
            add_task_lines(run.out, 2, -1, t);
            t.source = "squeue";
        } else {
            t.note += (t.note.empty() ? "" : "; ") + ("squeue: " + first_line(run.err));
        }
    } catch (const Error& e) {
        t.note += (t.note.empty() ? "" : "; ") + std::string(e.what());
    }
    return t;
}

}  // namespace multirig
