#include "multirig/app/move_demo.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "multirig/app/frames_analysis.h"
#include "multirig/app/qc_chart.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/camera_move.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/frame_rigs.h"
#include "multirig/pipeline/frame_sequence.h"
#include "multirig/pipeline/shot.h"
#include "multirig/pipeline/shot_qc.h"
#include "multirig/render/builtin_scenes.h"
#include "multirig/render/deep_renderer.h"

namespace multirig {
namespace fs = std::filesystem;

namespace {

void say(const MoveDemoOptions& o, const std::string& line) {
    if (o.log) o.log(line);
}

FrameJobOptions job_options(const MoveDemoOptions& o) {
    FrameJobOptions j;
    j.threads = o.threads;
    j.stamp = true;
    j.display = o.display;
    j.cancel = o.cancel;
    return j;
}

// The frames whose truth is measured: every truth_every-th of the run, and its last.
std::vector<int> truth_frames(const MoveDemoOptions& o) {
    std::vector<int> out;
    const size_t step = size_t(std::max(1, o.truth_every));
    for (size_t i = 0; i < o.frames.size(); i += step) out.push_back(o.frames[i]);
    if (out.back() != o.frames.back()) out.push_back(o.frames.back());
    return out;
}

// One frame against its truth: the composite without the window's masks, the moved scene's
// curved rays with the frame's rigs and blend.
MoveFrameError frame_error(const MoveDemoOptions& o, const CameraMove& move, const Scene& scene,
                           const Shot& unmasked, int frame) {
    MoveFrameError m;
    m.frame = frame;
    m.dolly = move.dolly.at(frame);
    const FrameImages comp = composite_frame(unmasked, frame, job_options(o));
    const FrameRigs& fr = comp.result.rigs;
    m.start = fr.blends.at(0).start;
    m.end = fr.blends.at(0).end;
    CurvedRenderOptions co;
    co.spp = o.spp;
    co.seed = o.seed;
    co.threads = o.threads;
    for (int e = 0; e < 2; ++e) {
        check_cancel(o.cancel);
        const FlatImage truth =
            render_curved(camera_move_scene(move, scene, frame), fr.camera, fr.rigs, fr.blends,
                          eye_at(e), {0, 0, fr.camera.width, fr.camera.height}, co);
        m.error[e] = compare_rgba(truth, comp.eyes[size_t(e)]);
    }
    return m;
}

std::string readme_text(const MoveDemoOptions& o, const MoveDemoResult& r) {
    std::ostringstream s;
    s << "The castle move (docs/scenes.md): the rig centre dollies 4 units toward the castle, the\n"
         "depth script (each rig's interaxial and convergence) and the blend keyed to follow it.\n"
         "Frames " << o.frames.front() << "-" << o.frames.back() << " at " << o.width << "x"
      << o.height << ", " << o.spp << " rays per pixel.\n\n"
      << "castle-move.shot.json     the keyed shot (docs/shot-file.md, \"Keys\")\n"
         "<rig>.<eye>.####.exr      the renders, each frame clipped by its blend, its pose in\n"
         "                          its headers\n"
         "out/move.*.####.*         each frame's composite and previews\n"
         "qc-depth.svg              the stereo QC depth chart over the frames: "
      << (r.within_limits ? "every frame within the tv limits" : "some frames outside the tv limits")
      << "\nframes.svg                the blend interval and the parallax at its ends over the frames\n"
         "truth.txt                 each frame's error against its curved-ray truth\n\n"
      << move_errors_text(r.errors);
    return s.str();
}

}  // namespace

std::string move_errors_text(const std::vector<MoveFrameError>& errors) {
    std::ostringstream s;
    s << "frame  dolly  blend               mean abs RGBA  left     right\n";
    char line[160];
    for (const MoveFrameError& m : errors) {
        std::snprintf(line, sizeof line, "%5d  %5.2f  [%7.3f, %7.3f)          %.5f  %.5f\n",
                      m.frame, m.dolly, m.start, m.end, m.error[0].mean_abs_rgba,
                      m.error[1].mean_abs_rgba);
        s << line;
    }
    return s.str();
}

MoveDemoResult run_move_demo(const MoveDemoOptions& o) {
    const auto t0 = std::chrono::steady_clock::now();
    const CameraMove& move = *find_camera_move("castle");
    const Scene scene = builtin_scene("castle");
    const Camera cam = scale_rig_set(builtin_rigs("castle"), o.width, o.height).camera;
    const fs::path dir = fs::path(o.dir) / "move";
    DeepRenderFilesOptions ro;
    ro.scene_label = "castle";
    ro.render = {.spp = o.spp, .seed = o.seed, .threads = o.threads};
    ro.cancel = o.cancel;
    say(o, "rendering the castle move, " + std::to_string(o.frames.size()) + " frames");
    MoveDemoResult r;
    r.shot = render_camera_move(move, scene, cam, o.frames, dir, ro);
    Shot shot = load_shot(r.shot);
    resolve_camera(shot, o.frames.front());
    FrameSequenceEvents events;
    events.done = [&](const FrameResult& f, size_t i, size_t n) {
        say(o, "frame " + std::to_string(f.frame) + " (" + std::to_string(i + 1) + "/" +
                   std::to_string(n) + ") composited");
    };
    composite_frames(shot, o.frames, job_options(o), true, events);
    const ShotQc qc = shot_qc(shot, o.frames, job_options(o));
    r.within_limits = qc.within_limits();
    std::vector<std::pair<int, FrameQc>> chart;
    for (const FrameQcEntry& f : qc.frames) chart.emplace_back(f.frame, f.qc);
    write_text_file(dir / "qc-depth.svg", qc_depth_chart_svg(chart, shot.qc));
    write_text_file(dir / "frames.svg", frames_analysis_svg(analyze_frames(shot, o.frames)));
    Shot unmasked = shot;
    unmasked.output.floating_window = {};
    for (int f : truth_frames(o)) {
        say(o, "frame " + std::to_string(f) + ": the curved-ray truth");
        r.errors.push_back(frame_error(o, move, scene, unmasked, f));
    }
    write_text_file(dir / "truth.txt", move_errors_text(r.errors));
    write_text_file(dir / "README.txt", readme_text(o, r));
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

}  // namespace multirig
