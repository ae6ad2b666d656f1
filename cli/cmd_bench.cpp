// multirig bench [DIR...] [--engines LIST] [--frame-engines LIST] [--threads LIST]
//                [--blend-variants LIST] [--no-oiiotool] [--json FILE]
//   [--memory SMALL_DIR TALL_DIR] [--scratch DIR] [--quadtree-depth N]
// The benchmark of design.md 8 (benchmark_run.h): every configuration in its own child process;
// tables of seconds, ratios, the paper's statistics and peak memory on stdout, JSON to --json.
// `--child JSON` is the child's entry point (one measured configuration, JSON on stdout).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "command.h"
#include "multirig/app/benchmark_run.h"
#include "multirig/base/error.h"
#include "multirig/engines/engine.h"
#include "multirig/io/output_file.h"

namespace multirig::cli {
namespace {

struct BenchArgs {
    std::vector<std::string> dirs;
    std::string engines = "march,quadtree,splat,auto";
    std::string frame_engines = "auto,quadtree,splat";
    bool slow_everywhere = false;
    std::string threads = "1,2";
    bool no_oiiotool = false;
    std::string json;
    std::vector<std::string> memory;
    std::string scratch;
    int quadtree_depth = 7;
    std::string blend_variants;
    std::string child;
};

std::vector<std::string> split(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream in(s);
    for (std::string x; std::getline(in, x, ',');)
        if (!x.empty()) out.push_back(x);
    return out;
}

void run(const BenchArgs& a) {
    if (!a.child.empty()) {
        nlohmann::json j;
        try {
            j = nlohmann::json::parse(a.child);
        } catch (const std::exception& e) {
            throw Error("--child", e.what());
        }
        BenchConfig config = BenchConfig::from_json(j);
        config.threads = use_threads(config.threads);  // the child is the measured application
        std::cout << run_bench_config(config).dump() << std::endl;
        return;
    }
    if (a.dirs.empty()) throw Error("bench", "give at least one render folder (multirig render -o DIR)");
    BenchPlan plan;
    plan.dirs = a.dirs;
    plan.engines.clear();
    for (const std::string& e : split(a.engines)) plan.engines.push_back(parse_engine_kind(e, "--engines"));
    for (const std::string& e : split(a.frame_engines))
        plan.frame_engines.push_back(parse_engine_kind(e, "--frame-engines"));
    plan.slow_engines_every_thread_count = a.slow_everywhere;
    for (const std::string& v : split(a.blend_variants)) {
        parse_blend_variant(v, "--blend-variants");
        plan.blend_variants.push_back(v);
    }
    plan.threads.clear();
    for (const std::string& t : split(a.threads)) {
        try {
            plan.threads.push_back(std::stoi(t));
        } catch (const std::exception&) {
            throw Error("--threads", "not a number: '" + t + "'");
        }
    }
    if (plan.threads.empty()) throw Error("--threads", "give at least one thread count");
    plan.oiiotool = !a.no_oiiotool;
    plan.quadtree_depth = a.quadtree_depth;
    if (a.memory.size() == 2) {
        plan.memory_small = a.memory[0];
        plan.memory_tall = a.memory[1];
    }
    plan.scratch = a.scratch.empty()
                       ? (std::filesystem::temp_directory_path() / "multirig-bench").string()
                       : a.scratch;
    char exe[4096];
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0) throw Error("bench", "cannot find this executable (/proc/self/exe)");
    plan.executable.assign(exe, size_t(n));
    const nlohmann::json j = run_benchmark(plan, std::cout);
    if (!a.json.empty()) {
        write_text_file(a.json, j.dump(2) + "\n");
        std::cout << "wrote " << a.json << "\n";
    }
}

void setup(CLI::App& app) {
    auto args = std::make_shared<BenchArgs>();
    auto* cmd = app.add_subcommand("bench", "Benchmark the engines against OpenEXR and oiiotool on "
                                            "render folders (design.md 8)");
    cmd->add_option("dirs", args->dirs, "Render folders holding fg/bg .left/.right .exr");
    cmd->add_option("--engines", args->engines, "Comma-separated engines (reference is slow)");
    cmd->add_option("--frame-engines", args->frame_engines,
                    "Engines timed as whole composites, read to write");
    cmd->add_flag("--slow-engines-every-thread-count", args->slow_everywhere,
                  "Run reference and march at every thread count (default: the last only)");
    cmd->add_option("--threads", args->threads, "Comma-separated thread counts (default 1,2)");
    cmd->add_flag("--no-oiiotool", args->no_oiiotool, "Skip the oiiotool processes");
    cmd->add_option("--json", args->json, "Write every figure as JSON");
    cmd->add_option("--memory", args->memory, "SMALL_DIR TALL_DIR: compare peak memory")
        ->expected(2);
    cmd->add_option("--scratch", args->scratch, "Folder for outputs (default: TMP/multirig-bench)");
    cmd->add_option("--quadtree-depth", args->quadtree_depth, "Quadtree max depth")
        ->check(CLI::Range(1, kQuadtreeDepthMax));
    cmd->add_option("--blend-variants", args->blend_variants,
                    "Comma-separated blend options measured besides the defaults, "
                    "RESAMPLE/VISIBILITY (e.g. nearest/false,linear/false)");
    cmd->add_option("--child", args->child, "(internal) measure one configuration")->group("");
    cmd->callback([args] { run(*args); });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(bench, setup);

}  // namespace multirig::cli
