// The shared decisions of every engine (design.md 3.2, 3.6, 4): THE functions through which each
// engine takes each hit, so that all engines return bit-identical hit lists. Engines differ only in
// how they find candidate samples (every sample, a binary search along the path, a quadtree, a
// pass over the row); every decision on a candidate is taken here:
//  - the columns of a depth: at depth z, ray i reads column i + shift_at(z) + slot of a side for
//    each slot < slots(), and column c is read by ray c - shift_at(z) - slot, where shift_at(z) =
//    BlendGeometry::taps(side, eye, z).n (linear taps: floor(delta), two slots; nearest:
//    floor(0.5 + delta) = column_of(side, eye, 0.5, z), one slot);
//  - the crossing depths: SlicePath::bounds() = za, the depths in (za, zb) where shift_at changes
//    (BlendGeometry::tap_crossings) or, for the hard shape, where the weights jump, and zb. One
//    list per slice, eye and side, the same for every ray;
//  - the point rule (take_point): the point sample at depth z of column c is taken, when
//    za <= z < zb, by ray c - shift_at(z) - slot through each slot;
//  - the volume-piece cut (take_volume): a volume sample [Z, ZBack) is clipped to [za, zb) and cut
//    at the bounds; each piece that is not empty in float is taken through each slot by the ray
//    that reads its column there at the piece's depth midpoint (not its start: a start is a
//    crossing depth, where shift_at may fall on either side within the root finder's tolerance);
//  - the sample depths: SampleDepths (deep_rows.h), through SideRow.
// A ray-driven engine keeps the hits of its ray (KeepRay); the splat engine sends each hit to the
// ray named. Both go through the same calls. The slot weights, the blend weights and visibility
// are applied after the engines, by one shared rule (blend/view_weights.h).
//
// Thread safety: immutable after construction; concurrent reads are fine.
#pragma once

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <optional>
#include <type_traits>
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
/// its view's transmittance). Segment j = [bounds[j], bounds[j+1]) lies in columns
/// i + segment_shift(j) + slot for ray i, slot < slots().
class SlicePath {
public:
    SlicePath(const BlendGeometry& g, int side, Eye eye);

    int side() const { return side_; }
    Eye eye() const { return eye_; }
    int width() const { return width_; }
    /// The taps per side: 2 (linear) or 1 (nearest, hard).
    int slots() const { return slots_; }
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

    /// THE columns of a depth (banner): ray i reads columns i + shift_at(z) + slot.
    int shift_at(double z) const { return g_->taps(side_, eye_, z).n; }
    /// The shift of the piece [p0, p1) of segment j (p0 < p1 inside it): shift_at its midpoint;
    /// a whole segment reuses segment_shift(j), the same arithmetic.
    int piece_shift(size_t j, double p0, double p1) const {
        const bool whole = j + 1 < bounds_.size() && p0 == bounds_[j] && p1 == bounds_[j + 1];
        return whole ? shifts_[j] : shift_at(0.5 * (p0 + p1));
    }
    /// The least and the greatest segment_shift (0 when there is no segment).
    int min_shift() const { return min_shift_; }
    int max_shift() const { return max_shift_; }
    /// za <= z < zb: the depths at which the blend's rays take samples.
    bool in_blend(double z) const { return z >= bounds_.front() && z < bounds_.back(); }
    /// The segment holding depth z in [za, zb): the last j with bounds()[j] <= z.
    size_t segment_of(double z) const;
    /// segment_of(z), searched from segment `hint` outwards: a caller meeting depths in about
    /// increasing order finds each in a step or two instead of a binary search.
    size_t segment_near(double z, size_t hint) const {
        assert(segments() > 0);
        size_t j = std::min(hint, segments() - 1);
        while (j > 0 && z < bounds_[j]) --j;
        while (j + 1 < segments() && z >= bounds_[j + 1]) ++j;
        return j;
    }
    /// Columns in [0, W) among ray i's segments and slots (EngineStats::deep_pixels_crossed).
    uint64_t columns_in_frame(int ray) const;

private:
    const BlendGeometry* g_;
    int side_;
    Eye eye_;
    int width_;
    int slots_;
    std::vector<double> bounds_;
    std::vector<int> shifts_, bound_shifts_;
    int min_shift_ = 0, max_shift_ = 0;  // over shifts_
};

/// A slice's two tap paths: the caller's (SliceInputs::paths), or built here when it keeps none.
class SlicePaths {
public:
    SlicePaths(const BlendGeometry& g, const SliceInputs& in);
    const SlicePath& operator[](int side) const { return *path_[side]; }

private:
    std::optional<SlicePath> own_[2];
    const SlicePath* path_[2] = {nullptr, nullptr};
};

/// A take that keeps slot 0's hits alone (its kSlotZeroOnly is true) is handed no others: the
/// splat engine's, whose rays take their slot-1 hits from the next ray's slot-0 ones.
template <class Take>
concept SlotZeroTake = requires { requires std::remove_cvref_t<Take>::kSlotZeroOnly; };

/// Takes the hit [z0, z1) of the sample `sample` of column c through each slot (slot 0 alone for
/// a SlotZeroTake, here and in take_point and take_volume): ray c - shift - slot (the ray may
/// lie outside [0, W): the caller drops it).
template <class Take>
void take_slots(const SlicePath& P, int shift, int c, uint64_t sample, float z0, float z1,
                Take&& take) {
    const int slots = SlotZeroTake<Take> ? 1 : P.slots();
    for (int slot = 0; slot < slots; ++slot)
        take(c - shift - slot,
             CastRayHit{int16_t(P.side()), int16_t(slot), int32_t(c), sample, z0, z1});
}

/// The point rule: the point sample `sample` at depth z of column c is taken, when
/// P.in_blend(z), by ray c - P.shift_at(z) - slot through each slot: calls take(ray, hit).
/// Returns P.in_blend(z).
template <class Take>
bool take_point(const SlicePath& P, int c, uint64_t sample, float z, Take&& take) {
    if (!P.in_blend(z)) return false;
    take_slots(P, P.shift_at(z), c, sample, z, z, take);
    return true;
}

/// The volume-piece cut of the volume sample `sample` = [z, zback) (zback > z) of column c: the
/// sample clipped to [za, zb), cut at P.bounds(); each piece [p0, p1) with float(p0) <
/// float(p1) is taken through each slot by ray c - P.piece_shift(...) - slot: take(ray, hit),
/// pieces in depth order.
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
            if (f0 < f1) take_slots(P, P.piece_shift(kb - 1, p0, p1), c, sample, f0, f1, take);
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
