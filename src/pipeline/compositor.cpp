#include "multirig/pipeline/compositor.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <numeric>

#include "multirig/base/error.h"
#include "multirig/base/json.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/blend/view_mix.h"
#include "multirig/blend/view_weights.h"
#include "multirig/deep/channel_union.h"
#include "multirig/deep/deep_sample_rules.h"
#include "multirig/deep/flatten.h"

namespace multirig {

namespace {

using Inputs = std::vector<std::array<const DeepRows*, 2>>;
using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();

double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string input_name(const std::vector<Rig>& rigs, size_t k, int eye) {
    return "rig '" + rigs[k].name + "' " + to_string(eye_at(eye));
}

// ---- channel layout: where each input's channels go in the output ---------------------------

struct ChannelMap {
    std::vector<std::pair<int, int>> colour;  // (input channel, output colour index)
    std::vector<std::pair<int, int>> ids;     // (input channel, output id index)
    int z = -1, zback = -1, alpha = -1;
};

struct Layout {
    std::vector<ChannelSpec> colours;  // colour channels, output order
    ChannelSpec alpha{"A", SampleType::Half};
    std::vector<ChannelSpec> ids;
    std::vector<std::array<ChannelMap, 2>> maps;  // [rig][eye]
};

Layout make_layout(const std::vector<Rig>& rigs, const Inputs& inputs) {
    if (inputs.size() != rigs.size())
        throw Error("compositor", "got " + std::to_string(inputs.size()) + " inputs for " +
                                      std::to_string(rigs.size()) + " rigs");
    Layout L;
    L.maps.resize(inputs.size());
    bool alpha_float = false;
    std::vector<ChannelSpec> all;  // every channel: the union's one rule (channel_union.h)
    for (size_t k = 0; k < inputs.size(); ++k)
        for (int e = 0; e < 2; ++e) {
            const DeepRows* r = inputs[k][size_t(e)];
            if (!r) throw Error("compositor", input_name(rigs, k, e) + ": no input rows");
            ChannelMap& m = L.maps[k][size_t(e)];
            m.z = r->z_channel();
            m.zback = r->zback_channel();
            m.alpha = r->alpha_channel();
            if (m.z < 0) throw Error(input_name(rigs, k, e), "deep input has no Z channel");
            if (m.alpha < 0) throw Error(input_name(rigs, k, e), "deep input has no A channel");
            if (r->channels[size_t(m.alpha)].spec.type == SampleType::Float) alpha_float = true;
            const std::string where = input_name(rigs, k, e);
            for (const DeepChannel& c : r->channels)
                add_to_channel_union(all, c.spec, where, "an earlier input");
            for (int c : r->colour_channels())
                m.colour.push_back({c, add_to_channel_union(L.colours, r->channels[size_t(c)].spec,
                                                            where, "an earlier input")});
            for (size_t c = 0; c < r->channels.size(); ++c)
                if (r->channels[c].is_uint())
                    m.ids.push_back({int(c), add_to_channel_union(L.ids, r->channels[c].spec, where,
                                                                  "an earlier input")});
        }
    if (alpha_float) L.alpha.type = SampleType::Float;
    return L;
}

std::vector<ChannelSpec> flat_channels(const Layout& L, bool parallax) {
    std::vector<ChannelSpec> out = L.colours;
    out.push_back(L.alpha);
    out.push_back({"Z", SampleType::Float});
    if (parallax) out.push_back({"parallax", SampleType::Float});
    return out;
}

std::vector<ChannelSpec> deep_channels(const Layout& L) {
    std::vector<ChannelSpec> out = L.colours;
    out.push_back(L.alpha);
    out.push_back({"Z", SampleType::Float});
    out.push_back({"ZBack", SampleType::Float});
    out.insert(out.end(), L.ids.begin(), L.ids.end());
    return out;
}

void check_inputs_cover(const std::vector<Rig>& rigs, const Inputs& inputs, Bounds need) {
    for (size_t k = 0; k < inputs.size(); ++k)
        for (int e = 0; e < 2; ++e) {
            const DeepRows& r = *inputs[k][size_t(e)];
            if (r.region.intersect(need) != need)
                throw Error(input_name(rigs, k, e), "input rows " + r.region.to_string() +
                                                        " do not cover " + need.to_string());
            if (!r.sorted)
                throw Error(input_name(rigs, k, e), "input rows are not sorted by (Z, ZBack)");
        }
}

// ---- one row and eye: front segment, blends (hits -> weights -> mix), segments behind ---------

// What every ray of one row and eye reads; immutable during the row.
struct EyeRow {
    const Compositor& comp;
    const Layout& layout;
    const Inputs& inputs;
    int y;
    int eye;  // eye_index
    int width;
    int colours;
    bool deep;

    const DeepRows& rows(size_t rig) const { return *inputs[rig][size_t(eye)]; }
    const ChannelMap& map(size_t rig) const { return layout.maps[rig][size_t(eye)]; }
};

// What a blend hit takes from its piece alone (not from the ray). Ray i's slot-1 hits of a side
// are ray i + 1's slot-0 hits, in the same (canonical) order, so each piece is split, coloured
// and its views found once: the first ray keeps them in `for_next`, the second reads them in
// order.
struct PieceMemo {
    uint64_t sample = 0;
    float z0 = 0.0f, z1 = 0.0f;
    SamplePiece piece;
    PieceViews views;
    size_t segment = 0;  // of its side's tap path, at the piece's middle (TapSteps)
};

// A piece and its colour (output channels, scaled like its alpha; 0 where its rig has none).
struct PieceRef {
    const PieceMemo* piece = nullptr;
    const float* colour = nullptr;
};

struct PieceMemos {
    // Pieces in order. The buffers only grow: pieces are not constructed again for every ray
    // (1.4% of fog's instructions).
    struct Pieces {
        std::vector<PieceMemo> pieces;  // the first `size` are this ray's (find_piece sets all)
        std::vector<float> colours;     // at least size x colours
        size_t size = 0;

        void clear() { size = 0; }
        // Room for `n` more pieces.
        void make_room(size_t n, size_t colour_count) {
            const size_t end = size + n;
            if (pieces.size() < end) pieces.resize(end);
            if (colours.size() < end * colour_count) colours.resize(end * colour_count);
        }
        float* colour_of(size_t k, size_t colour_count) {
            return colours.data() + colour_count * k;
        }
    };
    Pieces from_previous, for_next;
    size_t next_read = 0;
    size_t colours = 0;

    void forget() {
        from_previous.clear();
        for_next.clear();
        next_read = 0;
    }
    void next_ray() {
        std::swap(from_previous, for_next);
        for_next.clear();
        next_read = 0;
    }
    // The previous ray's piece of slot-0 hit `h`, or none.
    PieceRef find(const CastRayHit& h) {
        if (next_read == from_previous.size) return {};
        const PieceMemo& p = from_previous.pieces[next_read];
        if (p.sample != h.sample || p.z0 != h.z0 || p.z1 != h.z1) return {};
        return {&p, from_previous.colour_of(next_read++, colours)};
    }
};

// A rig's samples in this row and eye, as the per-sample loops read them (the straight
// segments' clipping, a blend side's pieces): its channels looked up once, not per sample.
struct RigSamples {
    const DeepRows* rows = nullptr;
    SampleDepths depths;
    const float* alpha = nullptr;
    std::vector<std::pair<const float*, int>> colour;  // (input values, output colour index)
    // The rig's channels are the output's three, in order: colour_of writes them out (the loop
    // over `colour` was most of a piece's colour instructions, callgrind).
    std::array<const float*, 3> rgb{};
    bool is_rgb = false;
    int32_t rig = -1;

    void bind(const EyeRow& r, size_t k) {
        rows = &r.rows(k);
        const ChannelMap& map = r.map(k);
        depths = rows->depths(map.z, map.zback);
        alpha = rows->channels[size_t(map.alpha)].values.data();
        colour.clear();
        for (auto [ic, oc] : map.colour)
            colour.push_back({rows->channels[size_t(ic)].values.data(), oc});
        is_rgb = r.colours == 3 && colour.size() == 3;
        for (size_t c = 0; c < colour.size() && is_rgb; ++c) {
            is_rgb = colour[c].second == int(c);
            rgb[c] = colour[c].first;
        }
        rig = int32_t(k);
    }
    // Whether colour_of writes every output channel.
    bool fills(size_t colours) const { return colour.size() == colours; }
    // Sample k's colour scaled by `scale` into its output channels of `out` (the others are left
    // as they are).
    void colour_of(uint64_t k, float scale, float* out) const {
        if (is_rgb) {
            out[0] = rgb[0][k] * scale;
            out[1] = rgb[1][k] * scale;
            out[2] = rgb[2][k] * scale;
            return;
        }
        for (auto [values, oc] : colour) out[oc] = values[k] * scale;
    }
    // Sample k (Z < hi) clipped to [lo, hi) into `s` and its colour into `c` (colour_of); false
    // when nothing of it lies in the range.
    bool clip(uint64_t k, double lo, double hi, RaySample& s, float* c) const {
        const double z = depths.z[k];
        const double zb = depths.back(k);
        s.rig = rig;
        s.sample = k;
        SamplePiece piece{alpha[k], 1.0f};
        if (zb > z) {  // volume
            const double z0 = std::max(z, lo), z1 = std::min(zb, hi);
            if (!(z0 < z1)) return false;
            s.z = float(z0);
            s.zback = float(z1);
            if (z0 > z || z1 < zb) piece = split_volume(alpha[k], (z1 - z0) / (zb - z));
        } else {
            if (!(z >= lo)) return false;
            s.z = s.zback = float(z);
        }
        s.alpha = piece.alpha;
        colour_of(k, piece.colour_scale, c);
        return true;
    }
    // Whether a volume among samples [first, last) is clipped at its front by lo: its piece may
    // then belong behind a point sample at lo, so the pixel's pieces need sorting.
    bool front_clipped(uint64_t first, uint64_t last, double lo, double hi) const {
        if (!depths.zback) return false;
        for (uint64_t k = first; k < last; ++k) {
            const double z = depths.z[k], zb = depths.zback[k];
            if (z >= hi) break;  // sorted by Z
            if (zb > z && lo > z && std::min(zb, hi) > lo) return true;
        }
        return false;
    }
};

// One side of the current blend, as find_piece reads it for every piece: its samples (bound
// once per row, eye and blend) and its tap path.
struct BlendSide {
    RigSamples samples;
    const SlicePath* path = nullptr;
    size_t segment = 0;  // the segment of the side's last piece: the next one lies near it
};

// A ray's hits are weighed in hit batches of this many: their pieces are found a batch at a time
// (find_batch_pieces).
constexpr size_t kHitBatch = 16;

// A piece found in this hit batch: where it goes, and its sample's split (plan_split), taken in
// steps so that the batch's expm1 calls run one after another.
struct NewPiece {
    const CastRayHit* hit = nullptr;
    PieceMemo* memo = nullptr;
    float* colour = nullptr;
    bool volume = false;
    SplitPlan split;
    double e = 0.0;  // split_exponential(split), for a volume piece
};

// Per-row work buffers (one set per row task, reused by later rows).
struct RayWork {
    std::vector<OverAccumulator> acc;
    std::vector<RaySamples> deep;     // composited samples per ray (deep output)
    std::vector<char> active;         // rays handed to the current blend's engine
    std::vector<char> reached;        // rays active for the first blend
    std::vector<double> blend_alpha;  // sum of blend contributions' alpha per ray
    std::vector<int16_t> source;      // the stage that took the ray's alpha to 0.5 (EyeRows)
    std::vector<std::vector<CastRayHit>> hits;
    std::vector<float> known_until[2];  // per side of the current blend (visibility)
    RowKnowledge knowledge;
    std::vector<char> knows_blend;  // knowledge.knows_blend
    // Per side of the current blend: optical_depth of the row's samples, from sample tau_first.
    std::vector<double> tau[2];
    uint64_t tau_first[2] = {0, 0};
    BlendSide sides[2];          // of the current blend
    PieceMemos memo[2];          // per side of the current blend
    PieceMemos::Pieces ray_own;  // the current batch's slot-0 pieces the previous ray lacked
    std::array<PieceRef, kHitBatch> pieces;  // the current batch's hits' pieces (find_batch_pieces)
    // The current batch's new pieces: kept here, as a local array they were zeroed for every
    // batch (1.5% of fog's frame).
    std::array<NewPiece, kHitBatch> fresh;
    IntervalMixer mixer;
    RigSamples segment_rig;             // the rig of the straight segment being composited
    RaySamples segment;                 // a straight segment's pixel, when its pieces need sorting
    std::vector<float> segment_colour;  // a straight segment's sample in output channels
    std::vector<uint32_t> order;
    double engine_seconds = 0;

    RaySamples* deep_of(const EyeRow& r, int i) { return r.deep ? &deep[size_t(i)] : nullptr; }
    // The optical depth of hit h's sample (optical_depths).
    double tau_of(const CastRayHit& h) const {
        return tau[h.side][size_t(h.sample - tau_first[h.side])];
    }
};

void begin_eye(const EyeRow& r, RayWork& w) {
    const size_t W = size_t(r.width);
    w.acc.resize(W);
    w.active.assign(W, 0);
    w.blend_alpha.assign(W, 0.0);
    w.source.assign(W, -1);
    if (r.deep) w.deep.resize(W);
    for (size_t i = 0; i < W; ++i) {
        w.acc[i].reset(r.colours);
        w.blend_alpha[i] = 0.0;
        if (r.deep) w.deep[i].reset(r.colours);
    }
    w.engine_seconds = 0;
}

// Composites `s` onto the ray's accumulator (and its deep samples); false once it is opaque.
bool composite_sample(OverAccumulator& acc, RaySamples* deep, const RaySample& s, const float* c) {
    if (!acc.add(s, c)) return false;
    if (deep) {
        const size_t o = deep->push(s);
        std::copy(c, c + deep->colours, deep->colour_of(o));
    }
    return true;
}

// The samples of pixel p clipped to [lo, hi), into `out` in file order.
void clip_segment(const RigSamples& src, size_t p, int colours, double lo, double hi,
                  RaySamples& out) {
    out.reset(colours);
    for (uint64_t k = src.rows->offsets[p]; k < src.rows->offsets[p + 1]; ++k) {
        if (src.depths.z[k] >= hi) break;  // sorted by Z
        RaySample s;
        const size_t o = out.push(s);
        if (src.clip(k, lo, hi, out.samples[o], out.colour_of(o))) continue;
        out.samples.pop_back();
        out.colour.resize(out.colour.size() - size_t(colours));
    }
}

// Indices 0..n-1 of `samples`, stably sorted by (Z, ZBack) when `sort` (a straight segment's
// pixel, a deep output pixel). Most are short and nearly in order: an insertion sort (stable)
// orders them without the buffer std::stable_sort allocates for every call (1.8% of fog's
// instructions); std::stable_sort still takes the long ones, where insertion is quadratic.
void depth_order(const RaySamples& samples, bool sort, std::vector<uint32_t>& order) {
    constexpr size_t kInsertionSortMax = 32;
    order.resize(samples.size());
    std::iota(order.begin(), order.end(), 0u);
    if (!sort) return;
    const auto before = [&](uint32_t a, uint32_t b) {
        const RaySample &sa = samples.samples[a], &sb = samples.samples[b];
        return sa.z != sb.z ? sa.z < sb.z : sa.zback < sb.zback;
    };
    if (order.size() > kInsertionSortMax) {
        std::stable_sort(order.begin(), order.end(), before);
        return;
    }
    for (size_t k = 1; k < order.size(); ++k) {
        const uint32_t q = order[k];
        size_t j = k;
        for (; j > 0 && before(q, order[j - 1]); --j) order[j] = order[j - 1];
        order[j] = q;
    }
}

// A straight segment: every ray takes its own pixel of rig `rig` in [lo, hi), composited in
// (Z, ZBack) order of the clipped pieces, which is the file order unless a volume's front is
// clipped to lo: that can move it behind a point sample at lo, which then comes first (OpenEXR:
// a point at a volume's front goes first).
void composite_segment(const EyeRow& r, RayWork& w, size_t rig, double lo, double hi) {
    RigSamples& src = w.segment_rig;
    src.bind(r, rig);
    const DeepRows& rows = *src.rows;
    w.segment_colour.assign(size_t(r.colours), 0.0f);  // the channels the rig lacks stay 0
    for (int i = 0; i < r.width; ++i) {
        OverAccumulator& acc = w.acc[size_t(i)];
        if (acc.opaque() || !rows.region.contains(i, r.y)) continue;
        const size_t p = rows.pixel_index(i, r.y);
        const uint64_t first = rows.offsets[p], last = rows.offsets[p + 1];
        RaySamples* deep = w.deep_of(r, i);
        if (!src.front_clipped(first, last, lo, hi)) {
            float* c = w.segment_colour.data();
            for (uint64_t k = first; k < last && src.depths.z[k] < hi; ++k) {
                RaySample s;
                if (src.clip(k, lo, hi, s, c) && !composite_sample(acc, deep, s, c)) break;
            }
            continue;
        }
        clip_segment(src, p, r.colours, lo, hi, w.segment);
        depth_order(w.segment, true, w.order);
        for (uint32_t q : w.order)
            if (!composite_sample(acc, deep, w.segment.samples[q], w.segment.colour_of(q))) break;
    }
}

// Rays still transparent at blend m's start; those go to its engine. Returns how many.
uint64_t mark_active(const EyeRow& r, RayWork& w) {
    uint64_t count = 0;
    for (int i = 0; i < r.width; ++i) {
        w.active[size_t(i)] = !w.acc[size_t(i)].opaque();
        count += w.active[size_t(i)] ? 1 : 0;
    }
    return count;
}

// Blend m's two sides for this row and eye (BlendSide).
void blend_sides(const EyeRow& r, size_t m, RayWork& w) {
    for (int side = 0; side < 2; ++side) {
        BlendSide& s = w.sides[side];
        s.samples.bind(r, m + size_t(side));
        s.path = &r.comp.path(int(m), eye_at(r.eye), side);
        s.segment = 0;
    }
}

// The optical depth of every volume sample of blend m's two sides in this row (columns [0, W)),
// once: each of the sample's pieces then splits and weighs without a logarithm.
void optical_depths(const EyeRow& r, size_t m, RayWork& w) {
    if (r.width <= 0) return;
    for (int side = 0; side < 2; ++side) {
        const DeepRows& rows = r.rows(m + size_t(side));
        const SampleDepths& d = w.sides[side].samples.depths;
        const float* A = w.sides[side].samples.alpha;
        const uint64_t first = rows.first_sample(0, r.y);
        const uint64_t end = rows.offsets[rows.pixel_index(r.width - 1, r.y) + 1];
        std::vector<double>& tau = w.tau[side];
        tau.resize(size_t(end - first));
        for (uint64_t k = first; k < end; ++k)
            tau[size_t(k - first)] = d.is_volume(k) ? optical_depth(A[k]) : 0.0;
        w.tau_first[side] = first;
    }
}

// What the columns of blend m's two sides know in this row (visibility; view_weights.h).
// Also which rays no weight can reweight (rays_knowing_blend), after blend_sides.
void know_views(const EyeRow& r, size_t m, RayWork& w) {
    w.knowledge = RowKnowledge{};
    w.knowledge.width = r.width;
    if (r.comp.blends()[m].view_visibility())
        for (int side = 0; side < 2; ++side) {
            known_until_row(r.rows(m + size_t(side)), r.y, r.width, w.known_until[side]);
            w.knowledge.known_until[side] = w.known_until[side].data();
        }
    const SlicePath &near = *w.sides[0].path, &far = *w.sides[1].path;
    const int shifts[2][2] = {{near.min_shift(), near.max_shift()},
                              {far.min_shift(), far.max_shift()}};
    rays_knowing_blend(w.knowledge, shifts, near.slots(), float(r.comp.geometry(int(m)).zb()),
                       r.width, w.knows_blend);
    w.knowledge.knows_blend = w.knows_blend.data();
}

// The first step of P's tap shift after segment `from`, up to segment `to`: +1, -1 or 0.
int first_tap_step(const SlicePath& P, size_t from, size_t to) {
    for (size_t j = from; j < to; ++j) {
        const int d = P.segment_shift(j + 1) - P.segment_shift(j);
        if (d != 0) return d > 0 ? 1 : -1;
    }
    return 0;
}

// Follows each side's tap path along one ray's hits (depth order) from za: the step of a hit is
// the first step of its side's shift since that side's previous hit (view_mix.h, tap_step).
struct TapSteps {
    const SlicePath* paths[2];
    size_t segment[2] = {0, 0};

    // `at`: the segment of the hit's middle depth.
    int16_t step(const CastRayHit& h, size_t at) {
        const SlicePath& P = *paths[h.side];
        if (P.slots() < 2) return 0;
        const size_t j = std::max(at, segment[h.side]);
        const int s = first_tap_step(P, segment[h.side], j);
        segment[h.side] = j;
        return int16_t(s);
    }
};

// The first step of hit h's piece: its sample's split planned (volume pieces).
void plan_piece(const RayWork& w, NewPiece& p) {
    const CastRayHit& h = *p.hit;
    const BlendSide& side = w.sides[h.side];
    const double z = side.samples.depths.z[h.sample];
    const double zb = side.samples.depths.back(h.sample);
    p.volume = zb > z;
    if (p.volume)
        p.split = plan_split(side.samples.alpha[h.sample], w.tau_of(h),
                             (double(h.z1) - double(h.z0)) / (zb - z));
}

// The piece of hit p.hit of ray i (blend m), planned (plan_piece, with p.e set for a volume
// piece): the sample split by OpenEXR's rule (volume pieces) and its views (piece_views), into
// p.memo, its colour into p.colour.
void find_piece(const EyeRow& r, size_t m, int i, const NewPiece& p, RayWork& w) {
    const CastRayHit& h = *p.hit;
    BlendSide& side = w.sides[h.side];
    const float a = side.samples.alpha[h.sample];
    PieceMemo& out = *p.memo;
    out.sample = h.sample;
    out.z0 = h.z0;
    out.z1 = h.z1;
    out.piece = SamplePiece{a, 1.0f};
    PieceOpacity opacity{double(a), 0.0};  // a point's weight needs its alpha alone
    if (p.volume) out.piece = finish_split(a, w.tau_of(h), p.split, p.e, opacity);
    const Eye eye = eye_at(r.eye);
    const BlendGeometry& g = r.comp.geometry(int(m));
    const SlicePath& P = *side.path;
    const double middle = piece_middle(h);
    out.segment = side.segment = P.segment_near(middle, side.segment);
    const std::vector<double>& b = P.bounds();
    const bool whole = h.z0 == float(b[out.segment]) && h.z1 == float(b[out.segment + 1]);
    const int shift = h.column - i - h.slot;
    if (whole) {
        const Compositor::SegmentViews& s = r.comp.segment_views(int(m), eye, h.side)[out.segment];
        out.views = piece_views(g, h, shift, opacity, s.taps, s.u0, s.u1);
    } else {
        out.views = piece_views(g, h, shift, opacity, g.taps_both(eye, middle));
    }
    side.samples.colour_of(h.sample, out.piece.colour_scale, p.colour);  // others stay 0
}

// The pieces of hits [first, last) of ray i (blend m, at most kHitBatch) into w.pieces: the
// previous ray's where it found them (PieceMemos), else found here; slot-1 pieces are kept for the
// next ray. The new pieces are found before the batch is weighed and mixed, and in steps over the
// batch (plan_piece, split_exponential, find_piece): each split's long chain of dependent
// operations (a division, expm1, a division) then overlaps the other pieces' instead of the
// mixer's (fog's compositing 3% faster for the batch, interleaved best of 8, and 9% more for the
// steps: commit 607ea5b).
void find_batch_pieces(const EyeRow& r, size_t m, int i, const CastRayHit* first,
                       const CastRayHit* last, RayWork& w) {
    const size_t n = size_t(last - first), nc = size_t(r.colours);
    assert(n <= kHitBatch);
    // Room for the whole batch in each list a new piece may go to: the pieces are then placed in
    // one pass over the hits, not counted first.
    w.ray_own.clear();
    w.ray_own.make_room(n, nc);
    for (auto& memo : w.memo) memo.for_next.make_room(n, nc);
    const bool filled[2] = {w.sides[0].samples.fills(nc), w.sides[1].samples.fills(nc)};
    std::array<NewPiece, kHitBatch>& fresh = w.fresh;
    size_t count = 0;
    for (size_t k = 0; k < n; ++k) {
        const CastRayHit& h = first[k];
        if (h.slot == 0 && (w.pieces[k] = w.memo[h.side].find(h)).piece) continue;
        PieceMemos::Pieces& to = h.slot == 0 ? w.ray_own : w.memo[h.side].for_next;
        const size_t at = to.size++;
        NewPiece& p = fresh[count++];
        PieceMemo* memo = &to.pieces[at];
        float* colour = to.colour_of(at, nc);
        if (!filled[h.side]) std::fill_n(colour, nc, 0.0f);  // the channels its rig lacks
        p.hit = &h;
        p.memo = memo;
        p.colour = colour;
        plan_piece(w, p);
        // From the registers: read back from p, the two stores could not be forwarded to one
        // load (a stall of 7% of this function, perf).
        w.pieces[k] = {memo, colour};
    }
    for (size_t k = 0; k < count; ++k)
        if (fresh[k].volume) fresh[k].e = split_exponential(fresh[k].split);
    for (size_t k = 0; k < count; ++k) find_piece(r, m, i, fresh[k], w);
}

// Weights: hit `h` of ray i, of piece `p`, as a sample, weighted by hit_weight (view_weights.h),
// with its slot and tap step for the mix.
// `reweighted` counts the hits hit_weight reweighted; `knows_blend` is
// w.knowledge.ray_knows_blend(i).
RaySample weigh_hit(const EyeRow& r, size_t m, int i, bool knows_blend, const CastRayHit& h,
                    const PieceMemo& p, TapSteps& steps, RayWork& w, uint64_t& reweighted) {
    const HitWeight hw =
        hit_weight(r.comp.geometry(int(m)), i, knows_blend, h, p.views, w.knowledge);
    reweighted += hw.reweighted ? 1 : 0;
    RaySample rs;
    rs.z = h.z0;
    rs.zback = h.z1;
    rs.alpha = p.piece.alpha;
    rs.side = h.side;
    rs.slot = h.slot;
    rs.tap_step = steps.step(h, p.segment);
    rs.weight = hw.weight;
    rs.rig = int32_t(m + size_t(h.side));
    rs.sample = h.sample;
    return rs;
}

// Weights: ray i's hits of blend m weighed in order and handed with their colours to
// `take(sample, colour)` until it returns false. The hits' pieces are found a batch ahead
// (find_batch_pieces): a ray that stops has found at most a batch's pieces it does not use.
template <class Take>
void weigh_ray_hits(const EyeRow& r, size_t m, int i, const std::vector<CastRayHit>& hits,
                    RayWork& w, CompositeStats& st, Take&& take) {
    // The statistics are counted in registers: incrementing hits_slot[h.slot] in memory chained
    // every hit's increment to the last one's store (a tenth of the ray loop in the profile).
    // Each hit's slot is counted where it is weighed, the hits after a stop afterwards.
    uint64_t slot1 = 0, reweighted = 0;
    const Eye eye = eye_at(r.eye);
    TapSteps steps{{&r.comp.path(int(m), eye, 0), &r.comp.path(int(m), eye, 1)}};
    for (auto& memo : w.memo) memo.next_ray();
    const bool knows_blend = w.knowledge.ray_knows_blend(i);
    // The index of the hit after the last one weighed.
    auto weigh_until_stopped = [&]() -> size_t {
        for (size_t first = 0; first < hits.size(); first += kHitBatch) {
            const size_t last = std::min(hits.size(), first + kHitBatch);
            find_batch_pieces(r, m, i, hits.data() + first, hits.data() + last, w);
            for (size_t k = first; k < last; ++k) {
                const CastRayHit& h = hits[k];
                assert(h.slot == 0 || h.slot == 1);
                slot1 += size_t(h.slot);
                const PieceRef ref = w.pieces[k - first];
                if (!take(weigh_hit(r, m, i, knows_blend, h, *ref.piece, steps, w, reweighted),
                          ref.colour))
                    return k + 1;
            }
        }
        return hits.size();
    };
    for (size_t k = weigh_until_stopped(); k < hits.size(); ++k) {
        assert(hits[k].slot == 0 || hits[k].slot == 1);
        slot1 += size_t(hits[k].slot);
    }
    st.hits_slot[0] += hits.size() - slot1;
    st.hits_slot[1] += slot1;
    st.hits_reweighted += reweighted;
}

// Weights, mixing and compositing of ray i's hits of blend m, one hit at a time. Each equivalent
// sample of the mix (view_mix.h) is composited as soon as it is complete, and the ray stops once
// it is opaque (what lies behind would be ignored by "over": skipping it changes no output; the
// statistics of weighing, hits_reweighted, count only the hits weighed). For flat output in mix
// mode the equivalent samples are not needed: the interval's totals are composited behind the
// front segment (design.md 3.3), the samples counted, and the ray stops where it would up to a
// rounding (add_to_totals; forming the samples was 6% of fog's instructions).
void composite_ray_hits(const EyeRow& r, size_t m, int i, const std::vector<CastRayHit>& hits,
                        RayWork& w, CompositeStats& st) {
    OverAccumulator& acc = w.acc[size_t(i)];
    IntervalMixer& mixer = w.mixer;
    mixer.reset(r.comp.blends()[m].alpha, r.colours);
    if (!r.deep && r.comp.blends()[m].alpha == AlphaMode::Mix) {
        uint64_t samples = 0;
        weigh_ray_hits(r, m, i, hits, w, st, [&](const RaySample& s, const float* colour) {
            const IntervalMixer::TotalsStep t = mixer.add_to_totals(s, colour, acc);
            samples += t.opens ? 1 : 0;
            if (!acc.has_first && t.shows()) {  // Z: the first visible equivalent sample's
                acc.has_first = true;
                acc.first_z = s.z;
            }
            // The visible depth: where the ray with the interval so far reaches alpha 0.5 (the
            // hit's depth is its equivalent sample's).
            if (!acc.has_half && t.contributes &&
                acc.alpha + (1.0 - acc.alpha) * mixer.totals().alpha >= OverAccumulator::kHalf) {
                acc.has_half = true;
                acc.half_z = s.z;
            }
            return !t.stopped;
        });
        acc.add_interval(mixer.totals(), samples);
    } else {
        RaySamples* deep = w.deep_of(r, i);
        weigh_ray_hits(r, m, i, hits, w, st, [&](const RaySample& s, const float* colour) {
            if (!mixer.add(s, colour)) return true;
            composite_sample(acc, deep, mixer.ready(), mixer.ready_colour());
            return !acc.opaque();
        });
        if (!acc.opaque() && mixer.finish())
            composite_sample(acc, deep, mixer.ready(), mixer.ready_colour());
    }
    w.blend_alpha[size_t(i)] += mixer.totals().alpha;
}

// Hits, then weights, mixing and compositing, ray by ray: the engine hands the active rays' hits
// over a block at a time (Engine::slice_rays), and each ray is composited before the engine forms
// the next block's lists. The engine's time is the call's, less the time spent here.
class BlendRays final : public RayBlockSink {
  public:
    BlendRays(const EyeRow& r, size_t m, RayWork& w, CompositeStats& st)
        : r_(r),
          m_(m),
          w_(w),
          st_(st),
          g_(r.comp.geometry(int(m))),
          visibility_(r.comp.blends()[m].view_visibility()),
          at_end_(depth_views(g_, eye_at(r.eye), g_.zb())) {}

    void rays(int first, int count, const std::vector<CastRayHit>* hits) override {
        const auto t0 = Clock::now();
        for (int k = 0; k < count; ++k) ray(first + k, hits[k]);
        seconds_ += seconds_since(t0);
    }
    double seconds() const { return seconds_; }

  private:
    void ray(int i, const std::vector<CastRayHit>& hits) {
        // A ray reuses the pieces of the ray just before it (PieceMemos), if that one was
        // composited in this call of the engine (the first ray forgets an earlier blend's).
        if (!w_.active[size_t(i)] || i != next_)
            for (auto& memo : w_.memo) memo.forget();
        next_ = i + 1;
        if (!w_.active[size_t(i)]) return;
        composite_ray_hits(r_, m_, i, hits, w_, st_);
        // rays_unknown_at_blend_end (visibility only): at_end_ is the same for every ray.
        if (visibility_ && !w_.acc[size_t(i)].opaque() &&
            !some_view_knows(g_, i, at_end_, w_.knowledge))
            ++st_.rays_unknown_at_blend_end;
    }

    const EyeRow& r_;
    size_t m_;
    RayWork& w_;
    CompositeStats& st_;
    const BlendGeometry& g_;
    bool visibility_;
    DepthViews at_end_;
    int next_ = -1;  // the ray after the last one handed over; none yet
    double seconds_ = 0;
};

void composite_blend(const EyeRow& r, size_t m, RayWork& w, CompositeStats& st) {
    const uint64_t active = mark_active(r, w);
    if (m == 0) {
        st.rays_opaque_before_blend += uint64_t(r.width) - active;
        w.reached = w.active;
    }
    if (active == 0) return;  // every ray opaque before za: no hits, no views to know or weigh
    blend_sides(r, m, w);
    know_views(r, m, w);
    optical_depths(r, m, w);
    for (auto& memo : w.memo) memo.colours = size_t(r.colours);
    const Eye eye = eye_at(r.eye);
    const SliceInputs si{&r.rows(m),
                         &r.rows(m + 1),
                         r.y,
                         eye,
                         {&r.comp.path(int(m), eye, 0), &r.comp.path(int(m), eye, 1)}};
    BlendRays rays(r, m, w, st);
    const auto t0 = Clock::now();
    r.comp.engine().slice_rays(r.comp.geometry(int(m)), si, w.active, w.hits, rays, st.engine);
    w.engine_seconds += seconds_since(t0) - rays.seconds();
}

// The stage `stage` (Compositor::EyeRows::visible_source) for every ray it took to alpha 0.5.
void mark_sources(RayWork& w, int stage) {
    for (size_t i = 0; i < w.source.size(); ++i)
        if (w.source[i] < 0 && w.acc[i].has_half) w.source[i] = int16_t(stage);
}

// Write: the rays' totals into the flat row (colours, A, Z, parallax), their visible parallax,
// depth and source, and the ray statistics.
void write_flat_row(const EyeRow& r, const RayWork& w, Compositor::EyeRows& out,
                    CompositeStats& st) {
    FlatImage& flat = out.flat;
    const size_t row = size_t(r.y - flat.data_window.y0) * size_t(r.width);
    const int nc = r.colours, fa = nc, fz = nc + 1;
    const int fp = r.comp.options().parallax_channel ? nc + 2 : -1;
    const bool blends = !r.comp.blends().empty();
    for (int i = 0; i < r.width; ++i) {
        const OverAccumulator& acc = w.acc[size_t(i)];
        for (int c = 0; c < nc; ++c) flat.at(c, i, r.y) = float(acc.colour[size_t(c)]);
        flat.at(fa, i, r.y) = float(acc.alpha);
        flat.at(fz, i, r.y) = acc.has_first ? acc.first_z : kEmptyDepth;  // as flatten()
        if (fp >= 0)
            flat.at(fp, i, r.y) =
                acc.has_first ? float(r.comp.shot_geometry().parallax_at(acc.first_z)) : 0.0f;
        const size_t v = row + size_t(i);
        out.visible_parallax[v] = acc.has_half
                                      ? float(r.comp.shot_geometry().parallax_at(acc.half_z))
                                      : Compositor::kNotVisible;
        out.visible_depth[v] = acc.has_half ? acc.half_z : Compositor::kNotVisible;
        out.visible_source[v] = w.source[size_t(i)];
        ++st.rays;
        if (blends && w.reached[size_t(i)] && w.blend_alpha[size_t(i)] == 0.0)
            ++st.rays_blend_empty;
        st.samples_composited += acc.taken;
        if (acc.opaque()) ++st.early_exits;
    }
}

// Write: the rays' composited samples as one deep row, each pixel stably sorted by (Z, ZBack);
// id channels are copied from each sample's source.
DeepRows deep_row(const EyeRow& r, RayWork& w, const std::vector<ChannelSpec>& specs) {
    DeepRowsBuilder b(Bounds{0, r.y, r.width, r.y + 1}, specs);
    const int nc = r.colours, dz = nc + 1, dzb = nc + 2, did = nc + 3;
    for (int i = 0; i < r.width; ++i) {
        const RaySamples& d = w.deep[size_t(i)];
        depth_order(d, true, w.order);
        for (uint32_t q : w.order) {
            const RaySample& s = d.samples[q];
            const size_t o = b.add_sample();
            const float* c = d.colour_of(q);
            for (int k = 0; k < nc; ++k) b.set(k, o, c[k]);
            b.set(nc, o, s.alpha);
            b.set(dz, o, s.z);
            b.set(dzb, o, s.zback);
            if (s.rig < 0) continue;
            const DeepRows& src = r.rows(size_t(s.rig));
            for (auto [ic, oc] : r.map(size_t(s.rig)).ids)
                b.set_id(did + oc, o, src.channels[size_t(ic)].ids[s.sample]);
        }
        b.end_pixel();
    }
    return std::move(b).finish();
}

// CompositeStats::rays_lost_behind_blend of blend m, after rig m+1's straight segment: the rays
// still empty whose pixel of rig m+1 holds an opaque sample in front of za_m (its near plane).
// A clipped render's pixel starts at za_m or behind (the comparison is with za_m as a float, as
// depths are stored): one comparison per ray.
void count_lost_behind_blend(const EyeRow& r, size_t m, const RayWork& w, CompositeStats& st) {
    const DeepRows& rows = r.rows(m + 1);
    const ChannelMap& map = r.map(m + 1);
    const float* z = rows.channels[size_t(map.z)].values.data();
    const float* alpha = rows.channels[size_t(map.alpha)].values.data();
    const float near = float(r.comp.blends()[m].start);
    uint64_t lost = 0;
    for (int i = 0; i < r.width; ++i) {
        if (!(w.acc[size_t(i)].alpha < CompositeStats::kLostAlpha) || !rows.region.contains(i, r.y))
            continue;
        const size_t p = rows.pixel_index(i, r.y);
        for (uint64_t k = rows.offsets[p]; k < rows.offsets[p + 1] && z[k] < near; ++k)
            if (alpha[k] >= CompositeStats::kLostAlpha) {
                ++lost;
                break;
            }
    }
    if (st.rays_lost_behind_blend.size() <= m) st.rays_lost_behind_blend.resize(m + 1, 0);
    st.rays_lost_behind_blend[m] += lost;
}

// One row and eye, front to back (design.md 3): front segment, then per blend its hits and the
// straight segment behind it, then the flat row written.
void composite_eye_row(const EyeRow& r, RayWork& w, Compositor::EyeRows& out, CompositeStats& st) {
    const auto t0 = Clock::now();
    const auto& blends = r.comp.blends();
    const size_t nb = blends.size();
    begin_eye(r, w);
    composite_segment(r, w, 0, -kInf, nb ? blends[0].start : kInf);
    mark_sources(w, 0);
    for (size_t m = 0; m < nb; ++m) {
        composite_blend(r, m, w, st);
        mark_sources(w, int(2 * m + 1));
        composite_segment(r, w, m + 1, blends[m].end, m + 1 < nb ? blends[m + 1].start : kInf);
        mark_sources(w, int(2 * m + 2));
        count_lost_behind_blend(r, m, w, st);
    }
    write_flat_row(r, w, out, st);
    st.engine_seconds += w.engine_seconds;
    st.composite_seconds += seconds_since(t0) - w.engine_seconds;
}

DeepRows join_rows(std::vector<DeepRows>& parts, const std::vector<ChannelSpec>& specs,
                   Bounds region) {
    DeepRows out;
    out.region = region;
    out.sorted = true;
    for (const ChannelSpec& s : specs) out.channels.push_back(DeepChannel{s, {}, {}});
    size_t total = 0;
    for (const DeepRows& p : parts) total += p.total_samples();
    out.offsets.reserve(region.area() + 1);
    for (DeepChannel& c : out.channels)
        (c.is_uint() ? c.ids.reserve(total) : c.values.reserve(total));
    for (const DeepRows& p : parts) {
        const uint64_t base = out.offsets.back();
        for (size_t i = 1; i < p.offsets.size(); ++i) out.offsets.push_back(base + p.offsets[i]);
        for (size_t c = 0; c < out.channels.size(); ++c) {
            auto& dst = out.channels[c];
            const auto& src = p.channels[c];
            if (dst.is_uint())
                dst.ids.insert(dst.ids.end(), src.ids.begin(), src.ids.end());
            else
                dst.values.insert(dst.values.end(), src.values.begin(), src.values.end());
        }
    }
    return out;
}

}  // namespace

struct Compositor::WorkPool {
    std::mutex mutex;
    std::vector<std::unique_ptr<RayWork>> idle;

    std::unique_ptr<RayWork> take() {
        const std::lock_guard<std::mutex> lock(mutex);
        if (idle.empty()) return std::make_unique<RayWork>();
        std::unique_ptr<RayWork> w = std::move(idle.back());
        idle.pop_back();
        return w;
    }
    void give(std::unique_ptr<RayWork> w) {
        const std::lock_guard<std::mutex> lock(mutex);
        idle.push_back(std::move(w));
    }
};

Compositor::~Compositor() = default;
Compositor::Compositor(Compositor&&) noexcept = default;
Compositor& Compositor::operator=(Compositor&&) noexcept = default;

Compositor::Compositor(const Camera& camera, std::vector<Rig> rigs,
                       std::vector<BlendSettings> blends, CompositorOptions options,
                       const std::string& where)
    : options_(options) {
    if (rigs.empty()) throw Error(json_path(where, "rigs"), "at least one rig is needed");
    if (rigs.size() > kMaxRigs)
        throw Error(json_path(where, "rigs"), "at most " + std::to_string(kMaxRigs) +
                                                  " rigs, not " + std::to_string(rigs.size()));
    warnings_ = validate_blends(camera, rigs, blends, options_.allow_inconsistent, where);
    shot_ = ShotGeometry(camera, std::move(rigs), std::move(blends));
    for (const BlendGeometry& g : shot_.geometries())
        for (Eye e : {Eye::Left, Eye::Right})
            for (int side = 0; side < 2; ++side) {
                const SlicePath& P = paths_.emplace_back(g, side, e);
                const std::vector<double>& b = P.bounds();
                auto& views = segment_views_.emplace_back();
                for (size_t j = 0; j + 1 < b.size(); ++j) {
                    const double z0 = double(float(b[j])), z1 = double(float(b[j + 1]));
                    views.push_back(
                        {g.taps_both(e, 0.5 * (z0 + z1)), g.blend_u(z0), g.blend_u(z1)});
                }
            }
    engine_ = make_engine(options_.engine, options_.engine_options);
    work_pool_ = std::make_unique<WorkPool>();
}

std::vector<ChannelSpec> Compositor::output_channels(const Inputs& inputs) const {
    return flat_channels(make_layout(rigs(), inputs), options_.parallax_channel);
}

std::vector<ChannelSpec> Compositor::deep_output_channels(const Inputs& inputs) const {
    return deep_channels(make_layout(rigs(), inputs));
}

std::vector<std::string> Compositor::channel_warnings(const Inputs& inputs) const {
    const Layout L = make_layout(rigs(), inputs);
    if (L.ids.empty()) return {};
    std::string names;
    for (const ChannelSpec& c : L.ids) names += (names.empty() ? "" : ", ") + c.name;
    return {"unsigned-int channels (" + names +
            ") are dropped from flat output (kept in deep output)"};
}

void Compositor::composite_rows(const Inputs& inputs, int y0, int y1, std::array<EyeRows, 2>& out,
                                CompositeStats& stats) const {
    const Layout L = make_layout(rigs(), inputs);
    const int W = camera().width;
    const Bounds data{0, y0, W, y1};
    check_inputs_cover(rigs(), inputs, data);
    const std::vector<ChannelSpec> flat_specs = flat_channels(L, options_.parallax_channel);
    const std::vector<ChannelSpec> deep_specs =
        options_.deep_output ? deep_channels(L) : std::vector<ChannelSpec>{};
    for (EyeRows& eye : out) {
        eye.flat = make_flat_image(Bounds{0, 0, W, camera().height}, data, flat_specs);
        eye.deep.reset();
        eye.visible_parallax.assign(data.area(), kNotVisible);
        eye.visible_depth.assign(data.area(), kNotVisible);
        eye.visible_source.assign(data.area(), -1);
    }
    if (y1 <= y0) return;

    // Each row is its own task; its statistics and deep row are joined in row order below.
    std::vector<CompositeStats> row_stats(size_t(y1 - y0));
    std::array<std::vector<DeepRows>, 2> deep_parts;
    if (options_.deep_output)
        for (auto& d : deep_parts) d.resize(size_t(y1 - y0));
    parallel_rows(y0, y1, options_.threads, [&](int y) {
        std::unique_ptr<RayWork> work = work_pool_->take();
        RayWork& w = *work;
        for (int e = 0; e < 2; ++e) {
            const EyeRow r{*this, L, inputs, y, e, W, int(L.colours.size()), options_.deep_output};
            composite_eye_row(r, w, out[size_t(e)], row_stats[size_t(y - y0)]);
            if (r.deep) deep_parts[size_t(e)][size_t(y - y0)] = deep_row(r, w, deep_specs);
        }
        work_pool_->give(std::move(work));
    });
    for (const CompositeStats& rs : row_stats) stats.add(rs);
    if (stats.rays_lost_behind_blend.size() < blends().size())
        stats.rays_lost_behind_blend.resize(blends().size(), 0);
    if (options_.deep_output)
        for (int e = 0; e < 2; ++e)
            out[size_t(e)].deep = join_rows(deep_parts[size_t(e)], deep_specs, data);
}

}  // namespace multirig
