// The quadtree engine (design.md 4.3; the paper's section 4).
//
// Per slice (row) and eye it builds a CurvilinearQuadtree (curvilinear_quadtree.h) over
// (s in [0, W), t in [0, 1]) and traverses it per ray: seed leaf by binary search, empty leaves
// skipped, and over the runs of non-empty leaves the ray marches with the march engine's own step
// (march_ray, engine_march.h: the same path bounds, per-pixel binary searches and shared
// decisions), so its hit lists equal the reference and march engines' exactly.
//
// The path bounds are one list per slice, side and eye (SlicePath); per ray, only the crossings
// inside non-empty runs are explicit intersection tests (EngineStats::intersection_tests);
// deep_pixels_crossed counts the in-frame columns of the whole path (the march engine's figure),
// so the two are side by side.
//
// Opacity: the Engine interface returns complete hit lists of active rays (mix mode needs every
// hit of the interval in depth order, and all engines must return identical lists), so the ray is
// not stopped at opacity 1 inside the engine; the compositor stops compositing there
// (OverAccumulator). Rays opaque before za are inactive and never traversed.
//
// Quadtree figures (trees, leaves, empty leaves, depth histogram, build time) go into the
// caller's EngineStats::quadtree with the other counts.
#pragma once

#include "multirig/engines/engine.h"

namespace multirig {

class QuadtreeEngine final : public Engine {
public:
    /// max_depth in [1, 30] (EngineOptions::quadtree_depth); Error otherwise.
    explicit QuadtreeEngine(int max_depth = 7);
    const char* name() const override { return "quadtree"; }
    int max_depth() const { return max_depth_; }
    void slice_hits(const BlendGeometry& geometry, const SliceInputs& in,
                    const std::vector<char>& active, std::vector<std::vector<CastRayHit>>& hits,
                    EngineStats& stats) const override;

private:
    int max_depth_;
};

}  // namespace multirig
