// The march engine (design.md 4.2; the paper's "non-quadtree implementation").
//
// For each ray and side it walks the curve column boundary by column boundary (each crossing is
// one explicit intersection test, counted per ray in EngineStats::intersection_tests; the crossing
// depths themselves are one list per slice and side, SlicePath) and, in each deep pixel the curve
// crosses, binary-searches the pixel's sorted depths for the point samples inside the segment's
// closed depth range (take_point decides, so that a sample on a boundary goes where the column
// rule says). Volume samples of a crossed pixel are those with Z up to the range's end and ZBack
// beyond its start (a scan of that prefix: a volume sample can begin anywhere in front); each is
// cut by take_volume. march_ray is this step; the quadtree engine marches with it too, inside its
// runs of non-empty leaves. Requires every pixel sorted by (Z, ZBack) (SliceInputs).
#pragma once

#include <array>
#include <vector>

#include "multirig/engines/engine.h"

namespace multirig {

class SlicePath;
struct SideRow;

/// Closed depth ranges [z0, z1], ascending and disjoint, that a ray marches through: the whole
/// blend (march engine) or the runs of non-empty quadtree leaves (quadtree engine).
using DepthRuns = std::vector<std::array<double, 2>>;

/// The march of ray i through one side (path P, samples `row`), restricted to `runs`. Each path
/// segment j that meets a run is one step: deep pixel i + P.segment_shift(j) over the segment's
/// closed depth range and, where it differs, pixel i + P.bound_shift(j) at the segment's start
/// depth (pixels outside [0, W) are skipped). Each volume sample is cut once per call.
/// Appends ray i's hits to `out` (unsorted: finish_ray sorts) and returns the ray's explicit
/// intersection tests on this side: the crossings (segment starts after the first) inside a run.
/// `volumes` is scratch (cleared here).
uint64_t march_ray(const SlicePath& P, const SideRow& row, int i, const DepthRuns& runs,
                   std::vector<uint64_t>& volumes, std::vector<CastRayHit>& out,
                   EngineStats& stats);

class MarchEngine final : public Engine {
public:
    const char* name() const override { return "march"; }
    void slice_hits(const BlendGeometry& geometry, const SliceInputs& in,
                    const std::vector<char>& active, std::vector<std::vector<CastRayHit>>& hits,
                    EngineStats& stats) const override;
};

}  // namespace multirig
