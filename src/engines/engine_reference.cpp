#include "multirig/engines/engine_reference.h"

#include "multirig/engines/slice_path.h"

namespace multirig {

namespace {

// Ray i's candidate columns in [0, W) on path P: every segment's and every boundary depth's
// columns through each slot (shift_at there may be a neighbour of both segments'), sorted,
// without duplicates.
void candidate_columns(const SlicePath& P, int i, std::vector<int>& out) {
    out.clear();
    for (size_t j = 0; j < P.segments(); ++j)
        for (int slot = 0; slot < P.slots(); ++slot) {
            out.push_back(i + P.segment_shift(j) + slot);
            out.push_back(i + P.bound_shift(j) + slot);
        }
    std::erase_if(out, [&](int c) { return c < 0 || c >= P.width(); });
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
}

}  // namespace

void ReferenceEngine::slice_hits(const BlendGeometry& g, const SliceInputs& in,
                                 const std::vector<char>& active,
                                 std::vector<std::vector<CastRayHit>>& hits,
                                 EngineStats& stats) const {
    if (!begin_slice(g, active, hits)) return;
    const int W = g.camera().width;
    const SlicePaths paths(g, in);
    const SideRow rows[2] = {side_row(in, 0, W), side_row(in, 1, W)};
    std::vector<int> candidates;
    for (int i = 0; i < W; ++i) {
        if (!active[size_t(i)]) continue;
        const KeepRay keep{i, &hits[size_t(i)]};
        uint64_t tests = 0, pixels = 0;
        for (int side = 0; side < 2; ++side) {
            const SlicePath& P = paths[side];
            const SideRow& row = rows[side];
            tests += P.crossings();
            pixels += P.columns_in_frame(i);
            candidate_columns(P, i, candidates);
            for (int c : candidates)
                for (uint64_t k = row.first(c); k < row.end(c); ++k) {
                    ++stats.samples_tested;
                    if (row.depths.is_volume(k))
                        take_volume(P, c, k, row.depths.front(k), row.depths.back(k), keep);
                    else
                        take_point(P, c, k, row.depths.front(k), keep);
                }
        }
        finish_ray(hits[size_t(i)], tests, pixels, stats);
    }
}

}  // namespace multirig
