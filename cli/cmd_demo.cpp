// multirig demo [-o DIR] [--size WxH] [--spp N] [--seed S] [--threads N] [--ocio CONFIG]
//               [--frames A-B [--truth-every N]]
// The project's result in one folder (demo.h): castle rendered by two rigs, composited with
// bezier/mix and, for comparison, hard, linear and paper; ground truth, errors, previews. With
// --frames: the castle move instead, into DIR/move (move_demo.h).
#include <cstdio>
#include <memory>

#include "command.h"
#include "multirig/app/demo.h"
#include "multirig/app/move_demo.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/base/error.h"

namespace multirig::cli {
namespace {

struct DemoArgs {
    std::string out = "multirig-demo";
    std::string size = "1024x429";
    int spp = DemoOptions{}.spp;
    long long seed = 0;  // checked by seed_range(): a negative one is refused
    int threads = 0;
    std::string ocio;
    std::string frames;
    int truth_every = 1;
};

// --frames: the castle move, its keyed shot composited and measured frame by frame.
void run_move(const DemoArgs& a) {
    MoveDemoOptions o;
    o.dir = a.out;
    o.frames = parse_frame_range(a.frames, "--frames");
    parse_image_size(a.size, o.width, o.height, "--size");
    o.spp = a.spp;
    o.seed = a.seed;
    o.threads = use_threads(a.threads);
    o.truth_every = a.truth_every;
    o.display = open_display(a.ocio, {});
    o.cancel = stop_on_signals();
    o.log = [](const std::string& line) { std::fprintf(stderr, "multirig: %s\n", line.c_str()); };
    const MoveDemoResult r = run_move_demo(o);
    std::printf("%s", move_errors_text(r.errors).c_str());
    std::printf("(mean absolute RGBA error of each frame against its curved-ray truth)\n"
                "stereo QC: %s; this run %.2f s; see %s/move/README.txt\n",
                r.within_limits ? "every frame within the tv limits"
                                : "some frames outside the tv limits",
                r.seconds, a.out.c_str());
}

void run(const DemoArgs& a) {
    if (!a.frames.empty()) return run_move(a);
    DemoOptions o;
    o.dir = a.out;
    parse_image_size(a.size, o.width, o.height, "--size");
    o.spp = a.spp;
    o.seed = a.seed;
    o.threads = use_threads(a.threads);
    o.display = open_display(a.ocio, {});
    o.cancel = stop_on_signals();
    o.log = [](const std::string& line) { std::fprintf(stderr, "multirig: %s\n", line.c_str()); };
    DemoResult r = run_demo(o);
    std::printf("%-9s %-7s %-6s %12s %12s %9s\n", "variant", "shape", "alpha", "err left",
                "err right", "seconds");
    for (const auto& v : r.variants)
        std::printf("%-9s %-7s %-6s %12.5f %12.5f %9.2f%s\n", v.name.c_str(), v.shape.c_str(),
                    v.alpha.c_str(), v.error[0].mean_abs_rgba, v.error[1].mean_abs_rgba,
                    v.seconds, v.reused ? " (reused)" : "");
    std::printf("(mean absolute RGBA error against the curved-ray ground truth of the main shot, "
                "bezier rays: the seamless image every variant aims at)\n");
    std::printf("renders %.2f s%s, truth %.2f s%s, this run %.2f s; see %s/README.txt\n",
                r.render_seconds, r.renders_reused ? " (reused)" : "", r.truth_seconds,
                r.truth_reused ? " (reused)" : "", r.seconds, a.out.c_str());
}

void setup(CLI::App& app) {
    auto args = std::make_shared<DemoArgs>();
    CLI::App* cmd = app.add_subcommand(
        "demo",
        "Render castle with two rigs, composite it (bezier/mix, hard, linear, paper, "
        "before: nearest without visibility, unclipped, nowindow), "
        "compare with the curved-ray ground truth");
    cmd->add_option("-o,--output", args->out, "Output folder (default multirig-demo)");
    cmd->add_option("--size", args->size, "Image size WxH (default 1024x429)");
    cmd->add_option("--spp", args->spp, "Rays per pixel of renders and truth (default 8)")
        ->check(CLI::Range(1, 1024));
    cmd->add_option("--seed", args->seed, "Jitter seed")->check(seed_range());
    cmd->add_option("--threads", args->threads,
                    "Threads (0: the CPUs this process may use: affinity mask, cgroup quota)")
        ->check(CLI::Range(0, 1024))
        ->check(not_empty());
    add_ocio_option(cmd, args->ocio);
    cmd->add_option("--frames", args->frames,
                    "Frames A-B of the castle move instead (a dolly and its keyed shot), into "
                    "DIR/move");
    cmd->add_option("--truth-every", args->truth_every,
                    "With --frames: measure every N-th frame against the truth (and the last)")
        ->check(CLI::Range(1, 1000000));
    cmd->callback([args] { run(*args); });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(demo, setup);

}  // namespace multirig::cli
