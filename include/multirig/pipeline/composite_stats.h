// Statistics of a composite (`--stats`), laid out so that the paper's Results section (section 5)
// can be checked side by side: rays, rays opaque before the first blend (paper: 30%), rays whose
// blends contributed nothing (paper: about half of the rest), explicit intersection tests and deep
// pixels crossed per ray (paper: 3 tests on average with quadtree depth 7, up to 20 pixels), early
// exits, time per stage, and quadtree figures (EngineStats::quadtree, filled by the quadtree
// engine).
//
// Counts are exact integers, so summing per-row statistics gives the same figures for any thread
// count; times are wall-clock seconds summed over rows (CPU-seconds of the stage, not elapsed).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>

#include "multirig/engines/engine_stats.h"

namespace multirig {

struct CompositeStats {
    int threads = 0;                        ///< threads the frame ran on (resolved --threads)
    uint64_t rays = 0;                      ///< output pixels x eyes composited
    uint64_t rays_opaque_before_blend = 0;  ///< A >= 1 - 1e-6 before za_1: no engine work
    uint64_t rays_blend_empty = 0;          ///< reached za_1 but every blend contributed alpha 0
    uint64_t early_exits = 0;               ///< rays that stopped at A >= 1 - 1e-6 (anywhere)
    uint64_t samples_composited = 0;        ///< samples (and equivalent samples) composited
    EngineStats engine;                     ///< summed over blends, rows and eyes (with
                                            ///< the quadtree engine's figures)
    double engine_seconds = 0;              ///< finding hits (engine.slice_hits)
    double composite_seconds = 0;           ///< weights, mixing, over, output

    void add(const CompositeStats& o);
    /// {"rays", "rays_opaque_before_blend", "fraction_opaque_before_blend", "rays_blend_empty",
    ///  "fraction_blend_empty_of_rest", "early_exits", "samples_composited",
    ///  "engine": {"rays", "intersection_tests", "tests_per_ray_mean", "tests_per_ray_max",
    ///             "deep_pixels_crossed", "pixels_per_ray_mean", "pixels_per_ray_max",
    ///             "samples_tested", "hits"},
    ///  "seconds": {"engine", "composite", "quadtree_build"},
    ///  "quadtree": {"trees", "leaves", "empty_leaves", "depth_histogram"}}
    nlohmann::json to_json() const;
};

}  // namespace multirig
