#include "multirig/engines/engine_splat.h"

#include <algorithm>
#include <cassert>

#include "multirig/blend/blend_geometry.h"

namespace multirig {

std::unique_ptr<Engine> make_splat_engine() { return std::make_unique<SplatEngine>(); }

void SplatEngine::slice_hits(const BlendGeometry& g, const SliceInputs& in,
                             const std::vector<char>& active,
                             std::vector<std::vector<CastRayHit>>& hits,
                             EngineStats& stats) const {
    if (!begin_slice(g, active, hits)) return;
    const int W = g.camera().width;
    const double za = g.za(), zb = g.zb();
    const Eye e = in.eye;
    RayPath paths[2];
    for (int side = 0; side < 2; ++side) {
        // The bounds every engine cuts volume samples at (engine.h: ray_path); identical for every
        // ray because s - floor(s) = 0.5 for all of them.
        ray_path(g, side, e, 0.5, paths[side]);
        const RayPath& P = paths[side];
        if (P.bounds.empty()) continue;
        const DeepRows& rows = *in.side(side);
        assert(rows.sorted);
        const float* Z = rows.channels[size_t(rows.z_channel())].values.data();
        const int zbc = rows.zback_channel();
        const float* ZB = zbc >= 0 ? rows.channels[size_t(zbc)].values.data() : nullptr;
        for (int c = 0; c < W; ++c) {
            const size_t p = rows.pixel_index(c, in.row);
            const float* first = Z + rows.offsets[p];
            const float* last = Z + rows.offsets[p + 1];
            if (first == last) continue;
            // Samples starting at or behind zb are never taken; without volume samples neither are
            // those in front of za.
            const float* end =
                std::lower_bound(first, last, zb, [](float v, double x) { return v < x; });
            const float* begin =
                ZB ? first : std::lower_bound(first, end, za, [](float v, double x) { return v < x; });
            for (const float* k = begin; k != end; ++k) {
                const uint64_t sample = uint64_t(k - Z);
                const double z = *k;
                if (ZB && ZB[sample] > *k) {
                    const double lo = std::max(z, za), hi = std::min(double(ZB[sample]), zb);
                    if (!(lo < hi)) continue;
                    ++stats.samples_tested;
                    // take_volume's pieces, each sent to its one taker.
                    auto it = std::upper_bound(P.bounds.begin(), P.bounds.end(), lo);
                    double p0 = lo;
                    while (true) {
                        const double p1 = (it != P.bounds.end() && *it < hi) ? *it : hi;
                        if (p1 > p0) {
                            const float f0 = float(p0), f1 = float(p1);
                            if (f0 < f1) {
                                // A whole segment [b_k, b_k+1): its ray is c - columns[k] exactly
                                // (ray_of = c - floor(0.5 + delta(mid)), and columns[k] is
                                // floor(0.5 + delta) at the same midpoint); else ask ray_of.
                                const size_t kb = size_t(it - P.bounds.begin());
                                const bool whole = kb >= 1 && kb < P.bounds.size() &&
                                                   p0 == P.bounds[kb - 1] && p1 == P.bounds[kb];
                                const int i = whole ? c - P.columns[kb - 1]
                                                    : g.ray_of(side, e, c, 0.5 * (p0 + p1));
                                if (i >= 0 && i < W && active[size_t(i)])
                                    hits[size_t(i)].push_back(
                                        {int16_t(side), int32_t(c), sample, f0, f1});
                            }
                        }
                        if (p1 >= hi) break;
                        p0 = p1;
                        ++it;
                    }
                } else {
                    if (!(z >= za)) continue;
                    ++stats.samples_tested;
                    const int i = g.ray_of(side, e, c, z);
                    if (i >= 0 && i < W && active[size_t(i)])
                        hits[size_t(i)].push_back({int16_t(side), int32_t(c), sample, *k, *k});
                }
            }
        }
    }
    for (int i = 0; i < W; ++i) {
        if (!active[size_t(i)]) continue;
        auto& out = hits[size_t(i)];
        finish_hits(out);
        stats.hits += out.size();
        uint64_t pixels = 0;
        for (const RayPath& P : paths)
            for (int col : P.columns) {
                const int c = i + col;
                pixels += (c >= 0 && c < W) ? 1 : 0;
            }
        stats.add_ray(0, pixels);
    }
}

}  // namespace multirig
