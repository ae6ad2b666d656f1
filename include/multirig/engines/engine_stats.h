// Work counted by the engines (design.md 4, "Statistics"): the figures the paper's Results section
// reports, so that they can be checked side by side.
//
// Every engine adds its counts to the EngineStats its caller passes to Engine::slice_hits (one per
// thread: the compositor keeps one per row), so no engine holds mutable state and sums are the
// same for any thread count (counts are exact integers; times are summed CPU-seconds).
// pipeline/composite_stats.h holds one EngineStats per composite and writes it to `--stats` JSON.
#pragma once

#include <cstdint>
#include <vector>

namespace multirig {

/// The quadtree engine's figures (design.md 4.3); left empty by the other engines.
struct QuadtreeStats {
    uint64_t trees = 0;                     ///< trees built (one per slice and eye)
    uint64_t leaves = 0;
    uint64_t empty_leaves = 0;
    std::vector<uint64_t> depth_histogram;  ///< leaves per depth, index = depth (1 = the root)
    double build_seconds = 0;               ///< summed over trees (CPU-seconds)

    void add(const QuadtreeStats& o);
};

struct EngineStats {
    uint64_t rays = 0;                 ///< rays handed to the engine (active ones)
    uint64_t intersection_tests = 0;   ///< explicit curve/pixel-boundary tests (march: crossings)
    uint64_t max_tests_per_ray = 0;
    uint64_t deep_pixels_crossed = 0;  ///< (side, column) cells the curves pass through
    uint64_t max_pixels_per_ray = 0;
    uint64_t samples_tested = 0;       ///< samples whose depth/column was examined
    uint64_t hits = 0;                 ///< CastRayHits returned
    uint64_t volume_hits = 0;          ///< of them, volume pieces (the rest are point samples)
    QuadtreeStats quadtree;

    void add(const EngineStats& o);
    /// Records one ray's counts (updates totals and maxima).
    void add_ray(uint64_t tests, uint64_t pixels);
};

}  // namespace multirig
