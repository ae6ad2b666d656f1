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
#include <vector>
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
    /// Blend hits taken through tap slot 0 and 1 (design.md 3.6; slot 1 only with linear taps).
    uint64_t hits_slot[2] = {0, 0};
    /// Blend hits whose weight was renormalized because a view carrying weight did not know the
    /// depth (visibility, or a column outside the frame), of those weighed: a ray's hits behind
    /// the depth where it became opaque are not weighed.
    uint64_t hits_reweighted = 0;
    /// Rays leaving a blend (at zb) not opaque, at a depth no view of theirs knew: what lies
    /// there no rig saw (the holes left, design.md 3.6). Counted for blends with visibility.
    uint64_t rays_unknown_at_blend_end = 0;
    /// [m]: rays that end empty (A < kLostAlpha at the end of rig m+1's straight segment) behind
    /// blend m where rig m+1's pixel holds an opaque sample (A >= kLostAlpha) in front of its near
    /// plane za_m: that rig's render is not clipped (design.md 2), its near objects hid what the
    /// curved rays see behind the blend. One entry per blend once composited; 0 on clipped renders.
    std::vector<uint64_t> rays_lost_behind_blend;
    static constexpr float kLostAlpha = 0.999f;
    EngineStats engine;                     ///< summed over blends, rows and eyes (with
                                            ///< the quadtree engine's figures)
    double engine_seconds = 0;              ///< finding hits (Engine::slice_rays)
    double composite_seconds = 0;           ///< weights, mixing, over, output

    void add(const CompositeStats& o);
    /// {"rays", "rays_opaque_before_blend", "fraction_opaque_before_blend", "rays_blend_empty",
    ///  "fraction_blend_empty_of_rest", "early_exits", "samples_composited",
    ///  "blend_hits": {"slot0", "slot1", "reweighted", "rays_unknown_at_blend_end"},
    ///  "rays_lost_behind_blend": [per blend],
    ///  "engine": {"rays", "intersection_tests", "tests_per_ray_mean", "tests_per_ray_max",
    ///             "deep_pixels_crossed", "pixels_per_ray_mean", "pixels_per_ray_max",
    ///             "samples_tested", "hits", "volume_hits"},
    ///  "seconds": {"engine", "composite", "quadtree_build"},
    ///  "quadtree": {"trees", "leaves", "empty_leaves", "depth_histogram"}}
    nlohmann::json to_json() const;
};

}  // namespace multirig
