// multirig flatten IN [IN ...] -o OUT [--view left|right|all] [--max-memory SIZE]
//   [--block-rows N] [--threads N] [--ocio CONFIG]
// Merges the inputs as render passes of one camera and flattens them into a flat EXR or a PNG
// preview, streaming blocks of rows: the flatten job (pipeline/flatten_job.h).
#include <memory>
#include <string>
#include <vector>

#include "command.h"
#include "multirig/io/exr_inspect.h"
#include "multirig/pipeline/flatten_job.h"

namespace multirig::cli {
namespace {

struct FlattenArgs {
    std::vector<std::string> inputs;
    std::string output;
    std::string view;  // "", "left", "right", "all" (or any view name)
    std::string max_memory = "4G";
    int threads = 0;
    int block_rows = FlattenJobOptions{}.block_rows;
    std::string ocio;
};

void run(const FlattenArgs& a) {
    FlattenJobOptions o;
    o.threads = use_threads(a.threads);
    o.max_memory = parse_byte_size(a.max_memory, "--max-memory");
    o.view = a.view;
    o.block_rows = a.block_rows;
    o.cancel = stop_on_signals();
    o.display = *open_display(a.ocio, {});
    const FlattenJobResult r = run_flatten_job(a.inputs, a.output, o);
    for (const auto& per_view : r.reports)
        for (size_t k = 0; k < per_view.size(); ++k)
            if (per_view[k].any_fix()) warn(a.inputs[k] + ": " + per_view[k].to_string());
    if (r.stats.dropped_uint) warn("uint channels (ids) are not part of flat output; dropped");
}

void setup(CLI::App& app) {
    auto a = std::make_shared<FlattenArgs>();
    auto* cmd = app.add_subcommand(
        "flatten", "Merge deep images (render passes) and flatten them to a flat EXR or PNG");
    cmd->add_option("inputs", a->inputs, "deep EXR files (passes of one camera)")->required();
    cmd->add_option("-o,--output", a->output, "output: .exr (flat) or .png (preview)")->required();
    cmd->add_option("--view", a->view,
                    "view of multi-view inputs: left, right or all (default: all for .exr, the "
                    "first view for .png)");
    cmd->add_option("--max-memory", a->max_memory, "cap on the samples one read holds (e.g. 2G)")
        ->capture_default_str();
    cmd->add_option("--threads", a->threads,
                    "Threads (0: the CPUs this process may use: affinity mask, cgroup quota)")
        ->capture_default_str()
        ->check(not_empty());
    cmd->add_option("--block-rows", a->block_rows, "rows read and flattened at a time")
        ->capture_default_str();
    add_ocio_option(cmd, a->ocio);
    cmd->callback([a] { run(*a); });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(flatten, setup);

}  // namespace multirig::cli
