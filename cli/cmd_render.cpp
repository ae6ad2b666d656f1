// multirig render --scene castle|lines|fog|smoke|FILE.json [--rigs RIGS.json] -o DIR [--size WxH]
//   [--spp N] [--seed S] [--multiview] [--threads N]
// Renders one deep scanline EXR per rig and eye, DIR/<rig>.<eye>.exr (or DIR/<rig>.exr with
// views left/right with --multiview), with the camera and rig as multirig:* header attributes.
// With --curved SHOT.json: the shot's curved-ray ground truth instead (curved_truth.h),
// DIR/truth.left.exr and DIR/truth.right.exr.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "command.h"
#include "multirig/render/builtin_scenes.h"
#include "multirig/render/curved_truth.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/render/deep_renderer.h"
#include "multirig/base/error.h"
#include "multirig/io/output_file.h"
#include "multirig/io/exr_writer.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/stereo/rig_config.h"
#include "multirig/render/scene_file.h"

namespace {
using namespace multirig;

struct RenderArgs {
    std::string scene;
    std::string rigs;
    std::string out;
    std::string size;
    int spp = RenderOptions{}.spp;
    uint64_t seed = 0;
    bool multiview = false;
    int threads = 0;
    std::string curved;  // --curved SHOT.json: the shot's curved-ray ground truth instead
};

// Rows rendered and written per block: bounded memory whatever the image height.
constexpr int kBlockRows = 32;


ExrAttributes attributes(const std::string& scene, const Camera& cam, const Rig& rig,
                         const RenderArgs& args, const char* eye) {
    ExrAttributes a;
    a.strings["multirig:version"] = MULTIRIG_VERSION;
    a.strings["multirig:scene"] = scene;
    a.strings["multirig:rig"] = rig.name;
    if (eye) a.strings["multirig:eye"] = eye;
    a.strings["multirig:seed"] = std::to_string(args.seed);
    a.numbers["multirig:focal_px"] = cam.focal_px;
    a.numbers["multirig:cx"] = cam.cx;
    a.numbers["multirig:cy"] = cam.cy;
    a.numbers["multirig:interaxial"] = rig.interaxial;
    a.numbers["multirig:hit_px"] = rig.hit_px;
    double zc = rig.convergence(cam);
    if (std::isfinite(zc)) a.numbers["multirig:convergence"] = zc;
    a.numbers["multirig:spp"] = args.spp;
    return a;
}

// --curved SHOT.json: the ground truth of the shot (curved_truth.h), DIR/truth.<eye>.exr, flat
// R G B A Z (float). The camera, rigs and blends are the shot's (its renders need not exist when
// the shot has a camera); --spp and --seed should be the renders' so that edges match.
void run_curved(const Scene& scene, const std::string& scene_label, const RenderArgs& args) {
    if (!args.rigs.empty() || !args.size.empty())
        throw Error("--curved", "the camera and rigs come from the shot: --rigs and --size do "
                                "not apply");
    Shot shot = load_shot_with_camera(args.curved, 0);
    const Camera cam = *shot.camera;
    std::vector<Rig> rigs;
    for (const auto& r : shot.rigs) rigs.push_back(r.rig);
    if (args.out.empty()) throw Error("-o", "missing output folder");
    std::filesystem::path dir(args.out);
    make_output_folder(dir, args.out);
    CurvedRenderOptions o;
    o.spp = args.spp;
    o.seed = args.seed;
    o.threads = cli::use_threads(args.threads);
    for (int e = 0; e < 2; ++e) {
        auto t0 = std::chrono::steady_clock::now();
        const Eye eye = eye_at(e);
        FlatImage img = render_curved(scene, cam, rigs, shot.blends, eye,
                                      {0, 0, cam.width, cam.height}, o);
        ExrAttributes a;
        a.strings["multirig:version"] = MULTIRIG_VERSION;
        a.strings["multirig:scene"] = scene_label;
        a.strings["multirig:shot"] = args.curved;
        a.strings["multirig:eye"] = to_string(eye);
        a.strings["multirig:truth"] = "curved rays of the shot cast against the scene";
        a.numbers["multirig:focal_px"] = cam.focal_px;
        a.numbers["multirig:spp"] = args.spp;
        const std::string path = (dir / ("truth." + std::string(to_string(eye)) + ".exr")).string();
        write_flat_exr(path, img, a);
        std::fprintf(stderr, "multirig: wrote %s (%dx%d, %.1f s)\n", path.c_str(), cam.width,
                     cam.height,
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
}

void run(const RenderArgs& args) {
    // Everything is validated before the first file is opened, so bad input leaves nothing.
    Scene scene;
    RigSet rigs;
    std::string scene_label = args.scene;
    const BuiltinScene* builtin = find_builtin_scene(args.scene);
    if (builtin) {
        scene = builtin_scene(args.scene);
    } else {
        scene = load_scene(args.scene);
        scene_label = std::filesystem::path(args.scene).filename().string();
    }
    if (!args.curved.empty()) return run_curved(scene, scene_label, args);
    if (!args.rigs.empty())
        rigs = load_rig_set(args.rigs);
    else if (builtin)
        rigs = builtin_rigs(args.scene);
    else
        throw Error("--rigs",
                    "required when --scene is a file (built-in scenes: castle, lines, "
                    "fog)");
    std::string rigs_where = args.rigs.empty() ? "--rigs" : args.rigs + ":";
    for (size_t k = 0; k < rigs.rigs.size(); ++k) {
        const std::string& n = rigs.rigs[k].name;
        if (n.find_first_of("/\\") != std::string::npos || n == "." || n == ".." || n[0] == '.')
            throw Error(json_path(rigs_where, "rigs[" + std::to_string(k) + "].name"),
                        "'" + n + "' cannot be used in a file name");
    }
    if (!args.size.empty()) {
        int w, h;
        parse_image_size(args.size, w, h, "--size");
        rigs = scale_rig_set(rigs, w, h);
    }
    const Camera cam = rigs.camera;
    if (args.out.empty()) throw Error("-o", "missing output folder");
    std::filesystem::path dir(args.out);
    make_output_folder(dir, args.out);

    RenderOptions opt;
    opt.spp = args.spp;
    opt.seed = args.seed;
    opt.threads = cli::use_threads(args.threads);
    const Bounds frame{0, 0, cam.width, cam.height};
    const auto channels = deep_render_channels(scene);

    for (const Rig& rig : rigs.rigs) {
        const int files = args.multiview ? 1 : 2;
        for (int f = 0; f < files; ++f) {
            auto t0 = std::chrono::steady_clock::now();
            Eye eye = eye_at(f);
            std::filesystem::path path =
                dir /
                (args.multiview ? rig.name + ".exr" : rig.name + "." + to_string(eye) + ".exr");
            ExrAttributes attr =
                attributes(scene_label, cam, rig, args, args.multiview ? nullptr : to_string(eye));
            std::unique_ptr<DeepExrWriter> writer;
            if (args.multiview)
                writer = std::make_unique<DeepExrWriter>(
                    path.string(), frame, std::vector<ExrView>{{"left", frame}, {"right", frame}},
                    channels, attr, true);
            else
                writer = std::make_unique<DeepExrWriter>(path.string(), frame, frame, channels,
                                                         attr, true);
            uint64_t samples = 0;
            for (int y = 0; y < cam.height; y += kBlockRows) {
                Bounds block{0, y, cam.width, std::min(cam.height, y + kBlockRows)};
                if (args.multiview) {
                    for (int e = 0; e < 2; ++e) {
                        DeepRows rows = render_deep(scene, cam, rig, eye_at(e), block, opt);
                        samples += rows.total_samples();
                        writer->write_rows(rows, size_t(e));
                    }
                } else {
                    DeepRows rows = render_deep(scene, cam, rig, eye, block, opt);
                    samples += rows.total_samples();
                    writer->write_rows(rows);
                }
            }
            writer->finish();
            double secs =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            std::fprintf(stderr, "multirig: wrote %s (%dx%d, %llu samples, %.1f s)\n",
                         path.string().c_str(), cam.width, cam.height, (unsigned long long)samples,
                         secs);
        }
    }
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
    cmd->add_option("-o,--output", args->out, "Output folder (created if missing)")->required();
    cmd->add_option("--size", args->size,
                    "Image size WxH; the camera is scaled to keep the framing");
    cmd->add_option("--spp", args->spp, "Jittered rays per pixel (default 8)")
        ->check(CLI::Range(1, 1024));
    cmd->add_option("--seed", args->seed, "Jitter seed (same seed, same files)");
    cmd->add_flag("--multiview", args->multiview,
                  "One multi-part file per rig, DIR/<rig>.exr, with views left and right");
    cmd->add_option("--threads", args->threads, "Threads (0: the CPUs this process may use: affinity mask, cgroup quota)")
        ->check(CLI::Range(0, 1024));
    cmd->add_option("--curved", args->curved,
                    "Instead of deep renders: the shot's curved-ray ground truth, "
                    "DIR/truth.left.exr and DIR/truth.right.exr (flat R G B A Z)");
    cmd->callback([args]() { run(*args); });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(render, setup);
