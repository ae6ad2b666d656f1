// `multirig demo`: the project's result in one folder, made with the library only.
//
// Renders the built-in `castle` scene (design.md 6) from two rigs (the castle's, set for the tv
// limits: demo.cpp's kDemoRigs), composites it with the default bezier shape and `mix` alpha and
// a floating window (the main result, DIR/shot.json, within its stereo QC limits), and, for
// comparison, with `hard` (traditional multi-rigging), `linear`, the `paper` alpha mode, `before`
// (the main shot with resample nearest and visibility false: the paper's taking, design.md 3.6),
// `unclipped` and `nowindow` (the main shot without its window: QC's window violations); renders
// the curved-ray ground truth of the main shot (curved_truth.h) and measures every variant's error
// against it; writes previews, a crop beside the tree trunk showing the hole fix (before | after),
// statistics, the `analyze` report and a README.txt that says what each file shows.
//
// Layout of DIR (every shot uses paths relative to DIR, so `multirig composite DIR/shot.json`
// reruns the main composite from anywhere):
//   renders/<rig>.<eye>.exr        deep renders (4 files)
//   shot.json, left.exr, right.exr, preview.sbs.png, preview.anaglyph.png      bezier / mix
//   shot-<v>.json, <v>.left.exr, <v>.right.exr, <v>.sbs.png, <v>.anaglyph.png
//                                  v = hard, linear, paper, before, unclipped, nowindow
//   holes.crop.png                 left eye beside the trunk: before.left.exr | left.exr, 4x
//   truth.left.exr, truth.right.exr, truth.sbs.png, truth.anaglyph.png          ground truth
//   stats.json, analyze.svg, analyze.txt, README.txt, stamps.json
//
// Re-running: every stage (renders; truth; each variant's composite) records in DIR/stamps.json
// the parameters that determine its files (program version, scene and rigs text hashes, size, spp,
// seed, the shot's JSON text, the stamp of the renders it reads). A stage whose stamp is unchanged
// and whose files all exist is skipped, and its recorded results (statistics, timings) are reused;
// errors against the truth are always recomputed from the files (fast). Delete stamps.json (or a
// file) to force a stage. --threads does not change any file, so it is not part of a stamp.
// Everything is written under temporary names and renamed (OutputFile); stamps.json is written
// last, so an interrupted run re-does the unfinished stages.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "multirig/base/cancel.h"
#include "multirig/io/display_transform.h"
#include "multirig/pipeline/composite_stats.h"
#include "multirig/render/curved_truth.h"

namespace multirig {

struct DemoOptions {
    std::string dir = "multirig-demo";
    int width = 1024;   ///< the rigs' 2048x858 camera scaled to this size (same framing)
    int height = 429;
    int spp = 8;        ///< deep renders and truth
    uint64_t seed = 0;
    int threads = 0;    ///< 0: the process's CPU allowance (base/threads.h)
    /// The previews' and crops' display transform (io/display_transform.h); null: sRGB.
    std::shared_ptr<const DisplayTransform> display;
    /// One line per stage ("rendering renders/fg.left.exr", "skipped ..."); may be empty.
    std::function<void(const std::string&)> log;
    /// Checked between blocks of rows of every render and composite (base/cancel.h): once set,
    /// run_demo throws Cancelled, the unfinished file's temporary removed. Null: never.
    const CancelFlag* cancel = nullptr;
};

struct DemoVariant {
    /// "bezier" (main), "hard", "linear", "paper", "before", "unclipped", "nowindow"
    std::string name;
    std::string shot;        ///< shot file name in DIR
    std::string shape, alpha;
    bool reused = false;     ///< skipped: stamp unchanged
    double seconds = 0;      ///< composite wall time (of the run that made the files)
    nlohmann::json stats;    ///< CompositeStats::to_json of that run
    nlohmann::json qc;       ///< FrameQc::to_json of that run (the shot's limits: tv)
    std::vector<std::string> warnings;  ///< the composite's (of the run that made the files)
    ImageError error[2];     ///< against the truth, [eye_index]
};

struct DemoResult {
    std::vector<DemoVariant> variants;
    bool renders_reused = false, truth_reused = false;
    double render_seconds = 0, truth_seconds = 0;  ///< of the runs that made the files
    double seconds = 0;                            ///< this run, wall time
    std::vector<std::string> files;                ///< every file README.txt lists (relative)
};

/// Runs the demo (see above). Throws Error on failure (a file that cannot be written...).
DemoResult run_demo(const DemoOptions& options);

}  // namespace multirig
