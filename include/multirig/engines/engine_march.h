// The march engine (DESIGN.md 4.2; the paper's "non-quadtree implementation").
//
// For each ray and side it walks the curve column boundary by column boundary (each crossing is
// one explicit intersection test, counted per ray in EngineStats::intersection_tests; the
// crossing depths themselves are found once per slice and side, because every ray's path is ray
// 0's shifted by whole columns, see shifted_path) and, in
// each deep pixel the curve crosses, binary-searches the pixel's sorted depths for the point
// samples inside the segment's closed depth range (then confirms each with takes_point, so that a
// sample on a boundary goes where column_of says). Volume samples of a crossed pixel are those with
// Z below the pixel's last depth on the path (binary search) and ZBack beyond its first (a scan of
// that prefix: a volume sample can begin anywhere in front); each is cut by take_volume.
// Requires every pixel sorted by (Z, ZBack) (SliceInputs).
#pragma once

#include "multirig/engines/engine.h"

namespace multirig {

class MarchEngine final : public Engine {
public:
    const char* name() const override { return "march"; }
    void slice_hits(const BlendGeometry& geometry, const SliceInputs& in,
                    const std::vector<char>& active, std::vector<std::vector<CastRayHit>>& hits,
                    EngineStats& stats) const override;
};

}  // namespace multirig
