#include "multirig/engines/engine_splat.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <vector>

#include "multirig/engines/slice_path.h"

namespace multirig {

namespace {

// A ray's hits of one side through one slot, as they come out of the side's columns.
struct Run {
    const CastRayHit* next = nullptr;
    const CastRayHit* end = nullptr;
    int16_t slot = 0;  // the run's hits are stored as slot 0; this is the slot they are taken by

    bool empty() const { return next == end; }
    CastRayHit head() const {
        CastRayHit h = *next;
        h.slot = slot;
        return h;
    }
};

// Whether run a's head comes before run b's (a first at a tie; an empty run comes last).
bool head_first(const Run& a, const Run& b) {
    if (a.empty()) return false;
    return b.empty() || !canonical_less(b.head(), a.head());
}

// The pieces each ray takes through slot 0 of each side: ray i's slot-1 hits are ray i + 1's
// slot-0 pieces taken through slot 1 (take_slots), so each piece is kept once and a ray's list is
// a merge of four runs: (side 0, ray i), (side 0, ray i + 1), (side 1, ray i), (side 1, ray i + 1).
// A piece's run comes out of the side's columns in canonical order when the columns are walked the
// way the side's tap shift moves with depth (each column's samples are in depth order), so the
// merge replaces a sort (10% of a dense blend's frame); a run that is not sorted (the shift turns
// back inside the blend, volumes of one pixel overlap) is sorted first.
struct SlotZeroPieces {
    std::array<std::vector<std::vector<CastRayHit>>, 2> side;  // [side][ray 0..W]

    void begin(int width) {
        for (auto& rays : side) {
            rays.resize(size_t(width) + 1);  // ray W's pieces are ray W - 1's slot-1 hits
            for (auto& ray : rays) ray.clear();
        }
    }
    void sort_runs() {
        const CanonicalLess less;
        for (auto& rays : side)
            for (auto& run : rays)
                if (!std::is_sorted(run.begin(), run.end(), less))
                    std::sort(run.begin(), run.end(), less);
    }
    Run run(int s, int ray, int16_t slot) const {
        const std::vector<CastRayHit>& r = side[size_t(s)][size_t(ray)];
        return {r.data(), r.data() + r.size(), slot};
    }
    // Ray i's hits through `slots` slots, in canonical order without duplicates, into `out`;
    // returns how many are volume pieces.
    uint64_t merge(int i, int slots, std::vector<CastRayHit>& out) const {
        Run runs[4] = {run(0, i, 0), run(1, i, 0), {}, {}};
        if (slots > 1) {
            runs[2] = run(0, i + 1, 1);
            runs[3] = run(1, i + 1, 1);
        }
        size_t total = 0;
        for (const Run& r : runs) total += size_t(r.end - r.next);
        // Reserved, not resized: resizing would first zero every hit (fog's engine 4% faster).
        out.clear();
        out.reserve(total);
        // A two-level tournament: the better of each side's two runs, then of the two sides.
        Run* best[2];
        for (int s = 0; s < 2; ++s)
            best[s] = head_first(runs[s], runs[s + 2]) ? &runs[s] : &runs[s + 2];
        uint64_t volumes = 0;
        for (size_t k = 0; k < total; ++k) {
            const int s = head_first(*best[0], *best[1]) ? 0 : 1;
            const CastRayHit h = best[s]->head();
            ++best[s]->next;
            best[s] = head_first(runs[s], runs[s + 2]) ? &runs[s] : &runs[s + 2];
            // A sample found twice (from the two segments meeting at a bound) is kept once, as
            // finish_ray does.
            if (!out.empty() && out.back() == h) continue;
            out.push_back(h);
            volumes += h.is_point() ? 0 : 1;
        }
        return volumes;
    }
};

// Sends every sample of one side's row that meets the blend to its ray (the shared rules); `send`
// drops rays outside [0, W] and slot-1 hits (SlotZeroPieces). Columns
// are walked the way the side's tap shift moves with depth: right to left where it decreases.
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
        const float* end =
            std::lower_bound(first, last, zb, [](float v, double x) { return v < x; });
        const float* begin =
            volumes ? first
                    : std::lower_bound(first, end, za, [](float v, double x) { return v < x; });
        for (const float* s = begin; s != end; ++s) {
            const uint64_t sample = uint64_t(s - Z);
            const bool met = row.depths.is_volume(sample)
                                 ? take_volume(P, c, sample, *s, row.depths.back(sample), send)
                                 : take_point(P, c, sample, *s, send);
            stats.samples_tested += met ? 1 : 0;
        }
    }
}

// Splats both sides' rows of the slice into the thread's SlotZeroPieces (reused by its slices: no
// allocation per row), its runs sorted.
const SlotZeroPieces& splat_slice(const BlendGeometry& g, const SliceInputs& in,
                                  const SlicePaths& paths, EngineStats& stats) {
    const int W = g.camera().width;
    thread_local SlotZeroPieces pieces;
    pieces.begin(W);
    for (int side = 0; side < 2; ++side) {
        auto& rays = pieces.side[size_t(side)];
        // Every ray's pieces are kept, also those only inactive rays read: filtering them cost
        // more instructions than it saved on fog and castle (callgrind, 0.3-1%).
        auto send = [&](int i, const CastRayHit& h) {
            if (h.slot == 0 && i >= 0 && i <= W) rays[size_t(i)].push_back(h);
        };
        splat_side(paths[side], side_row(in, side, W), g.za(), g.zb(), send, stats);
    }
    pieces.sort_runs();
    return pieces;
}

// Active ray i's hits, merged from the splatted pieces into `ray`, and counted.
void take_ray(const SlotZeroPieces& pieces, const SlicePaths& paths, int i, int slots,
              std::vector<CastRayHit>& ray, EngineStats& stats) {
    const uint64_t volumes = pieces.merge(i, slots, ray);
    stats.hits += ray.size();
    stats.volume_hits += volumes;
    stats.add_ray(0, paths[0].columns_in_frame(i) + paths[1].columns_in_frame(i));
}

}  // namespace

void SplatEngine::slice_hits(const BlendGeometry& g, const SliceInputs& in,
                             const std::vector<char>& active,
                             std::vector<std::vector<CastRayHit>>& hits, EngineStats& stats) const {
    if (!begin_slice(g, active, hits)) return;
    const SlicePaths paths(g, in);
    const SlotZeroPieces& pieces = splat_slice(g, in, paths, stats);
    for (int i = 0; i < g.camera().width; ++i)
        if (active[size_t(i)]) take_ray(pieces, paths, i, g.slots(), hits[size_t(i)], stats);
}

void SplatEngine::slice_rays(const BlendGeometry& g, const SliceInputs& in,
                             const std::vector<char>& active,
                             std::vector<std::vector<CastRayHit>>& work, RayBlockSink& sink,
                             EngineStats& stats) const {
    // A block's lists (about 1.2 kB a ray on fog) stay in cache until the sink reads them, where
    // a whole row's (1.5 MB) were written out and read back (fog's engine 18% faster).
    constexpr int kBlock = 8;
    const int W = g.camera().width;
    assert(int(active.size()) == W);
    if (std::none_of(active.begin(), active.end(), [](char a) { return a != 0; })) return;
    const SlicePaths paths(g, in);
    const SlotZeroPieces& pieces = splat_slice(g, in, paths, stats);
    work.resize(kBlock);
    for (int first = 0; first < W; first += kBlock) {
        const int count = std::min(kBlock, W - first);
        bool any = false;
        for (int k = 0; k < count; ++k) {
            std::vector<CastRayHit>& ray = work[size_t(k)];
            ray.clear();
            if (!active[size_t(first + k)]) continue;
            take_ray(pieces, paths, first + k, g.slots(), ray, stats);
            any = true;
        }
        if (any) sink.rays(first, count, work.data());
    }
}

}  // namespace multirig
