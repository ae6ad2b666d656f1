// The shared decisions of every engine (DESIGN.md 3.2, 4): THE functions through which each engine
// takes each hit, so that all engines return bit-identical hit lists. Engines differ only in how
// they find candidate samples (every sample, a binary search along the path, a quadtree, a pass
// over the row); every decision on a candidate is taken here:
//  - the column of a depth: at depth z, ray i reads column i + shift_at(z) of a side, and column c
//    is read by ray c - shift_at(z), where shift_at(z) = BlendGeometry::column_of(side, eye, 0.5, z)
//    (column_of depends on s only through floor(s) and frac(s), and frac(s) = 0.5 for every ray,
//    so column_of(side, eye, i + 0.5, z) == i + shift_at(z) exactly);
//  - the crossing depths: SlicePath::bounds() = za, the depths in (za, zb) where shift_at changes
//    (BlendGeometry::ray_crossings) or, for the hard shape, where the weights jump, and zb. One
//    list per slice, eye and side, the same for every ray;
//  - the point rule (take_point): the point sample at depth z of column c is taken by ray
//    c - shift_at(z) when za <= z < zb;
//  - the volume-piece cut (take_volume): a volume sample [Z, ZBack) is clipped to [za, zb) and cut
//    at the bounds; each piece that is not empty in float is taken by the ray that reads its column
//    at the piece's depth midpoint (not its start: a start is a crossing depth, where shift_at may
//    fall on either side within the root finder's tolerance);
//  - the sample depths: SampleDepths (deep_rows.h), through SideRow.
// A ray-driven engine keeps the hits of its ray (KeepRay); the splat engine sends each hit to the
// ray named. Both go through the same calls.
//
// Where the next rules go (one place each): two-slot linear resampling (DESIGN.md 3.6) changes
// shift_at to floor(delta), the crossings to the integers of delta (SlicePath's constructor), and
// makes take_point / take_volume call `take` twice per sample or piece, ray c - n (slot 0) and
// c - n - 1 (slot 1); per-view visibility is a weight after the engines. Compositing volume pieces
// as they are produced per ray (in depth order) is a `take` that consumes instead of storing.
//
// Thread safety: immutable after construction; concurrent reads are fine.
#pragma once

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <vector>

#include "multirig/blend/blend_geometry.h"
#include "multirig/engines/engine.h"

namespace multirig {

/// One side's row of a slice: its sample depths and the samples [first(c), end(c)) (absolute
/// indices) of each column c in [0, W). The rows must cover [0, W) x {row} (SliceInputs).
struct SideRow {
    SampleDepths depths;
    const uint64_t* offsets = nullptr;  ///< offsets of pixels (0, row) .. (W, row): W + 1 entries

    uint64_t first(int c) const { return offsets[c]; }
    uint64_t end(int c) const { return offsets[c + 1]; }
};
SideRow side_row(const SliceInputs& in, int side, int width);

/// The path of every ray of one slice (row), eye and side through that side's columns inside the
/// blend [za, zb) (for both sides and every shape: in mix mode a hit of weight 0 still attenuates
/// its rig's transmittance). Segment j = [bounds[j], bounds[j+1]) lies in column
/// i + segment_shift(j) for ray i.
class SlicePath {
public:
    SlicePath(const BlendGeometry& g, int side, Eye eye);

    int side() const { return side_; }
    Eye eye() const { return eye_; }
    int width() const { return width_; }
    /// za, the crossing depths in (za, zb) ascending, zb.
    const std::vector<double>& bounds() const { return bounds_; }
    size_t segments() const { return shifts_.size(); }
    /// The interior bounds: the explicit intersection tests of a march over the whole interval.
    size_t crossings() const { return segments() ? segments() - 1 : 0; }
    /// shift_at the midpoint of segment j, which the crossing contract makes the shift of the
    /// whole open segment.
    int segment_shift(size_t j) const { return shifts_[j]; }
    /// shift_at(bounds()[j]), j < segments(): at a crossing depth the root finder's tolerance may
    /// put the column on either side, so a march visits this column there too.
    int bound_shift(size_t j) const { return bound_shifts_[j]; }

    /// THE column of a depth (banner): ray i reads column i + shift_at(z).
    int shift_at(double z) const { return g_->column_of(side_, eye_, 0.5, z); }
    /// The shift of the piece [p0, p1) of segment j (p0 < p1 inside it): shift_at its midpoint;
    /// a whole segment reuses segment_shift(j), the same arithmetic.
    int piece_shift(size_t j, double p0, double p1) const {
        const bool whole = j + 1 < bounds_.size() && p0 == bounds_[j] && p1 == bounds_[j + 1];
        return whole ? shifts_[j] : shift_at(0.5 * (p0 + p1));
    }
    /// za <= z < zb: the depths at which the blend's rays take samples.
    bool in_blend(double z) const { return z >= bounds_.front() && z < bounds_.back(); }
    /// Columns in [0, W) among ray i's segments (EngineStats::deep_pixels_crossed).
    uint64_t columns_in_frame(int ray) const;

private:
    const BlendGeometry* g_;
    int side_;
    Eye eye_;
    int width_;
    std::vector<double> bounds_;
    std::vector<int> shifts_, bound_shifts_;
};

/// The point rule: the point sample `sample` at depth z of column c is taken, when
/// P.in_blend(z), by ray c - P.shift_at(z): calls take(ray, hit) (the ray may lie outside
/// [0, W): the caller drops it). Returns P.in_blend(z).
template <class Take>
bool take_point(const SlicePath& P, int c, uint64_t sample, float z, Take&& take) {
    if (!P.in_blend(z)) return false;
    take(c - P.shift_at(z), CastRayHit{int16_t(P.side()), int32_t(c), sample, z, z});
    return true;
}

/// The volume-piece cut of the volume sample `sample` = [z, zback) (zback > z) of column c: the
/// sample clipped to [za, zb), cut at P.bounds(); each piece [p0, p1) with float(p0) <
/// float(p1) is taken by ray c - P.piece_shift(...): take(ray, hit), pieces in depth order.
/// Returns whether the sample meets [za, zb).
template <class Take>
bool take_volume(const SlicePath& P, int c, uint64_t sample, double z, double zback,
                 Take&& take) {
    const std::vector<double>& b = P.bounds();
    const double lo = std::max(z, b.front()), hi = std::min(zback, b.back());
    if (!(lo < hi)) return false;
    // kb: the first bound strictly above the piece start; the piece lies in segment kb - 1.
    size_t kb = size_t(std::upper_bound(b.begin(), b.end(), lo) - b.begin());
    assert(kb >= 1);
    for (double p0 = lo;; ++kb) {
        const double p1 = kb < b.size() && b[kb] < hi ? b[kb] : hi;
        if (p1 > p0) {
            const float f0 = float(p0), f1 = float(p1);
            if (f0 < f1)
                take(c - P.piece_shift(kb - 1, p0, p1),
                     CastRayHit{int16_t(P.side()), int32_t(c), sample, f0, f1});
        }
        if (p1 >= hi) return true;
        p0 = p1;
    }
}

/// The `take` of a ray-driven engine: keeps the hits of ray `ray` in `out`.
struct KeepRay {
    int ray;
    std::vector<CastRayHit>* out;
    void operator()(int r, const CastRayHit& h) const {
        if (r == ray) out->push_back(h);
    }
};

/// The prologue of a slice: `hits` sized to W rays and cleared; false when no ray is active
/// (every ray opaque before za), so the engine has nothing to do.
bool begin_slice(const BlendGeometry& g, const std::vector<char>& active,
                 std::vector<std::vector<CastRayHit>>& hits);

/// The epilogue of one active ray: its hits into canonical order without duplicates (a sample
/// on a bound may be found from two segments), counted in `stats` with the ray's explicit
/// intersection tests and deep pixels crossed.
void finish_ray(std::vector<CastRayHit>& hits, uint64_t tests, uint64_t pixels,
                EngineStats& stats);

}  // namespace multirig
