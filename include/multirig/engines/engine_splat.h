// The splat engine (design.md 4.4; this project's).
//
// Inside a blend interval the curve of ray s lies in column s + delta_k^e(z) of rig k (a shift
// that depends on depth alone), so each sample has exactly one taker: the engine walks each side's
// samples of the row once and hands each to the shared rules (slice_path.h), which name its ray
// directly, without any intersection test:
// - a point sample at depth Z in [za, zb) of column c goes to ray c - shift_at(Z) (take_point);
// - a volume sample [Z, ZBack) is clipped to [za, zb) and cut at the slice's path bounds (the same
//   bounds the other engines cut with), and each piece goes to the ray of its midpoint
//   (take_volume).
// Hits for rays outside [0, W) or inactive rays are dropped. Each piece is kept once, as its
// slot-0 ray's hit: ray i's slot-1 hits are ray i + 1's pieces. A ray's pieces of one side arrive
// in canonical order when the side's columns are walked the way its tap shift moves with depth,
// so each ray's list is a merge of four runs, its own and the next ray's of each side (a run is
// sorted only where it is not in order: the shift turns back inside the blend, or a pixel's
// volumes overlap). Cost: one
// pass over the row's samples of both sides (a binary search per pixel skips those at or behind
// zb, and, without volume samples, those in front of za), plus the merges: proportional to the
// samples in the blend interval, however empty or dense the space is.
//
// Stats: intersection_tests 0 (none are made); deep_pixels_crossed counts the in-frame columns of
// each active ray's path (the march engine's figure); samples_tested = samples that meet the blend.
#pragma once

#include "multirig/engines/engine.h"

namespace multirig {

class SplatEngine final : public Engine {
public:
    const char* name() const override { return "splat"; }
    void slice_hits(const BlendGeometry& geometry, const SliceInputs& in,
                    const std::vector<char>& active, std::vector<std::vector<CastRayHit>>& hits,
                    EngineStats& stats) const override;
    /// Splats the row as slice_hits does, then merges each block's rays when it is due.
    void slice_rays(const BlendGeometry& geometry, const SliceInputs& in,
                    const std::vector<char>& active, std::vector<std::vector<CastRayHit>>& work,
                    RayBlockSink& sink, EngineStats& stats) const override;
};

}  // namespace multirig
