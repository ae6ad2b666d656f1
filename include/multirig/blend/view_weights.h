// The weight of a blend hit (design.md 3.3, 3.6): THE rule every engine's hits go through, applied
// after the engines (so that all engines, which return identical hits, composite identically).
//
// A ray of a blend reads four rig views (two with nearest taps): (side, slot) for the near and the
// far rig, slot 0 the column i + n, slot 1 the column i + n + 1 (BlendGeometry::taps). At the
// hit's depth each view v has the weight W_v = w_side * slot weight (1 - f, f) and knows that
// depth (K_v = 1) when its column is inside [0, W) and, with visibility, when the depth is not
// behind the back of its deep pixel's last sample while that pixel is opaque (a renderer stores
// nothing behind an opaque surface). Where a view that carries weight does not know the depth,
// the weights are renormalized over the views that know it: W'_v = W_v K_v / sum_u W_u K_u. Where
// every view that carries weight knows the depth, or none that knows it carries weight (the depth
// lies behind every weighted view's opaque pixel: design.md's "no view knows"), the weights are
// left exactly as they are (so identical rigs stay exact). The hit's own view always knows its
// depth: it holds the sample.
//
// A volume piece's blend weight is averaged over its opacity (BlendGeometry::weight); its slot
// weights and the views' knowledge are taken at the piece's middle depth.
//
// Pure functions; thread-safe.
#pragma once

#include <array>
#include <vector>

#include "multirig/blend/blend_geometry.h"
#include "multirig/blend/cast_ray_hit.h"
#include "multirig/deep/deep_rows.h"

namespace multirig {

/// known_until of the deep pixels (0, row) .. (width - 1, row) of `rows` (which must cover them)
/// into `out` (width entries): the largest back (ZBack, or Z) of a pixel's samples when the
/// pixel is opaque (its samples' alpha over one another >= 1 - 1e-6), else +inf. A view knows
/// depth z iff z <= known_until. One pass over the row's samples, so a lookup is one comparison.
void known_until_row(const DeepRows& rows, int row, int width, std::vector<float>& out);

/// What the columns of one row of each side of a blend know. A null table: every column in the
/// frame knows every depth (visibility off: the frame-edge rule alone).
struct RowKnowledge {
    const float* known_until[2] = {nullptr, nullptr};
    int width = 0;
    /// Optional, per ray of the row: rays_knowing_blend's answer (hit_weight then skips the
    /// lookups). Null: every ray is looked up.
    const char* knows_blend = nullptr;

    bool ray_knows_blend(int ray) const { return knows_blend && knows_blend[ray]; }
    bool knows(int side, int column, double z) const {
        if (column < 0 || column >= width) return false;
        const float* k = known_until[side];
        return !k || z <= double(k[column]);
    }
};

/// Which rays of a row no hit_weight can reweight: out[i] when every column ray i may read at any
/// depth of the blend, i + shift + slot for each side's shift in [shifts[side][0] - 1,
/// shifts[side][1] + 1] (one beyond the side's segment shifts either way: at a crossing within
/// the root finder's tolerance of za or zb, or at a middle on zb, the shift may be one step past
/// the first or last segment's, and never more, since it changes by one at a crossing) and each
/// slot < slots, is inside [0, W) and knows every depth up to zb
/// (float: a hit ends by float(zb)). There every view knows its hit's depth, and hit_weight is
/// own_view_weight. One pass over the row's columns; `know.knows_blend` is not read.
void rays_knowing_blend(const RowKnowledge& know, const int shifts[2][2], int slots, float zb,
                        int width, std::vector<char>& out);

struct HitWeight {
    double weight = 0.0;
    bool reweighted = false;  ///< a view carrying weight did not know the depth
};

/// What the weight of a piece takes from the piece alone: its blend weights and both sides' taps
/// at its middle depth, the piece's own side with the shift its engine took (`shift` = column -
/// ray - slot). Both slots' rays of one piece share it (their shifts are equal), so the
/// compositor computes it once per piece.
struct PieceViews {
    double blend_weight[2] = {1.0, 0.0};
    BlendGeometry::Taps taps[2];
};
PieceViews piece_views(const BlendGeometry& g, Eye e, const CastRayHit& h, int shift,
                       const PieceOpacity& piece);
/// The same with `middle_taps` = g.taps_both(e, the piece's middle depth), known to the caller
/// (the compositor keeps them per tap-path segment: most pieces are whole segments).
PieceViews piece_views(const BlendGeometry& g, const CastRayHit& h, int shift,
                       const PieceOpacity& piece,
                       const std::array<BlendGeometry::Taps, 2>& middle_taps);
/// The same with u0, u1 = g.blend_u of the piece's two ends, known to the caller (kept per
/// tap-path segment bound with the segment's taps).
PieceViews piece_views(const BlendGeometry& g, const CastRayHit& h, int shift,
                       const PieceOpacity& piece,
                       const std::array<BlendGeometry::Taps, 2>& middle_taps, double u0,
                       double u1);
/// The middle depth of a hit, at which its piece's views are taken: (z0 + z1) / 2 in double.
inline double piece_middle(const CastRayHit& h) { return 0.5 * (double(h.z0) + double(h.z1)); }

/// The weight of view (side, slot) before renormalization: W_v = w_side x slot weight.
inline double view_weight(const PieceViews& pv, int side, int slot) {
    return pv.blend_weight[side] * (slot == 0 ? 1.0 - pv.taps[side].f : pv.taps[side].f);
}
/// The weight of hit `h`'s own view (the whole rule where every view knows its depth).
inline double own_view_weight(const CastRayHit& h, const PieceViews& pv) {
    return view_weight(pv, h.side, h.slot);
}

/// THE weight of hit `h` on ray `ray`, from its piece's views: the banner's rule.
HitWeight hit_weight(const BlendGeometry& g, int ray, const CastRayHit& h, const PieceViews& views,
                     const RowKnowledge& know);
/// The same from the piece's opacity (for a point sample only `alpha` matters), eye e.
HitWeight hit_weight(const BlendGeometry& g, Eye e, int ray, const CastRayHit& h,
                     const PieceOpacity& piece, const RowKnowledge& know);
/// hit_weight on a ray whose know.ray_knows_blend(ray) the caller read once for all its hits
/// (`ray_knows_blend`): the same weight, without a look-up for every hit.
inline HitWeight hit_weight(const BlendGeometry& g, int ray, bool ray_knows_blend,
                            const CastRayHit& h, const PieceViews& views,
                            const RowKnowledge& know) {
    if (ray_knows_blend) return {own_view_weight(h, views), false};
    return hit_weight(g, ray, h, views, know);
}

/// What every ray's views have at one depth z, before the ray's columns: the blend weights and
/// both sides' taps there (the same for every ray of a row and eye).
struct DepthViews {
    double z = 0.0;
    double blend_weight[2] = {1.0, 0.0};
    std::array<BlendGeometry::Taps, 2> taps;
};
DepthViews depth_views(const BlendGeometry& g, Eye e, double z);
/// Whether some view of ray `ray` that carries weight at depth d.z knows it.
bool some_view_knows(const BlendGeometry& g, int ray, const DepthViews& d,
                     const RowKnowledge& know);

}  // namespace multirig
