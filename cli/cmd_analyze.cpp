// multirig analyze SHOT.json [--json] [--svg FILE] [--frame N | --frames A-B]
#include <fstream>
#include <iostream>
#include <optional>

#include "command.h"
#include "multirig/app/analysis_report.h"
#include "multirig/app/frames_analysis.h"
#include "multirig/base/error.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/frame_outputs.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/frame_rigs.h"
#include "multirig/pipeline/shot.h"

namespace multirig::cli {
namespace {

struct AnalyzeArgs {
    std::string shot, svg;
    bool json = false;
    std::optional<int> frame;
    std::string frames;
};

// --frames A-B: the blends and rigs frame by frame (app/frames_analysis.h).
void run_frames(const AnalyzeArgs& a) {
    if (a.frame) throw Error("--frames", "give --frame N or --frames A-B, not both");
    const Shot shot = load_shot(a.shot);
    const std::vector<int> frames = parse_frame_range(a.frames, "--frames");
    if (!a.svg.empty()) check_side_output(shot, frames.front(), a.svg, {".svg"}, "--svg");
    for (const auto& w : validate_shot_frames(shot, frames, true)) warn(w);
    const std::vector<FrameAnalysis> an = analyze_frames(shot, frames);
    if (a.json)
        std::cout << frames_analysis_json(an).dump(2) << "\n";
    else
        std::cout << frames_analysis_text(an);
    if (!a.svg.empty()) write_text_file(a.svg, frames_analysis_svg(an));
}

void run(const AnalyzeArgs& a) {
    if (!a.frames.empty()) return run_frames(a);
    // --frame: that frame's camera and rigs, as its renders' headers give and check them
    // (frame_rigs.h); without it, frame 0's where the shot types no values.
    Shot shot = load_shot(a.shot);
    if (a.frame)
        shot = shot_at_frame(shot, resolve_frame_rigs(shot, *a.frame));
    else
        resolve_camera(shot, 0);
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
    cmd->add_option("--frame", args->frame,
                    "Analyze this frame's camera and rigs, read from (and checked against) its "
                    "renders' headers");
    cmd->add_option("--frames", args->frames,
                     "Frames A-B: each frame's blends and rigs (keys evaluated, headers read), "
                     "with --svg a chart of them over the frames");
    cmd->callback([args] { run(*args); });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(analyze, setup);

}  // namespace multirig::cli
