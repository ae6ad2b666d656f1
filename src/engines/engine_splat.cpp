#include "multirig/engines/engine_splat.h"

#include "multirig/engines/slice_path.h"

namespace multirig {

namespace {

// Sends every sample of one side's row that meets the blend to its ray (the shared rules); `send`
// drops rays outside [0, W) and inactive ones.
template <class Send>
void splat_side(const SlicePath& P, const SideRow& row, double za, double zb, Send&& send,
                EngineStats& stats) {
    const float* Z = row.depths.z;
    const bool volumes = row.depths.zback != nullptr;
    for (int c = 0; c < P.width(); ++c) {
        const float* first = Z + row.first(c);
        const float* last = Z + row.end(c);
        if (first == last) continue;
        // Samples starting at or behind zb are never taken; without volume samples neither are
        // those in front of za.
        const float* end = std::lower_bound(first, last, zb, [](float v, double x) { return v < x; });
        const float* begin =
            volumes ? first : std::lower_bound(first, end, za, [](float v, double x) { return v < x; });
        for (const float* k = begin; k != end; ++k) {
            const uint64_t sample = uint64_t(k - Z);
            const bool met = row.depths.is_volume(sample)
                                 ? take_volume(P, c, sample, *k, row.depths.back(sample), send)
                                 : take_point(P, c, sample, *k, send);
            stats.samples_tested += met ? 1 : 0;
        }
    }
}

}  // namespace

void SplatEngine::slice_hits(const BlendGeometry& g, const SliceInputs& in,
                             const std::vector<char>& active,
                             std::vector<std::vector<CastRayHit>>& hits,
                             EngineStats& stats) const {
    if (!begin_slice(g, active, hits)) return;
    const int W = g.camera().width;
    const SlicePath paths[2] = {SlicePath(g, 0, in.eye), SlicePath(g, 1, in.eye)};
    auto send = [&](int i, const CastRayHit& h) {
        if (i >= 0 && i < W && active[size_t(i)]) hits[size_t(i)].push_back(h);
    };
    for (int side = 0; side < 2; ++side)
        splat_side(paths[side], side_row(in, side, W), g.za(), g.zb(), send, stats);
    for (int i = 0; i < W; ++i) {
        if (!active[size_t(i)]) continue;
        finish_ray(hits[size_t(i)], 0, paths[0].columns_in_frame(i) + paths[1].columns_in_frame(i),
                   stats);
    }
}

}  // namespace multirig
