// multirig analyze SHOT.json [--json] [--svg FILE]
#include <fstream>
#include <iostream>

#include "command.h"
#include "multirig/app/analysis_report.h"
#include "multirig/base/error.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/frame_outputs.h"
#include "multirig/pipeline/shot.h"

namespace multirig::cli {
namespace {

struct AnalyzeArgs {
    std::string shot, svg;
    bool json = false;
};

void run(const AnalyzeArgs& a) {
    const Shot shot = load_shot(a.shot, 0);  // frame 0 gives the camera when the shot has none
    if (!a.svg.empty()) check_side_output(shot, 0, a.svg, {".svg"}, "--svg");
    // Inconsistent blends are reported, not refused: showing them is what analyze is for.
    for (const auto& w : validate_shot(shot, true)) warn(w);
    const ShotAnalysis an = analyze_shot(shot_camera(shot), shot.rig_list(), shot.blends);
    if (a.json)
        std::cout << analysis_json(an).dump(2) << "\n";
    else
        std::cout << analysis_text(an);
    if (!a.svg.empty()) write_text_file(a.svg, analysis_svg(an));
}

void setup(CLI::App& app) {
    auto args = std::make_shared<AnalyzeArgs>();
    CLI::App* cmd = app.add_subcommand("analyze", "Parallax of the composite in each blend");
    cmd->add_option("shot", args->shot, "Shot file (JSON)")->required();
    cmd->add_flag("--json", args->json, "JSON instead of a table");
    cmd->add_option("--svg", args->svg, "Write an SVG plot and a top view of cast rays");
    cmd->callback([args] { run(*args); });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(analyze, setup);

}  // namespace multirig::cli
