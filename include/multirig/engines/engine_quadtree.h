// The quadtree engine (DESIGN.md 4.3; the paper's section 4).
//
// Per slice (row) and eye it builds a CurvilinearQuadtree (curvilinear_quadtree.h) over
// (s in [0, W), t in [0, 1]) and traverses it per ray: seed leaf by binary search, empty leaves
// skipped, and inside the runs of non-empty leaves the ray marches exactly as the march engine does
// (same RayPath bounds, same per-pixel binary searches, same takes_point / take_volume decisions),
// so its hit lists equal the reference and march engines' exactly.
//
// Sharing the crossings: column_crossings(side, e, s, za, zb) depends on s only through s -
// floor(s), which is 0.5 for every ray, so the path bounds are one list per slice, side and eye
// (ray i's columns are ray 0's plus i, exactly, by column_of's floor(s) + floor(frac + delta)).
// The engine computes that list once per slice (ray_path at s = 0.5) and, per ray, uses only the
// crossings inside non-empty leaves: those are the ray's explicit intersection tests
// (EngineStats::intersection_tests); deep_pixels_crossed counts the in-frame columns of the whole
// path (the march engine's figure), so the two are side by side.
//
// Opacity: the Engine interface returns complete hit lists of active rays (mix mode needs every
// hit of the interval in depth order, and all engines must return identical lists), so the ray is
// not stopped at opacity 1 inside the engine; the compositor stops compositing there
// (OverAccumulator). Rays opaque before za are inactive and never traversed.
//
// Quadtree figures (trees, leaves, empty leaves, depth histogram, build time) are accumulated in the
// engine (thread-safe) and copied into CompositeStats by fill_quadtree_stats, because EngineStats
// (engine.h) has no field for them.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "multirig/pipeline/composite_stats.h"
#include "multirig/engines/engine.h"

namespace multirig {

struct QuadtreeTotals {
    uint64_t trees = 0;
    uint64_t leaves = 0;
    uint64_t empty_leaves = 0;
    uint64_t cells_tested = 0;
    std::vector<uint64_t> depth_histogram;  ///< leaves per depth, index = depth (1 = root)
    double build_seconds = 0;               ///< summed over slices (CPU-seconds)
    void add(const QuadtreeTotals& o);
};

class QuadtreeEngine final : public Engine {
public:
    explicit QuadtreeEngine(int max_depth = 7);
    const char* name() const override { return "quadtree"; }
    int max_depth() const { return max_depth_; }
    void slice_hits(const BlendGeometry& geometry, const SliceInputs& in,
                    const std::vector<char>& active, std::vector<std::vector<CastRayHit>>& hits,
                    EngineStats& stats) const override;

    /// Figures accumulated over every slice_hits call since construction or the last reset.
    QuadtreeTotals totals() const;
    void reset_totals();

private:
    int max_depth_;
    mutable std::mutex mutex_;
    mutable QuadtreeTotals totals_;
};

/// max_depth: EngineOptions::quadtree_depth (>= 1; Error otherwise).
std::unique_ptr<Engine> make_quadtree_engine(int max_depth = 7);

/// Copies a QuadtreeEngine's totals into stats.quadtree_* (no-op for other engines, and for the
/// auto engine when it did not choose the quadtree).
void fill_quadtree_stats(const Engine& engine, CompositeStats& stats);

}  // namespace multirig
