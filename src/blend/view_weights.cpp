#include "multirig/blend/view_weights.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <limits>

#include "multirig/blend/view_mix.h"

namespace multirig {

void known_until_row(const DeepRows& rows, int row, int width, std::vector<float>& out) {
    out.assign(size_t(std::max(width, 0)), std::numeric_limits<float>::infinity());
    if (width <= 0) return;
    assert(rows.region.contains(0, row) && rows.region.contains(width - 1, row));
    const SampleDepths d = rows.depths();
    const float* A = rows.channels[size_t(rows.alpha_channel())].values.data();
    const uint64_t* offsets = rows.offsets.data() + rows.pixel_index(0, row);
    for (int c = 0; c < width; ++c) {
        double transparency = 1.0;
        float back = -std::numeric_limits<float>::infinity();
        for (uint64_t k = offsets[c]; k < offsets[c + 1]; ++k) {
            transparency *= 1.0 - std::clamp(double(A[k]), 0.0, 1.0);
            back = std::max({back, d.front(k), d.back(k)});
        }
        if (1.0 - transparency >= OverAccumulator::kOpaque)  // design.md 3.5
            out[size_t(c)] = back;
    }
}

namespace {

// The four (two) views of a ray at one depth, with their weights and knowledge.
struct Views {
    double weight[2][2] = {};
    bool knows[2][2] = {};
};

Views views_at(const BlendGeometry& g, int ray, double z, const double blend_weight[2],
               const BlendGeometry::Taps taps[2], const RowKnowledge& know) {
    Views v;
    for (int side = 0; side < 2; ++side) {
        const BlendGeometry::Taps& t = taps[side];
        for (int slot = 0; slot < g.slots(); ++slot) {
            v.weight[side][slot] = blend_weight[side] * (slot == 0 ? 1.0 - t.f : t.f);
            v.knows[side][slot] = know.knows(side, ray + t.n + slot, z);
        }
    }
    return v;
}

}  // namespace

PieceViews piece_views(const BlendGeometry& g, Eye e, const CastRayHit& h, int shift,
                       const PieceOpacity& piece) {
    return piece_views(g, h, shift, piece, g.taps_both(e, piece_middle(h)));
}

namespace {

// piece_views with the piece's blend weight w1 = g.weight(1, ...) found.
PieceViews piece_views_weighed(const CastRayHit& h, int shift, double w1,
                               const std::array<BlendGeometry::Taps, 2>& middle_taps) {
    PieceViews v;
    // weight(0, ...) is 1 - weight(1, ...) exactly (blend_geometry.h): one evaluation.
    v.blend_weight[0] = 1.0 - w1;
    v.blend_weight[1] = w1;
    v.taps[0] = middle_taps[0];
    v.taps[1] = middle_taps[1];
    // The engine chose the hit's column at the piece's midpoint in double (or a point's depth);
    // the float midpoint here may fall across a crossing within a rounding, so the hit's own
    // side reads the engine's shift, with f continued across the crossing.
    BlendGeometry::Taps& t = v.taps[h.side];
    if (shift != t.n) t = {shift, std::clamp(t.f + double(t.n - shift), 0.0, 1.0)};
    return v;
}

}  // namespace

PieceViews piece_views(const BlendGeometry& g, const CastRayHit& h, int shift,
                       const PieceOpacity& piece,
                       const std::array<BlendGeometry::Taps, 2>& middle_taps) {
    return piece_views_weighed(h, shift, g.weight(1, h.z0, h.z1, piece), middle_taps);
}

PieceViews piece_views(const BlendGeometry& g, const CastRayHit& h, int shift,
                       const PieceOpacity& piece,
                       const std::array<BlendGeometry::Taps, 2>& middle_taps, double u0,
                       double u1) {
    return piece_views_weighed(h, shift, g.weight(1, h.z0, h.z1, piece, u0, u1), middle_taps);
}

HitWeight hit_weight(const BlendGeometry& g, int ray, const CastRayHit& h, const PieceViews& pv,
                     const RowKnowledge& know) {
    if (know.ray_knows_blend(ray)) return {own_view_weight(h, pv), false};
    // views_at's weights and knowledge, summed as they are found (the same order and arithmetic:
    // 1% of a dense blend's frame went to filling the Views table first).
    const double z = piece_middle(h);
    const int slots = g.slots();
    double own = 0.0, known = 0.0;
    bool reweighted = false;
    for (int side = 0; side < 2; ++side) {
        const BlendGeometry::Taps& t = pv.taps[side];
        for (int slot = 0; slot < slots; ++slot) {
            const double w = view_weight(pv, side, slot);
            // The hit's own view knows its depth: it holds the sample (whatever float rounding
            // of the middle says).
            const bool mine = side == h.side && slot == h.slot;
            if (mine) own = w;
            if (mine || know.knows(side, ray + t.n + slot, z))
                known += w;
            else if (w > 0.0)
                reweighted = true;
        }
    }
    // No view that knows the depth carries weight (it lies behind every weighted view's opaque
    // pixel): the weights stay as they are, as where no view knows it.
    if (!reweighted || !(known > 0.0)) return {own, false};
    return {own / known, true};
}

HitWeight hit_weight(const BlendGeometry& g, Eye e, int ray, const CastRayHit& h,
                     const PieceOpacity& piece, const RowKnowledge& know) {
    return hit_weight(g, ray, h, piece_views(g, e, h, h.column - ray - h.slot, piece), know);
}

void rays_knowing_blend(const RowKnowledge& know, const int shifts[2][2], int slots, float zb,
                        int width, std::vector<char>& out) {
    out.assign(size_t(std::max(width, 0)), 1);
    std::vector<int> unknowing(size_t(std::max(width, 0)) + 1);  // prefix counts
    for (int side = 0; side < 2; ++side) {
        const float* k = know.known_until[side];
        for (int c = 0; c < width; ++c)
            unknowing[size_t(c) + 1] = unknowing[size_t(c)] + (k && !(double(zb) <= k[c]) ? 1 : 0);
        const int lo = shifts[side][0] - 1, hi = shifts[side][1] + 1 + slots - 1;
        for (int i = 0; i < width; ++i) {
            const int c0 = i + lo, c1 = i + hi;  // the columns [c0, c1]
            if (c0 < 0 || c1 >= width || unknowing[size_t(c1) + 1] != unknowing[size_t(c0)])
                out[size_t(i)] = 0;
        }
    }
}

DepthViews depth_views(const BlendGeometry& g, Eye e, double z) {
    DepthViews d;
    d.z = z;
    d.blend_weight[0] = g.weight(0, z);
    d.blend_weight[1] = g.weight(1, z);
    d.taps = g.taps_both(e, z);
    return d;
}

bool some_view_knows(const BlendGeometry& g, int ray, const DepthViews& d,
                     const RowKnowledge& know) {
    const Views v = views_at(g, ray, d.z, d.blend_weight, d.taps.data(), know);
    for (int side = 0; side < 2; ++side)
        for (int slot = 0; slot < g.slots(); ++slot)
            if (v.knows[side][slot] && v.weight[side][slot] > 0.0) return true;
    return false;
}

}  // namespace multirig
