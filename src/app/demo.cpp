#include "multirig/app/demo.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "multirig/app/analysis_report.h"
#include "multirig/base/error.h"
#include "multirig/io/exr_writer.h"
#include "multirig/io/flat_exr_reader.h"
#include "multirig/io/output_file.h"
#include "multirig/io/png_writer.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/shot.h"
#include "multirig/pipeline/stereo_preview.h"
#include "multirig/render/builtin_scenes.h"
#include "multirig/render/deep_renderer.h"
#include "multirig/render/render_job.h"
#include "multirig/stereo/rig_config.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kScene = "castle";
constexpr const char* kHolesCrop = "holes.crop.png";
constexpr int kHolesCropScale = 4;

// The demo's rigs: the castle's (fg b 0.2 zc 10, bg b 1.0 zc 30: docs/scenes.md), set so that the
// main shot is within the tv limits it is judged by (docs/qc.md: -1 % .. +2 % of the width). bg
// keeps its interaxial (its cameras, and with them the holes the demo shows, stay where they
// were) and converges at 45, not 30: infinity (the sky) comes to +1.95 % of the width, not
// +2.93 %. Then bg's parallax at zb is 2.2 % lower (5 px at 1024 wide), and fg's at za must be
// well below it for the blend's curve to rise (`multirig analyze`: monotone): fg's interaxial
// halved to 0.1, converging at 18, puts it at 0.5 px and the nearest ground (z 6.3, the bottom
// edge) at -0.91 %, not -1.03 %. A smaller change of either rig alone gives a depth reversal.
struct DemoRig {
    const char* name;
    double interaxial, convergence;
};
constexpr DemoRig kDemoRigs[] = {{"fg", 0.1, 18.0}, {"bg", 1.0, 45.0}};

RigSet demo_rigs(int width, int height) {
    RigSet rs = scale_rig_set(builtin_clipped_rigs(kScene), width, height);
    if (rs.rigs.size() != std::size(kDemoRigs)) throw Error(kScene, "expected two rigs");
    for (size_t k = 0; k < rs.rigs.size(); ++k) {
        Rig& r = rs.rigs[k];
        if (r.name != kDemoRigs[k].name) throw Error(kScene, "expected rig " + r.name);
        r.interaxial = kDemoRigs[k].interaxial;
        r.hit_px = r.hit_for_convergence(rs.camera, kDemoRigs[k].convergence);
    }
    return rs;
}

json demo_rigs_json() {
    json j = json::array();
    for (const DemoRig& r : kDemoRigs)
        j.push_back({{"name", r.name}, {"interaxial", r.interaxial}, {"convergence", r.convergence}});
    return j;
}

std::string hash_text(std::string_view s) {
    uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a: stable across runs and builds
    for (unsigned char c : s) {
        h ^= c;
        h *= 0x100000001b3ull;
    }
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", (unsigned long long)h);
    return buf;
}

double since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool all_exist(const fs::path& dir, const std::vector<std::string>& files) {
    for (const auto& f : files)
        if (!fs::exists(dir / f)) return false;
    return true;
}

json load_stamps(const fs::path& path) {
    if (!fs::exists(path)) return json::object();
    try {
        const json j = load_json_file(path.string());  // never a FIFO: regular_file.h
        return j.is_object() ? j : json::object();
    } catch (const std::exception&) {
        return json::object();  // a damaged stamp file only means: redo everything
    }
}

bool stage_current(const json& stamps, const std::string& stage, const json& stamp,
                   const fs::path& dir, const std::vector<std::string>& files) {
    return stamps.contains(stage) && stamps[stage].value("stamp", json()) == stamp &&
           all_exist(dir, files);
}

struct VariantDef {
    const char* name;
    const char* shot;
    RayShape shape;
    AlphaMode alpha;
    const char* prefix;  // output name prefix ("" for the main shot)
    const char* what;
    // design.md 3.6; written into the shot file only when not the defaults (so the other shots'
    // texts, and with them their stamps, stay as they were).
    Resample resample = Resample::Linear;
    bool visibility = true;
    // Composited from the renders clipped by the shot's blends (design.md 2), or from the
    // whole-scene renders (renders-unclipped/: the renders of earlier versions).
    bool clipped = true;
    // output.floating_window "auto" (docs/qc.md): the main shot's alone. The other variants
    // compare blends against the truth, which has no masks.
    bool floating_window = false;
};

const VariantDef kVariants[] = {
    {"bezier", "shot.json", RayShape::Bezier, AlphaMode::Mix, "",
     "the main result: bezier rays (C1 at the blend ends), mix alpha (the ground stays opaque), "
     "a floating window (\"auto\") where the ground in front of the screen meets the side edges",
     Resample::Linear, true, true, true},
    {"hard", "shot-hard.json", RayShape::Hard, AlphaMode::Mix, "hard.",
     "traditional multi-rigging: cut at mid-blend (z 40); the ground breaks there"},
    {"linear", "shot-linear.json", RayShape::Linear, AlphaMode::Mix, "linear.",
     "linear rays: monotone parallax, but kinks (seams) at the blend ends"},
    // The paper's method whole (its alpha and its whole-column taking): with the defaults'
    // visibility the dip mostly goes, with linear taps paper overs up to four samples.
    {"paper", "shot-paper.json", RayShape::Bezier, AlphaMode::Paper, "paper.",
     "the paper's method (alpha a' = w a, resample nearest, visibility false): the ground thins "
     "to 75% coverage at mid-blend",
     Resample::Nearest, false},
    {"before", "shot-before.json", RayShape::Bezier, AlphaMode::Mix, "before.",
     "the main shot with the paper's taking (resample nearest, visibility false) on unclipped "
     "renders: black slivers (holes) beside the trunk, the rock and the post, and black patches "
     "behind the blend",
     Resample::Nearest, false, false},
    {"unclipped", "shot-unclipped.json", RayShape::Bezier, AlphaMode::Mix, "unclipped.",
     "the main shot on renders without clipping planes (renders-unclipped/): the slivers are "
     "gone, the black patches behind the blend beside the trunk and the rock stay (bg's camera "
     "saw the tree, not what lies behind it); the composite warns of it",
     Resample::Linear, true, false},
    {"nowindow", "shot-nowindow.json", RayShape::Bezier, AlphaMode::Mix, "nowindow.",
     "the main shot without its floating window: the stereo QC finds the window violations "
     "that the main shot's masks fix (README.txt above)"},
};
// The variant without the main shot's floating window (its QC verdict is in README.txt).
constexpr size_t kNoWindowVariant = 6;
// The holes crop's panels, left to right: the paper's taking, the defaults on unclipped renders,
// the defaults on clipped renders (the main shot).
constexpr size_t kCropVariants[] = {4, 5, 0};
constexpr const char* kUnclippedRenders = "renders-unclipped";

std::string out_name(const VariantDef& v, const char* what) {
    // Main shot: left.exr, right.exr, preview.*; others: <v>.left.exr, <v>.sbs.png, ...
    std::string p = v.prefix;
    std::string w = what;
    if (p.empty() && (w == "sbs.png" || w == "anaglyph.png")) return "preview." + w;
    return p + w;
}

json camera_json(const Camera& c) {
    return {{"width", c.width},
            {"height", c.height},
            {"focal_px", c.focal_px},
            {"cx", c.cx},
            {"cy", c.cy}};
}

json shot_json(const RigSet& rs, const VariantDef& v) {
    json j;
    j["camera"] = camera_json(rs.camera);
    j["rigs"] = json::array();
    const std::string renders = v.clipped ? "renders/" : std::string(kUnclippedRenders) + "/";
    for (const Rig& r : rs.rigs)
        j["rigs"].push_back({{"name", r.name},
                             {"interaxial", r.interaxial},
                             {"hit_px", r.hit_px},
                             {"left", renders + r.name + ".left.exr"},
                             {"right", renders + r.name + ".right.exr"}});
    json blend = {{"start", kBuiltinBlendZa},
                  {"end", kBuiltinBlendZb},
                  {"shape", to_string(v.shape)},
                  {"alpha", to_string(v.alpha)}};
    const BlendSettings defaults;
    if (v.resample != defaults.resample) blend["resample"] = to_string(v.resample);
    if (v.visibility != defaults.visibility) blend["visibility"] = v.visibility;
    j["blends"] = json::array({blend});
    std::string preview = out_name(v, "sbs.png");
    preview.resize(preview.size() - std::string(".sbs.png").size());
    j["output"] = {{"left", out_name(v, "left.exr")},
                   {"right", out_name(v, "right.exr")},
                   {"preview", preview}};
    if (v.floating_window) j["output"]["floating_window"] = "auto";
    return j;
}

// The deep renders in DIR/renders (clipped) or DIR/renders-unclipped.
std::vector<std::string> render_files(const RigSet& rs, bool clipped = true) {
    std::vector<std::string> f;
    for (const std::string& name : deep_render_file_names(rs, false))
        f.push_back((clipped ? std::string("renders/") : std::string(kUnclippedRenders) + "/") +
                    name);
    return f;
}

// A shot's stereo QC verdict under its limits (tv), from its FrameQc::to_json.
std::string qc_verdict_text(const std::string& shot, const json& qc) {
    if (!qc.is_object())
        return "Stereo QC: not measured (the composite was reused from a run before it)\n";
    const FrameQc q = frame_qc_from_json(qc, shot + " qc");
    char budget[200];
    std::snprintf(budget, sizeof budget,
                  "parallax %+.2f %% .. %+.2f %% of the width (0.1 / 99.9 percentiles %+.2f %% .. "
                  "%+.2f %%), %.2f %% of the pixels outside the limits",
                  q.pct.min, q.pct.max, q.pct.p001, q.pct.p999, 100.0 * q.outside_share());
    std::string edges;
    for (const WindowViolation& v : q.window_violations)
        edges += (edges.empty() ? "" : ", ") + v.edge +
                 (v.window_px > 0
                      ? " (a floating window of " + std::to_string(v.window_px) + " px fixes it)"
                      : std::string(" (low severity)"));
    std::ostringstream r;
    r << "Stereo QC of " << shot << " (docs/qc.md, `multirig qc " << shot << "`) under "
      << q.limits.to_string() << ": "
      << (q.within_limits() ? "WITHIN the limits" : "OUTSIDE the limits") << ";"
      << "\n"
      << budget << "; window violations " << (edges.empty() ? "none" : edges) << "."
      << "\n";
    return r.str();
}

std::string readme_text(const DemoOptions& o, const RigSet& rs,
                        const std::vector<DemoVariant>& variants) {
    std::ostringstream r;
    const Rig &fg = rs.rigs[0], &bg = rs.rigs[1];
    r << "multirig demo: the built-in 'castle' scene (design.md 6) at " << o.width << "x"
      << o.height << ", " << o.spp << " rays per pixel, rendered by two stereo rigs and\n"
      << "composited into one stereo pair with curved rays over the blend interval z in ["
      << kBuiltinBlendZa << ", " << kBuiltinBlendZb << ").\n"
      << "Rigs (near to far): " << fg.name << " (interaxial " << fg.interaxial << ", convergence "
      << fg.convergence(rs.camera) << ") for the sack and the tree, " << bg.name << " (interaxial "
      << bg.interaxial << ", convergence " << bg.convergence(rs.camera)
      << ") for the house and the castle\n"
      << "(not the castle's fg 0.2 / 10 and bg 1.0 / 30: bg converging at 45 keeps the sky within "
         "tv's +2 % of the width,\nfg's interaxial 0.1 and convergence 18 keep the nearest ground "
         "within its -1 % and the blend's curve monotone).\n"
      << qc_verdict_text(kVariants[0].shot, variants.front().qc)
      << "The main shot masks the side edges with \"floating_window\": \"auto\" (docs/qc.md): "
         "without the masks (" << kVariants[kNoWindowVariant].shot << ", the same shot\n"
         "without them) the ground in front of the screen is cut by both side edges:\n"
      << qc_verdict_text(kVariants[kNoWindowVariant].shot, variants[kNoWindowVariant].qc)
      << "Rerun the main composite with:  multirig composite shot.json   (paths are relative)\n"
      << "Rerunning `multirig demo` with the same options skips every stage whose files exist\n"
      << "and whose parameters (stamps.json) are unchanged.\n\n"
      << "Files:\n";
    auto line = [&](const std::string& f, const std::string& what) {
        r << "  " << f << ": " << what << "\n";
    };
    for (const auto& f : render_files(rs))
        line(f, "deep render (R G B A Z) of one camera of one rig, inside the rig's clipping "
                "planes (fg [0, " + format_number(kBuiltinBlendZb) + "), bg [" +
                format_number(kBuiltinBlendZa) + ", inf): design.md 2): the compositor's input");
    for (const auto& f : render_files(rs, false))
        line(f, "the same render without clipping planes (the whole scene): the input of the "
                "before and unclipped shots");
    for (const auto& v : kVariants) {
        line(v.shot, std::string("shot file (docs/shot-file.md) of ") + v.what);
        line(out_name(v, "left.exr"), std::string("left eye, flat EXR (R G B A Z), ") + v.name);
        line(out_name(v, "right.exr"), std::string("right eye, flat EXR, ") + v.name);
        line(out_name(v, "sbs.png"), std::string("side-by-side preview (left | right), ") + v.name);
        line(out_name(v, "anaglyph.png"),
             std::string("red/cyan anaglyph preview (red = left eye), ") + v.name);
    }
    line(kHolesCrop,
         "the hole fixes, left eye, beside the tree trunk, scaled up " +
             std::to_string(kHolesCropScale) +
             "x, three panels between white bars: the paper's taking on unclipped renders "
             "(before.left.exr: black slivers of ground beside the trunk, inside the blend, and "
             "a black patch above them, behind it), the defaults on unclipped renders "
             "(unclipped.left.exr, design.md 3.6: the slivers are gone, the patch behind the "
             "blend stays: the trunk hid it from bg's camera), the defaults on clipped renders "
             "(left.exr, design.md 2: bg clipped at z " + format_number(kBuiltinBlendZa) +
             " never saw the tree, so the ground behind it is there)");
    line("truth.left.exr",
         "ground truth, left eye: the main shot's curved rays cast against the analytic scene "
         "(what a perfect compositor would give; no weights)");
    line("truth.right.exr", "ground truth, right eye");
    line("truth.sbs.png", "side-by-side preview of the ground truth");
    line("truth.anaglyph.png", "anaglyph preview of the ground truth");
    line("stats.json",
         "per variant: mean absolute RGBA error per eye against the ground truth of the main "
         "(bezier) shot, the seamless image every variant aims at; composite "
         "statistics (paper section 5 figures) and times");
    line("analyze.svg",
         "`multirig analyze shot.json --svg`: parallax p_c(z) of the composite beside the rigs' "
         "and a top view of cast rays");
    line("analyze.txt", "the same analysis as a table");
    line("stamps.json", "parameters of each stage's files (what makes a rerun skip a stage)");
    line("README.txt", "this file");
    return r.str();
}

// What the stages share.
struct DemoRun {
    const DemoOptions& o;
    fs::path dir;
    Scene scene;
    RigSet rs;
    json stamps;        // DIR/stamps.json: what each stage's files were made from
    json render_stamp;  // the renders' parameters (the later stages depend on them)
    json unclipped_stamp;  // those of renders-unclipped/
    json holes_crop;    // what write_holes_crop made (for stats.json)
    DemoResult result;
};

// The previews' display transform: the run's, or multirig's sRGB.
DisplayTransform display(const DemoRun& run) {
    return run.o.display ? *run.o.display : DisplayTransform();
}

// The parameters that determine the deep renders.
json render_stamp_of(const DemoOptions& o) {
    const BuiltinScene* builtin = find_builtin_scene(kScene);
    return {{"version", MULTIRIG_VERSION},
            {"scene", kScene},
            {"scene_hash", hash_text(builtin->scene_json)},
            {"rigs_hash", hash_text(builtin->rigs_json)},
            {"demo_rigs", demo_rigs_json()},
            {"width", o.width},
            {"height", o.height},
            {"spp", o.spp},
            {"seed", o.seed}};
}

// 1. Deep renders (render_job.h), DIR/renders/<rig>.<eye>.exr inside the rigs' clipping planes,
// and DIR/renders-unclipped/<rig>.<eye>.exr of the whole scene.
void stage_render_set(DemoRun& run, bool clipped) {
    const DemoOptions& o = run.o;
    const std::string stage = clipped ? "renders" : kUnclippedRenders;
    const json& stamp = clipped ? run.render_stamp : run.unclipped_stamp;
    RigSet rigs = run.rs;
    if (!clipped) rigs.clips.clear();
    if (stage_current(run.stamps, stage, stamp, run.dir, render_files(rigs, clipped))) {
        run.result.render_seconds += run.stamps[stage].value("seconds", 0.0);
        if (o.log) o.log(stage + ": unchanged, skipped");
        return;
    }
    run.result.renders_reused = false;
    run.stamps.erase(stage);
    const auto t0 = std::chrono::steady_clock::now();
    DeepRenderFilesOptions ro;
    ro.scene_label = kScene;
    ro.render.spp = o.spp;
    ro.render.seed = o.seed;
    ro.render.threads = o.threads;
    ro.convergence_attribute = false;
    ro.cancel = o.cancel;
    if (o.log)
        ro.progress.started = [&](const std::string& f) { o.log("rendering " + stage + "/" + f); };
    render_deep_files(run.scene, rigs, run.dir / stage, ro);
    const double seconds = since(t0);
    run.result.render_seconds += seconds;
    run.stamps[stage] = {{"stamp", stamp}, {"seconds", seconds}};
}

void stage_renders(DemoRun& run) {
    run.result.renders_reused = true;
    run.result.render_seconds = 0;
    stage_render_set(run, true);
    stage_render_set(run, false);
}

// 2. The composite of one variant: its shot file, then run_frame on it.
DemoVariant stage_variant(DemoRun& run, const VariantDef& v) {
    DemoVariant dv;
    dv.name = v.name;
    dv.shot = v.shot;
    dv.shape = to_string(v.shape);
    dv.alpha = to_string(v.alpha);
    const std::string text = shot_json(run.rs, v).dump(2) + "\n";
    const fs::path shot_path = run.dir / v.shot;
    json stamp = {{"shot", text},
                  {"renders", v.clipped ? run.render_stamp : run.unclipped_stamp}};
    if (!display(run).builtin()) stamp["display"] = display(run).description();
    const std::vector<std::string> outs = {v.shot, out_name(v, "left.exr"),
                                           out_name(v, "right.exr"), out_name(v, "sbs.png"),
                                           out_name(v, "anaglyph.png")};
    if (stage_current(run.stamps, v.name, stamp, run.dir, outs)) {
        dv.reused = true;
        dv.seconds = run.stamps[v.name].value("seconds", 0.0);
        dv.stats = run.stamps[v.name].value("stats", json::object());
        dv.qc = run.stamps[v.name].value("qc", json());
        dv.warnings = run.stamps[v.name].value("warnings", std::vector<std::string>{});
        if (run.o.log) run.o.log(std::string(v.shot) + ": unchanged, skipped");
        return dv;
    }
    run.stamps.erase(v.name);
    write_text_file(shot_path, text);
    if (run.o.log) run.o.log(std::string("compositing ") + v.shot);
    Shot shot = load_shot(shot_path.string());
    FrameJobOptions fo;
    fo.threads = run.o.threads;
    fo.display = std::make_shared<const DisplayTransform>(display(run));
    fo.cancel = run.o.cancel;
    FrameResult fr = run_frame(shot, 0, fo);
    dv.seconds = fr.seconds;
    dv.stats = fr.stats.to_json();
    if (fr.qc) dv.qc = fr.qc->to_json();
    dv.warnings = fr.warnings;
    if (run.o.log)
        for (const auto& w : fr.warnings) run.o.log(std::string(v.shot) + ": " + w);
    run.stamps[v.name] = {{"stamp", stamp},
                          {"seconds", dv.seconds},
                          {"stats", dv.stats},
                          {"qc", dv.qc},
                          {"warnings", dv.warnings}};
    return dv;
}

// 3. Ground truth of the main shot (render_job.h) and its previews.
void stage_truth(DemoRun& run) {
    const DemoOptions& o = run.o;
    TruthFilesOptions to;
    to.render.spp = o.spp;
    to.render.seed = o.seed;
    to.render.threads = o.threads;
    to.cancel = o.cancel;
    const BlendSettings main_blend = load_shot((run.dir / kVariants[0].shot).string()).blends.at(0);
    json truth_stamp = {{"renders", run.render_stamp},
                        {"blend", main_blend.to_string()},
                        {"points_per_blend", to.render.points_per_blend}};
    if (!display(run).builtin()) truth_stamp["display"] = display(run).description();
    const std::vector<std::string> truth_files = {"truth.left.exr", "truth.right.exr",
                                                  "truth.sbs.png", "truth.anaglyph.png"};
    if (stage_current(run.stamps, "truth", truth_stamp, run.dir, truth_files)) {
        run.result.truth_reused = true;
        run.result.truth_seconds = run.stamps["truth"].value("seconds", 0.0);
        if (o.log) o.log("truth: unchanged, skipped");
        return;
    }
    run.stamps.erase("truth");
    const auto t0 = std::chrono::steady_clock::now();
    to.attributes.strings["multirig:scene"] = kScene;
    to.attributes.strings["multirig:truth"] = "curved rays of shot.json cast against the scene";
    to.attributes.strings["multirig:blend0"] = main_blend.to_string();
    if (o.log) to.progress.started = [&](const std::string& f) { o.log("rendering " + f); };
    const TruthFiles eyes =
        render_truth_files(run.scene, run.rs.camera, run.rs.rigs, {main_blend}, run.dir, to);
    write_stereo_previews((run.dir / "truth").string(), eyes.eyes[0], eyes.eyes[1], display(run));
    run.result.truth_seconds = since(t0);
    run.stamps["truth"] = {{"stamp", truth_stamp}, {"seconds", run.result.truth_seconds}};
}

// `truth` (eye e) with the masks of a variant's floating window (docs/qc.md: colour 0, A 1), so
// that a masked variant is compared where it shows the scene and its masks count as no error.
FlatImage masked_truth(FlatImage truth, int e, const json& qc) {
    if (!qc.is_object()) return truth;
    const FloatingWidths w = frame_qc_from_json(qc, "qc").window;
    const Bounds& d = truth.data_window;
    const int W = d.width();
    const int lo = e == 0 ? 0 : W - std::clamp(w.right_px, 0, W);
    const int hi = e == 0 ? std::clamp(w.left_px, 0, W) : W;
    for (size_t c = 0; c < truth.channels.size(); ++c) {
        const std::string& name = truth.channels[c].spec.name;
        if (name != "R" && name != "G" && name != "B" && name != "A") continue;
        for (int y = d.y0; y < d.y1; ++y)
            for (int i = d.x0 + lo; i < d.x0 + hi; ++i)
                truth.at(int(c), i, y) = name == "A" ? 1.0f : 0.0f;
    }
    return truth;
}

// 4. Errors against the truth (from the files: what a user would compare).
void measure_errors(DemoRun& run) {
    const FlatImage truth[2] = {read_flat_exr((run.dir / "truth.left.exr").string()),
                                read_flat_exr((run.dir / "truth.right.exr").string())};
    for (size_t k = 0; k < run.result.variants.size(); ++k)
        for (int e = 0; e < 2; ++e) {
            const char* which = e == 0 ? "left.exr" : "right.exr";
            const FlatImage image = read_flat_exr((run.dir / out_name(kVariants[k], which)).string());
            DemoVariant& v = run.result.variants[k];
            v.error[e] = kVariants[k].floating_window
                             ? compare_rgba(masked_truth(truth[e], e, v.qc), image)
                             : compare_rgba(truth[e], image);
        }
}

// The holes crop's window in the left eye: beside the tree trunk (centred on its projection, a
// tenth of the frame wide), over the rows whose ground lies in the blend (where the curved rays
// pass beside the trunk and read columns of a rig whose straight ray ended on it), plus a margin.
Bounds holes_crop_window(const Scene& scene, const RigSet& rs) {
    const Camera& cam = rs.camera;
    const auto trunk = std::find_if(scene.objects.begin(), scene.objects.end(),
                                    [](const SceneObject& o) { return o.name == "trunk"; });
    if (trunk == scene.objects.end()) throw Error(kScene, "has no object named trunk");
    const double x = rs.rigs[0].project(cam, Eye::Left, 0.5 * (trunk->min.x + trunk->max.x),
                                        0.5 * (trunk->min.z + trunk->max.z));
    const double ground = trunk->min.y;  // the trunk stands on the ground
    auto row_of = [&](double z) { return cam.cy - cam.focal_px * ground / z; };
    const int half = std::max(4, cam.width / 20), margin = std::max(1, cam.width / 256);
    const Bounds w{int(std::floor(x)) - half, int(std::floor(row_of(kBuiltinBlendZb))) - margin,
                   int(std::floor(x)) + half, int(std::ceil(row_of(kBuiltinBlendZa))) + margin};
    return w.intersect({0, 0, cam.width, cam.height});
}

// 5. DIR/holes.crop.png: the window of each kCropVariants' left.exr side by side, each pixel
// repeated kHolesCropScale times in x and y (nearest neighbour, so that one-pixel slivers stay
// visible), with a white bar of kHolesCropScale columns between panels; colour over black, as the
// previews. Made from the files every run (cheap, like the errors).
json write_holes_crop(DemoRun& run) {
    const Bounds w = holes_crop_window(run.scene, run.rs);
    constexpr int n = int(std::size(kCropVariants));
    std::vector<FlatImage> panels;
    json names = json::array();
    for (size_t v : kCropVariants) {
        panels.push_back(read_flat_exr((run.dir / out_name(kVariants[v], "left.exr")).string()));
        names.push_back(kVariants[v].name);
    }
    const int s = kHolesCropScale, panel_w = w.width() * s, out_w = n * panel_w + (n - 1) * s;
    PngWriter png((run.dir / kHolesCrop).string(), out_w, w.height() * s, false, display(run));
    std::vector<float> rgb[3];
    for (auto& c : rgb) c.assign(size_t(out_w), 1.f);  // the bars stay white
    for (int y = w.y0; y < w.y1; ++y) {
        for (int h = 0; h < n; ++h)
            for (int c = 0; c < 3; ++c) {
                const FlatImage& panel = panels[size_t(h)];
                const int ch = panel.find(std::string(1, "RGB"[c]));
                float* out = rgb[c].data() + h * (panel_w + s);
                for (int x = w.x0; x < w.x1; ++x)
                    std::fill_n(out + (x - w.x0) * s, s, ch >= 0 ? panel.at(ch, x, y) : 0.f);
            }
        for (int r = 0; r < s; ++r)
            png.write_row(rgb[0].data(), rgb[1].data(), rgb[2].data(), nullptr);
    }
    png.finish();
    return {{"file", kHolesCrop},
            {"eye", "left"},
            {"x0", w.x0},
            {"y0", w.y0},
            {"x1", w.x1},
            {"y1", w.y1},
            {"scale", s},
            {"panels", names},
            {"before", names.front()},
            {"after", names.back()}};
}

// 6. Analysis of the main shot.
void write_analysis(const fs::path& dir) {
    Shot shot = load_shot((dir / kVariants[0].shot).string());
    std::vector<Rig> rigs;
    for (const auto& r : shot.rigs) rigs.push_back(r.rig);
    ShotAnalysis an = analyze_shot(*shot.camera, rigs, shot.blends);
    write_text_file(dir / "analyze.svg", analysis_svg(an));
    write_text_file(dir / "analyze.txt", analysis_text(an));
}

json variant_json(const DemoVariant& v) {
    json vj = {{"name", v.name},      {"shot", v.shot},     {"shape", v.shape},
               {"alpha", v.alpha},    {"reused", v.reused}, {"seconds", v.seconds},
               {"composite", v.stats}, {"warnings", v.warnings}};
    for (int e = 0; e < 2; ++e)
        vj["error_vs_truth"][to_string(eye_at(e))] = {
            {"mean_abs_rgba", v.error[e].mean_abs_rgba},
            {"mean_abs_alpha", v.error[e].mean_abs_alpha},
            {"max_abs_rgba", v.error[e].max_abs_rgba},
            {"fraction_pixels_over_0_1", v.error[e].fraction_over_0_1}};
    return vj;
}

// 7. DIR/stats.json.
json stats_json(const DemoRun& run) {
    const DemoOptions& o = run.o;
    const DemoResult& result = run.result;
    json stats;
    stats["scene"] = kScene;
    stats["width"] = o.width;
    stats["height"] = o.height;
    stats["spp"] = o.spp;
    stats["seed"] = o.seed;
    stats["camera"] = camera_json(run.rs.camera);
    stats["seconds"] = {{"renders", result.render_seconds},
                        {"truth", result.truth_seconds},
                        {"this_run", result.seconds}};
    stats["renders_reused"] = result.renders_reused;
    stats["truth_reused"] = result.truth_reused;
    stats["truth"] = "curved rays of shot.json (bezier) cast against the scene: truth.*.exr";
    stats["variants"] = json::array();
    for (const auto& v : result.variants) stats["variants"].push_back(variant_json(v));
    stats["holes_crop"] = run.holes_crop;
    return stats;
}

// The files README.txt lists: its lines "  <file>: <what>".
std::vector<std::string> listed_files(const std::string& readme) {
    std::vector<std::string> files;
    std::istringstream in(readme);
    for (std::string l; std::getline(in, l);)
        if (l.rfind("  ", 0) == 0 && l.find(": ") != std::string::npos)
            files.push_back(l.substr(2, l.find(": ") - 2));
    return files;
}

}  // namespace

DemoResult run_demo(const DemoOptions& o) {
    const auto t_start = std::chrono::steady_clock::now();
    if (o.width < 1 || o.height < 1) throw Error("--size", "must be at least 1x1");
    if (o.spp < 1) throw Error("--spp", "must be >= 1");
    DemoRun run{o, fs::path(o.dir), {}, {}, {}, {}, {}, {}, {}};
    make_output_folder(run.dir / "renders", o.dir);
    make_output_folder(run.dir / kUnclippedRenders, o.dir);
    run.scene = builtin_scene(kScene);
    run.rs = demo_rigs(o.width, o.height);
    const fs::path stamps_path = run.dir / "stamps.json";
    run.stamps = load_stamps(stamps_path);
    run.unclipped_stamp = render_stamp_of(o);
    run.render_stamp = run.unclipped_stamp;
    run.render_stamp["clip"] = {{"za", kBuiltinBlendZa}, {"zb", kBuiltinBlendZb}};

    stage_renders(run);
    for (const VariantDef& v : kVariants) run.result.variants.push_back(stage_variant(run, v));
    stage_truth(run);
    measure_errors(run);
    run.holes_crop = write_holes_crop(run);
    write_analysis(run.dir);

    // Statistics, README, stamps (last: an interrupted run redoes what is not stamped).
    run.result.seconds = since(t_start);
    const std::string readme = readme_text(o, run.rs, run.result.variants);
    write_text_file(run.dir / "stats.json", stats_json(run).dump(2) + "\n");
    write_text_file(run.dir / "README.txt", readme);
    write_text_file(stamps_path, run.stamps.dump(2) + "\n");
    run.result.files = listed_files(readme);
    return std::move(run.result);
}

}  // namespace multirig
