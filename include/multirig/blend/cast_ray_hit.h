// CastRayHit: one sample, or one depth piece of a volume sample, that a cast ray takes inside a
// blend interval (design.md 3.2). Engines produce them; the compositor weights and mixes them.
//
// Contract:
// - `side` 0 is the blend's near rig m, 1 its far rig m+1. `slot` is the tap through which the
//   ray reads the column (design.md 3.6): 0 for column i + n, 1 for column i + n + 1 (linear
//   taps only; nearest taps read slot 0 alone).
// - `column` is the deep pixel column (display-window x, 0 <= column < W) of that rig-eye's image;
//   the row is the slice's row. `sample` is the absolute sample index into that rig-eye's DeepRows
//   (so channel values are channels[c].values[sample]).
// - [z0, z1) is the piece of depth the ray takes, clipped to the blend interval [za, zb) and cut
//   where the curve changes column; z0 == z1 for a point sample (and point samples have z0 == Z).
// - Canonical order of a ray's hits: by (z0, z1, side, slot, column, sample) ascending (at equal
//   depth: near rig first, then slot 0 before slot 1, the order design.md 3.6 fixes). Every engine
//   returns its hits sorted this way, so that hit lists compare with operator==.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace multirig {

struct CastRayHit {
    int16_t side = 0;
    int16_t slot = 0;
    int32_t column = 0;
    uint64_t sample = 0;
    float z0 = 0.0f, z1 = 0.0f;

    bool is_point() const { return z0 == z1; }
    bool operator==(const CastRayHit&) const = default;
    std::string to_string() const;
};

/// The canonical order: (z0, z1, side, slot, column, sample). Inline: a ray's sort calls it
/// most (5% of a dense blend's compositing as a call).
inline bool canonical_less(const CastRayHit& a, const CastRayHit& b) {
    if (a.z0 != b.z0) return a.z0 < b.z0;
    if (a.z1 != b.z1) return a.z1 < b.z1;
    if (a.side != b.side) return a.side < b.side;
    if (a.slot != b.slot) return a.slot < b.slot;
    if (a.column != b.column) return a.column < b.column;
    return a.sample < b.sample;
}
/// canonical_less as a function object, for the standard algorithms: std::sort inlines it, where
/// a function's address stays a call.
struct CanonicalLess {
    bool operator()(const CastRayHit& a, const CastRayHit& b) const { return canonical_less(a, b); }
};
/// Sorts a ray's hits into canonical order.
void sort_canonical(std::vector<CastRayHit>& hits);

}  // namespace multirig
