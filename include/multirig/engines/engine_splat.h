// The splat engine (DESIGN.md 4.4; this project's).
//
// Inside a blend interval the curve of ray s lies in column s + delta_k^e(z) of rig k (a shift
// that depends on depth alone), so each sample has exactly one taker: the engine walks each side's
// samples of the row once and sends each to its ray directly, without any intersection test:
// - a point sample at depth Z in [za, zb) of column c in [0, W) goes to ray
//   i = ray_of(side, e, c, Z) (the unique i with column_of(side, e, i + 0.5, Z) == c);
// - a volume sample [Z, ZBack) is clipped to [za, zb) and cut at the path bounds of the slice
//   (ray_path at s = 0.5: the ray_crossings of the whole interval, plus the hard switch; the same
//   list for every column and ray, and the same bounds the other engines cut with), and each piece
//   goes to ray_of at the piece's depth midpoint (take_volume's rule) when it rounds to a non-empty
//   float range.
// Hits for rays outside [0, W) or inactive rays are dropped; each ray's list is then sorted into
// canonical order (finish_hits). Cost: one pass over the row's samples of both sides (a binary
// search per pixel skips those in front of za), plus the sorts: proportional to the samples in the
// blend interval, however empty or dense the space is.
//
// Stats: intersection_tests 0 (none are made); deep_pixels_crossed counts the in-frame columns of
// each active ray's path (the march engine's figure); samples_tested = samples examined.
#pragma once

#include <memory>

#include "multirig/engines/engine.h"

namespace multirig {

class SplatEngine final : public Engine {
public:
    const char* name() const override { return "splat"; }
    void slice_hits(const BlendGeometry& geometry, const SliceInputs& in,
                    const std::vector<char>& active, std::vector<std::vector<CastRayHit>>& hits,
                    EngineStats& stats) const override;
};

std::unique_ptr<Engine> make_splat_engine();

}  // namespace multirig
