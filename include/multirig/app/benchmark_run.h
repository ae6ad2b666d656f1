// The benchmark (design.md 8; `multirig bench`): engines against each other and against
// OpenEXR's CompositeDeepScanLine and oiiotool on the same four deep inputs of a render folder
// (DIR/fg.left.exr, fg.right.exr, bg.left.exr, bg.right.exr, as `multirig render` writes them).
//
// Every measured configuration runs in a child process (the same executable, `multirig bench
// --child JSON`), so that peak resident memory (getrusage ru_maxrss) is that configuration's own.
// A child prints one JSON object on its last stdout line:
//   {"config": {...}, "seconds": wall time of the measured part, "peak_rss_bytes": ...,
//    and per kind: "read_seconds", "stats" (CompositeStats::to_json), ...}
// Kinds:
//   "engine"    read the four inputs whole, then composite every row (Compositor::composite_rows,
//               16-row blocks); "seconds" = the composite only (engines' differences show here);
//   "frame"     the whole composite read-to-write (run_frame on a shot of the folder, flat
//               left/right EXRs written to the scratch folder);
//   "openexr"   Imf::CompositeDeepScanLine flattening each of the four inputs (RGBA float),
//               in-process, like multirig's own reading;
//   "openexr-eye" CompositeDeepScanLine with both rigs' files of one eye as two sources (a
//               straight-ray deep merge + flatten of the two rigs), for both eyes;
//   "oiiotool"  `oiiotool IN --flatten -o OUT.exr` as four whole processes (std::system, timed
//               with std::chrono around each).
// Blend variants (BenchPlan::blend_variants) repeat the engine and frame kinds with other blend
// options; their labels carry the variant ("engine:auto[nearest/false]"). The engine kind's
// "ns per blend hit" splits its time into the engine's and the compositing's, per hit returned
// (the scene decides the share of volume pieces among them: castle has none, fog and smoke most).
// Thread counts: the child (the CLI's `bench --child`) resolves its count once, sizes OpenEXR's
// pool to it and passes it to the compositor; oiiotool gets --threads.
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "multirig/blend/blend_settings.h"
#include "multirig/engines/engine.h"

namespace multirig {

struct BenchConfig {
    std::string kind;     ///< engine, frame, openexr, openexr-eye, oiiotool
    std::string dir;      ///< render folder with the four inputs
    std::string scratch;  ///< folder for outputs (frame, oiiotool)
    EngineKind engine = EngineKind::Auto;
    int threads = 0;
    int quadtree_depth = 7;
    /// The blend's options (engine and frame kinds): "" for the shot file's defaults, else
    /// "RESAMPLE/VISIBILITY" (e.g. "nearest/false"; design.md 3.6).
    std::string blend;
    nlohmann::json to_json() const;
    static BenchConfig from_json(const nlohmann::json& j);
};

/// OpenEXR's Imf::CompositeDeepScanLine flattening `sources` (deep scanline files with one data
/// window) into R, G, B, A float planes: the straight-ray floor both benchmarks compare against.
/// Returns the centre pixel's A so that the work cannot be optimised away.
double composite_deep_scanline(const std::vector<std::string>& sources);

/// A BenchConfig::blend spelling ("linear|nearest/true|false"), parsed; throws Error(where, ...).
struct BlendVariant {
    Resample resample = Resample::Linear;
    bool visibility = true;
};
BlendVariant parse_blend_variant(const std::string& text, const std::string& where);

/// Measures `config` in this process (the child's work). Throws Error on bad input.
nlohmann::json run_bench_config(const BenchConfig& config);

struct BenchPlan {
    std::vector<std::string> dirs;       ///< render folders (e.g. castle, fog)
    std::vector<EngineKind> engines;     ///< engines measured in the "engine" kind
    std::vector<EngineKind> frame_engines;  ///< engines measured in the "frame" kind
    /// reference and march (per-ray root finding: ~100x slower) run only at the last thread
    /// count unless this is set.
    bool slow_engines_every_thread_count = false;
    /// Also measure the quadtree at max depth 1 (one leaf: the same march with the shared
    /// crossings, no skipping), which isolates what the tree itself saves.
    bool quadtree_depth1 = true;
    std::vector<int> threads{1, 2};
    /// Blend options measured besides the defaults, for every engine and frame engine
    /// (BenchConfig::blend spellings; checked by parse_blend_variant).
    std::vector<std::string> blend_variants;
    int quadtree_depth = 7;
    bool oiiotool = true;
    std::string memory_small, memory_tall;  ///< optional: two folders, peak memory compared
    std::string scratch;
    std::string executable;              ///< this program (for the children)
};

/// Runs every configuration of the plan in its own child process, prints tables of seconds,
/// ratios, statistics and memory to `out`, and returns everything as JSON.
nlohmann::json run_benchmark(const BenchPlan& plan, std::ostream& out);

}  // namespace multirig
