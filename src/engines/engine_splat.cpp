#include "multirig/engines/engine_splat.h"

#include <algorithm>
#include <array>
#include <iterator>
#include <vector>

#include "multirig/engines/slice_path.h"

namespace multirig {

namespace {

// A ray's hits of one view (side, slot) come out of the side's columns in canonical order when
// the columns are walked the way the side's tap shift moves with depth (each column's samples are
// in depth order), so a ray's list is a merge of four sorted runs rather than a sort (10% of a
// dense blend's frame). A run that is not sorted (the shift turns back inside the blend, volumes
// of one pixel overlap) is sorted first.
struct ViewRuns {
    std::array<std::vector<std::vector<CastRayHit>>, 4> runs;  // [side * 2 + slot][ray]
    std::vector<CastRayHit> front, back;                        // merge buffers

    void begin(int width) {
        for (auto& view : runs) {
            view.resize(size_t(width));
            for (auto& ray : view) ray.clear();
        }
    }
    // Ray i's hits of every view, in canonical order, into `out`.
    void merge(int i, std::vector<CastRayHit>& out) {
        const CanonicalLess less;
        std::vector<CastRayHit>* run[4];
        for (size_t v = 0; v < 4; ++v) {
            run[v] = &runs[v][size_t(i)];
            if (!std::is_sorted(run[v]->begin(), run[v]->end(), less))
                std::sort(run[v]->begin(), run[v]->end(), less);
        }
        front.clear();
        std::merge(run[0]->begin(), run[0]->end(), run[1]->begin(), run[1]->end(),
                   std::back_inserter(front), less);
        back.clear();
        std::merge(run[2]->begin(), run[2]->end(), run[3]->begin(), run[3]->end(),
                   std::back_inserter(back), less);
        out.clear();
        std::merge(front.begin(), front.end(), back.begin(), back.end(), std::back_inserter(out),
                   less);
    }
};

// Sends every sample of one side's row that meets the blend to its ray (the shared rules); `send`
// drops rays outside [0, W) and inactive ones. Columns are walked the way the side's tap shift
// moves with depth: right to left where it decreases (ViewRuns).
template <class Send>
void splat_side(const SlicePath& P, const SideRow& row, double za, double zb, Send&& send,
                EngineStats& stats) {
    const float* Z = row.depths.z;
    const bool volumes = row.depths.zback != nullptr;
    const bool backwards =
        P.segments() > 0 && P.segment_shift(P.segments() - 1) < P.segment_shift(0);
    for (int k = 0; k < P.width(); ++k) {
        const int c = backwards ? P.width() - 1 - k : k;
        const float* first = Z + row.first(c);
        const float* last = Z + row.end(c);
        if (first == last) continue;
        // Samples starting at or behind zb are never taken; without volume samples neither are
        // those in front of za.
        const float* end = std::lower_bound(first, last, zb, [](float v, double x) { return v < x; });
        const float* begin =
            volumes ? first : std::lower_bound(first, end, za, [](float v, double x) { return v < x; });
        for (const float* s = begin; s != end; ++s) {
            const uint64_t sample = uint64_t(s - Z);
            const bool met = row.depths.is_volume(sample)
                                 ? take_volume(P, c, sample, *s, row.depths.back(sample), send)
                                 : take_point(P, c, sample, *s, send);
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
    thread_local ViewRuns views;  // reused by the thread's slices: no allocation per row
    views.begin(W);
    for (int side = 0; side < 2; ++side) {
        auto send = [&](int i, const CastRayHit& h) {
            if (i >= 0 && i < W && active[size_t(i)])
                views.runs[size_t(side * 2 + h.slot)][size_t(i)].push_back(h);
        };
        splat_side(paths[side], side_row(in, side, W), g.za(), g.zb(), send, stats);
    }
    for (int i = 0; i < W; ++i) {
        if (!active[size_t(i)]) continue;
        views.merge(i, hits[size_t(i)]);
        finish_sorted_ray(hits[size_t(i)], 0,
                          paths[0].columns_in_frame(i) + paths[1].columns_in_frame(i), stats);
    }
}

}  // namespace multirig
