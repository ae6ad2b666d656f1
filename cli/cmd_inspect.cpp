// multirig inspect FILE [--json] [--max-memory SIZE] [--depth-range Z0,Z1]: what an OpenEXR file holds (exr_inspect.h).
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.h"
#include "multirig/io/exr_inspect.h"
#include "multirig/io/exr_reader.h"

namespace {

struct InspectArgs {
    std::string file;
    bool json = false;
    std::string max_memory = "4G";
    bool check = false;
    std::string view;
    std::string depth_range;
};

void setup(CLI::App& app) {
    auto args = std::make_shared<InspectArgs>();
    auto* cmd = app.add_subcommand("inspect", "Describe an OpenEXR file: parts, views, channels, "
                                              "windows, attributes, deep sample statistics");
    cmd->add_option("file", args->file, "OpenEXR file")->required();
    cmd->add_flag("--json", args->json, "Print JSON instead of text");
    cmd->add_option("--max-memory", args->max_memory,
                    "Memory cap per block of rows read, e.g. 4G, 512M (default 4G)");
    cmd->add_flag("--check", args->check,
                  "Also require the file to be usable as a multirig deep input (a deep part with "
                  "Z and A channels, the --view if given): exit 2 with the reason otherwise");
    cmd->add_option("--view", args->view, "With --check: the view that must be present (left/right)");
    cmd->add_option("--depth-range", args->depth_range,
                    "Z0,Z1: also count the deep samples in depths [Z0, Z1) (e.g. a blend "
                    "interval: 20,60); volume samples count when they overlap it");
    cmd->callback([args]() {
        size_t cap = multirig::parse_byte_size(args->max_memory, "--max-memory");
        std::optional<std::array<double, 2>> range;
        if (!args->depth_range.empty())
            range = multirig::parse_depth_range(args->depth_range, "--depth-range");
        if (args->check) {
            multirig::ReadOptions opt;
            opt.view = args->view;
            opt.max_memory = cap;
            multirig::DeepExrReader reader(args->file, opt);  // throws the reason it is unusable
        }
        multirig::Inspection ins = multirig::inspect_exr(args->file, cap, range);
        if (args->json)
            std::cout << multirig::to_json(ins).dump(2) << "\n";
        else
            std::cout << multirig::to_text(ins);
    });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(inspect, setup);
