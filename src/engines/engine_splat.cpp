#include "multirig/engines/engine_splat.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <limits>
#include <vector>

#include "multirig/engines/slice_path.h"

namespace multirig {

namespace {

// Every run and merged list ends with this hit, which comes after every real one in depth (a
// hit's z0 is finite: take_point and take_volume keep only hits that start in [za, zb)): the
// merges then take heads without asking which lists are empty.
constexpr float kInf = std::numeric_limits<float>::infinity();
const CastRayHit kEndOfRun{0, 0, 0, 0, kInf, kInf};

// Whether hit b of a later list comes before hit a of an earlier one in both merges (side 1
// against side 0, then slot 1 against slot 0): canonical_less(b, a), since within a list the side
// and slot are fixed and at equal (z0, z1) canonical_less orders by side and then slot (a tie of
// both keeps a, the earlier list's); the column and sample are never compared.
bool later_list_first(const CastRayHit& b, const CastRayHit& a) {
    if (b.z0 != a.z0) return b.z0 < a.z0;
    if (b.z1 != a.z1) return b.z1 < a.z1;
    return b.side < a.side;
}

// The hits of a run or merged list, less its kEndOfRun.
size_t hits_in(const std::vector<CastRayHit>& list) { return list.size() - 1; }

// The pieces each ray takes through slot 0 of each side: ray i's slot-1 hits are ray i + 1's
// slot-0 pieces taken through slot 1 (take_slots), so each piece is kept once and a ray's list is
// a merge of four runs: (side 0, ray i), (side 0, ray i + 1), (side 1, ray i), (side 1, ray i + 1),
// done as the merge of ray i's two sides with ray i + 1's two sides (merge).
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
        both_ray_ = {-1, -1};
    }
    // Sorts the runs that are not sorted, and ends each with kEndOfRun.
    void finish_runs() {
        const CanonicalLess less;
        for (auto& rays : side)
            for (auto& run : rays) {
                if (!std::is_sorted(run.begin(), run.end(), less))
                    std::sort(run.begin(), run.end(), less);
                run.push_back(kEndOfRun);
            }
    }
    // Ray i's hits through `slots` slots, in canonical order without duplicates, into `out`;
    // returns how many are volume pieces. Ray i's slot-0 hits are both_sides(i), its slot-1 hits
    // both_sides(i + 1), which ray i + 1 then takes through slot 0: each merge of two sides is
    // done once (fog's engine at 1 thread 0.74 s -> 0.70 s, against one merge of the four runs).
    // Heads compare by depth and side alone (later_list_first), and a hit is copied whole before
    // its slot is set (a tournament over copies of the heads with their slots set,
    // canonical_less between them, held fog's engine at 1.14 s).
    uint64_t merge(int i, int slots, std::vector<CastRayHit>& out) {
        const std::vector<CastRayHit>& own = both_sides(i);
        const std::vector<CastRayHit>* next = slots > 1 ? &both_sides(i + 1) : nullptr;
        const uint64_t volumes = both_volumes_[size_t(i & 1)] +
                                 (next ? both_volumes_[size_t((i + 1) & 1)] : 0);
        const CastRayHit* a = own.data();
        const CastRayHit* b = next ? next->data() : &kEndOfRun;
        const size_t total = hits_in(own) + (next ? hits_in(*next) : 0);
        // Resized, not cleared: where `out` holds an earlier ray's list (slice_rays' lists of an
        // active ray), only the hits beyond its length are zeroed before they are written
        // (zeroing them all cost fog's engine 4%).
        out.resize(total);
        CastRayHit* o = out.data();
        for (size_t k = 0; k < total; ++k, ++o) {
            // The hit is copied whole and its slot set in place: a copy with its slot changed
            // first was read back whole from the two stores, which the processor cannot forward.
            if (later_list_first(*b, *a)) {
                *o = *b++;
                o->slot = 1;
            } else {
                *o = *a++;
            }
        }
        return volumes;
    }

private:
    // Both sides' slot-0 runs of ray j merged in canonical order, duplicates dropped, ended by
    // kEndOfRun; rays j and j + 1 keep theirs in the two lists by parity.
    std::array<std::vector<CastRayHit>, 2> both_;
    std::array<int, 2> both_ray_ = {-1, -1};
    std::array<uint64_t, 2> both_volumes_ = {0, 0};  // the lists' volume pieces, counted once

    const std::vector<CastRayHit>& both_sides(int j) {
        std::vector<CastRayHit>& out = both_[size_t(j & 1)];
        if (both_ray_[size_t(j & 1)] == j) return out;
        both_ray_[size_t(j & 1)] = j;
        const std::vector<CastRayHit>& r0 = side[0][size_t(j)];
        const std::vector<CastRayHit>& r1 = side[1][size_t(j)];
        const CastRayHit *a = r0.data(), *b = r1.data();
        const size_t total = hits_in(r0) + hits_in(r1);
        // Room for every hit, resized as merge's `out` is, written in place and cut to those
        // kept.
        out.resize(total + 1);
        CastRayHit* const start = out.data();
        CastRayHit* o = start;
        uint64_t volumes = 0;
        for (size_t k = 0; k < total; ++k) {
            const CastRayHit* h = later_list_first(*b, *a) ? b++ : a++;
            // A sample found twice (from the two segments meeting at a bound) is kept once, as
            // finish_ray does.
            if (o != start && o[-1] == *h) continue;
            *o++ = *h;
            volumes += h->is_point() ? 0 : 1;
        }
        *o++ = kEndOfRun;
        out.resize(size_t(o - start));
        both_volumes_[size_t(j & 1)] = volumes;
        return out;
    }
};

// Sends every sample of one side's row that meets the blend to its ray (the shared rules) through
// SendSlotZero. Columns are walked the way the side's tap shift moves with depth: right to left
// where it decreases.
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

// Keeps each slot-0 hit of rays [0, W] in its ray's run (SlotZeroPieces); take_slots hands it no
// slot-1 hits (SlotZeroTake).
struct SendSlotZero {
    static constexpr bool kSlotZeroOnly = true;
    std::vector<std::vector<CastRayHit>>* rays;
    int W;

    void operator()(int i, const CastRayHit& h) const {
        assert(h.slot == 0 && h.z0 < kInf);  // kEndOfRun comes after it
        if (i >= 0 && i <= W) (*rays)[size_t(i)].push_back(h);
    }
};

// Splats both sides' rows of the slice into the thread's SlotZeroPieces (reused by its slices: no
// allocation per row), its runs sorted.
SlotZeroPieces& splat_slice(const BlendGeometry& g, const SliceInputs& in, const SlicePaths& paths,
                            EngineStats& stats) {
    const int W = g.camera().width;
    thread_local SlotZeroPieces pieces;
    pieces.begin(W);
    for (int side = 0; side < 2; ++side) {
        // Every ray's pieces are kept, also those only inactive rays read: filtering them cost
        // more instructions than it saved on fog and castle (callgrind, 0.3-1%).
        SendSlotZero send{&pieces.side[size_t(side)], W};
        splat_side(paths[side], side_row(in, side, W), g.za(), g.zb(), send, stats);
    }
    pieces.finish_runs();
    return pieces;
}

// Active ray i's hits, merged from the splatted pieces into `ray`, and counted.
void take_ray(SlotZeroPieces& pieces, const SlicePaths& paths, int i, int slots,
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
    SlotZeroPieces& pieces = splat_slice(g, in, paths, stats);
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
    SlotZeroPieces& pieces = splat_slice(g, in, paths, stats);
    work.resize(kBlock);
    for (int first = 0; first < W; first += kBlock) {
        const int count = std::min(kBlock, W - first);
        bool any = false;
        for (int k = 0; k < count; ++k) {
            std::vector<CastRayHit>& ray = work[size_t(k)];
            if (!active[size_t(first + k)]) {
                ray.clear();
                continue;
            }
            take_ray(pieces, paths, first + k, g.slots(), ray, stats);
            any = true;
        }
        if (any) sink.rays(first, count, work.data());
    }
}

}  // namespace multirig
