// multirig render --scene castle|lines|fog|smoke|FILE.json [--rigs RIGS.json] -o DIR [--size WxH]
//   [--spp N] [--seed S] [--multiview] [--no-clip] [--threads N]
// Renders one deep scanline EXR per rig and eye, DIR/<rig>.<eye>.exr (or DIR/<rig>.exr with
// views left/right with --multiview), with the camera and rig as multirig:* header attributes.
// Each rig renders inside its clipping planes (design.md 2): a built-in scene's rigs those of the
// scene's own shot, a rigs file's its "near"/"far"; --no-clip renders the whole scene.
// With --shot SHOT.json [--frames A-B]: the shot's renders, at its camera, each rig clipped by the
// shot's blends, to the file names the shot gives its inputs.
// With --curved SHOT.json: the shot's curved-ray ground truth instead (never clipped),
// DIR/truth.left.exr and DIR/truth.right.exr. The files and their attributes: render/render_job.h.
// With --scene castle --frames A-B -o DIR: the castle's camera move, DIR/castle-move.shot.json
// and its renders frame by frame (pipeline/camera_move.h).
#include <cstdio>
#include <filesystem>
#include <memory>

#include "command.h"
#include "multirig/base/error.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/camera_move.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/shot_render.h"
#include "multirig/render/builtin_scenes.h"
#include "multirig/render/render_job.h"
#include "multirig/render/scene_file.h"
#include "multirig/stereo/rig_config.h"

namespace {
using namespace multirig;

struct RenderArgs {
    std::string scene;
    std::string rigs;
    std::string out;
    std::string size;
    int spp = RenderOptions{}.spp;
    long long seed = 0;  // checked by seed_range(): a negative one is refused
    bool multiview = false;
    int threads = 0;
    std::string curved;  // --curved SHOT.json: the shot's curved-ray ground truth instead
    std::string shot;    // --shot SHOT.json: the shot's renders, clipped by its blends
    std::string frames;  // --frames A-B (with --shot)
    bool no_clip = false;
};

void print_written(const RenderedFile& f, const Camera& cam, bool deep) {
    if (deep)
        std::fprintf(stderr, "multirig: wrote %s (%dx%d, %llu samples, %.1f s)\n", f.path.c_str(),
                     cam.width, cam.height, (unsigned long long)f.samples, f.seconds);
    else
        std::fprintf(stderr, "multirig: wrote %s (%dx%d, %.1f s)\n", f.path.c_str(), cam.width,
                     cam.height, f.seconds);
}

// --curved SHOT.json: the ground truth of the shot (render_job.h). The camera, rigs and blends
// are the shot's (its renders need not exist when the shot has a camera); --spp and --seed should
// be the renders' so that edges match.
void run_curved(const Scene& scene, const std::string& scene_label, const RenderArgs& args) {
    if (!args.rigs.empty() || !args.size.empty())
        throw Error("--curved", "the camera and rigs come from the shot: --rigs and --size do "
                                "not apply");
    if (args.no_clip)
        throw Error("--no-clip", "the truth (--curved) is never clipped: nothing to turn off");
    Shot shot = load_shot(args.curved, 0);
    const Camera cam = *shot.camera;
    std::vector<Rig> rigs;
    for (const auto& r : shot.rigs) rigs.push_back(r.rig);
    if (args.out.empty()) throw Error("-o", "missing output folder");
    TruthFilesOptions o;
    o.render.spp = args.spp;
    o.render.seed = args.seed;
    o.render.threads = cli::use_threads(args.threads);
    o.attributes.strings["multirig:scene"] = scene_label;
    o.attributes.strings["multirig:shot"] = args.curved;
    o.attributes.strings["multirig:truth"] = "curved rays of the shot cast against the scene";
    o.progress.written = [&](const RenderedFile& f) { print_written(f, cam, false); };
    o.cancel = cli::stop_on_signals();
    render_truth_files(scene, cam, rigs, shot.blends, args.out, o);
}

DeepRenderFilesOptions deep_options(const std::string& scene_label, const RenderArgs& args,
                                    const Camera& cam) {
    DeepRenderFilesOptions o;
    o.scene_label = scene_label;
    o.render.spp = args.spp;
    o.render.seed = args.seed;
    o.render.threads = cli::use_threads(args.threads);
    o.multiview = args.multiview;
    o.rigs_where = args.rigs.empty() ? "--rigs" : args.rigs + ":";
    o.progress.written = [cam](const RenderedFile& f) { print_written(f, cam, true); };
    o.cancel = cli::stop_on_signals();
    return o;
}

// --shot SHOT.json: the renders the shot reads (pipeline/shot_render.h), every check before the
// first folder is made.
void run_shot(const Scene& scene, const std::string& scene_label, const RenderArgs& args) {
    if (!args.rigs.empty() || !args.size.empty())
        throw Error("--shot", "the camera and rigs come from the shot: --rigs and --size do "
                              "not apply");
    if (args.no_clip)
        throw Error("--no-clip", "--shot renders each rig inside the planes of the shot's blends; "
                                 "for whole-scene renders use --rigs without --shot");
    if (!args.out.empty())
        throw Error("-o", "--shot writes the file names the shot gives its inputs");
    if (args.multiview)
        throw Error("--multiview", "--shot writes multi-view files where the shot's rigs give "
                                   "\"views\"");
    const Shot shot = load_shot(args.shot);
    if (args.frames.empty() && shot.has_frame_patterns())
        throw Error(args.shot, "file names hold a frame pattern: give --frames A-B");
    const std::vector<int> frames =
        args.frames.empty() ? std::vector<int>{0} : parse_frame_range(args.frames, "--frames");
    const std::vector<ShotRenders> renders = shot_render_targets(shot, frames);
    for (const ShotRenders& sr : renders)
        for (const DeepRenderTarget& t : sr.targets)
            make_output_folder(std::filesystem::path(t.path).parent_path(), t.path);
    for (const ShotRenders& sr : renders)
        render_deep_targets(scene, sr.rigs, sr.targets,
                            deep_options(scene_label, args, sr.rigs.camera));
}

// --scene castle --frames A-B -o DIR: the built-in camera move (pipeline/camera_move.h).
void run_move(const BuiltinScene* builtin, const Scene& scene, const std::string& scene_label,
              const RenderArgs& args) {
    const CameraMove* move = builtin ? find_camera_move(builtin->name) : nullptr;
    if (!move)
        throw Error("--frames", "applies to --shot, or to a built-in scene with a camera move "
                                "(castle)");
    if (!args.rigs.empty())
        throw Error("--rigs", "the camera move's shot gives the rigs of every frame");
    if (args.no_clip || args.multiview)
        throw Error(args.no_clip ? "--no-clip" : "--multiview",
                    "does not apply to the camera move (each frame is clipped by its blend)");
    if (args.out.empty()) throw Error("-o", "missing output folder");
    Camera cam = builtin_rigs(builtin->name).camera;
    if (!args.size.empty()) {
        int w, h;
        parse_image_size(args.size, w, h, "--size");
        cam = scale_rig_set(builtin_rigs(builtin->name), w, h).camera;
    }
    const std::vector<int> frames = parse_frame_range(args.frames, "--frames");
    const std::string shot = render_camera_move(*move, scene, cam, frames, args.out,
                                                deep_options(scene_label, args, cam));
    std::fprintf(stderr, "multirig: wrote %s (composite it: multirig composite %s --frames %s)\n",
                 shot.c_str(), shot.c_str(), args.frames.c_str());
}

void run(const RenderArgs& args) {
    // Everything is validated before the first file is opened, so bad input leaves nothing.
    Scene scene;
    std::string scene_label = args.scene;
    const BuiltinScene* builtin = find_builtin_scene(args.scene);
    if (builtin) {
        scene = builtin_scene(args.scene);
    } else {
        scene = load_scene(args.scene);
        scene_label = std::filesystem::path(args.scene).filename().string();
    }
    if (!args.curved.empty() && !args.shot.empty())
        throw Error("--shot", "--curved renders the truth of a shot, --shot its renders: give one");
    if (!args.curved.empty()) return run_curved(scene, scene_label, args);
    if (!args.shot.empty()) return run_shot(scene, scene_label, args);
    if (!args.frames.empty()) return run_move(builtin, scene, scene_label, args);
    RigSet rigs;
    if (!args.rigs.empty())
        rigs = load_rig_set(args.rigs);
    else if (builtin)
        rigs = builtin_clipped_rigs(args.scene);
    else
        throw Error("--rigs",
                    "required when --scene is a file (built-in scenes: castle, lines, "
                    "fog)");
    if (!args.size.empty()) {
        int w, h;
        parse_image_size(args.size, w, h, "--size");
        rigs = scale_rig_set(rigs, w, h);
    }
    if (args.no_clip) rigs.clips.clear();
    if (args.out.empty()) throw Error("-o", "missing output folder");
    render_deep_files(scene, rigs, args.out, deep_options(scene_label, args, rigs.camera));
}

void setup(CLI::App& app) {
    auto args = std::make_shared<RenderArgs>();
    auto* cmd = app.add_subcommand(
        "render", "Render deep EXR images of a procedural scene from every camera of every rig");
    cmd->add_option("--scene", args->scene,
                    "Built-in scene (" + multirig::builtin_scene_list() + ") or a scene JSON file")
        ->required();
    cmd->add_option("--rigs", args->rigs,
                    "Rigs JSON file (camera + rigs); default: the built-in scene's rigs");
    cmd->add_option("-o,--output", args->out,
                    "Output folder (created if missing); not with --shot");
    cmd->add_option("--size", args->size,
                    "Image size WxH; the camera is scaled to keep the framing");
    cmd->add_option("--spp", args->spp, "Jittered rays per pixel (default 8)")
        ->check(CLI::Range(1, 1024));
    cmd->add_option("--seed", args->seed, "Jitter seed (same seed, same files)")
        ->check(cli::seed_range());
    cmd->add_flag("--multiview", args->multiview,
                  "One multi-part file per rig, DIR/<rig>.exr, with views left and right");
    cmd->add_option("--threads", args->threads,
                    "Threads (0: the CPUs this process may use: affinity mask, cgroup quota)")
        ->check(CLI::Range(0, 1024))
        ->check(cli::not_empty());
    cmd->add_option("--curved", args->curved,
                    "Instead of deep renders: the shot's curved-ray ground truth, "
                    "DIR/truth.left.exr and DIR/truth.right.exr (flat R G B A Z)");
    cmd->add_option("--shot", args->shot,
                    "Instead of --rigs: the shot's renders, at its camera, each rig clipped by "
                    "the shot's blends, to the file names of the shot's inputs");
    cmd->add_option("--frames", args->frames,
                    "With --shot: frames A-B, to expand the frame patterns of its file names; "
                    "with --scene castle alone: the frames of its camera move");
    cmd->add_flag("--no-clip", args->no_clip,
                  "Render the whole scene for every rig (no clipping planes: design.md 2)");
    cmd->callback([args]() { run(*args); });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(render, setup);
