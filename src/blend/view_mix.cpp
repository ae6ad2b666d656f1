#include "multirig/blend/view_mix.h"

#include <algorithm>
#include <cassert>
#include <cstdint>

namespace multirig {

namespace {

// total[j] += scale * c[j] for the n channels. n is known only at run time, and the loop's own
// instructions were most of a hit's colour work; RGB, the common case, is written out with the
// same arithmetic per channel (fog: 17 fewer instructions a hit, callgrind).
[[gnu::always_inline]] inline void add_scaled(double* total, const float* c, double scale, int n) {
    if (n == 3) {
        total[0] += scale * c[0];
        total[1] += scale * c[1];
        total[2] += scale * c[2];
        return;
    }
    for (int j = 0; j < n; ++j) total[j] += scale * c[j];
}

}  // namespace

void IntervalMixer::reset(AlphaMode mode, int colours) {
    mode_ = mode;
    colours_ = colours;
    T_[0][0] = T_[0][1] = T_[1][0] = T_[1][1] = 1.0;
    tot_.alpha = 0.0;
    tot_.colour.assign(size_t(colours), 0.0);
    open_ = false;
    group_room_ = 0.0;
    group_colour_.resize(size_t(colours));
    ready_colour_.resize(size_t(colours));
}

bool IntervalMixer::open(const RaySample& h) {
    const bool completed = open_;
    if (completed) {
        ready_ = group_;
        ready_colour_.swap(group_colour_);
    }
    group_ = h;
    group_.alpha = 0.0f;
    std::fill(group_colour_.begin(), group_colour_.end(), 0.0f);
    open_ = true;
    return completed;
}

bool IntervalMixer::finish() {
    if (!open_) return false;
    ready_ = group_;
    ready_colour_.swap(group_colour_);
    open_ = false;
    return true;
}

bool IntervalMixer::add(const RaySample& h, const float* c) {
    return mode_ == AlphaMode::Paper ? add_paper(h, c) : add_mix(h, c);
}

// The mix's arithmetic of one hit, shared by add_mix and add_to_totals: the view's transmittance
// (after the side's tap step) gives f = w * T, then T *= 1 - a; dA = f * a, clamped to the room
// the interval has left (dC scaled alike).
// Inlined into its two callers: as a call it was 6% of fog's frame, its result passed through
// memory.
[[gnu::always_inline]] inline IntervalMixer::Contribution IntervalMixer::contribution(
    const RaySample& h) {
    assert(h.side == 0 || h.side == 1);
    assert(h.slot == 0 || h.slot == 1);
    double* Tk = T_[h.side];
    if (h.tap_step > 0) Tk[0] = Tk[1];
    if (h.tap_step < 0) Tk[1] = Tk[0];
    const double a = std::clamp(double(h.alpha), 0.0, 1.0);
    const double f = double(h.weight) * Tk[h.slot];
    Tk[h.slot] *= 1.0 - a;
    Contribution k;
    k.room = 1.0 - tot_.alpha;
    if (f == 0.0 || k.room <= 0.0) return k;
    k.contributes = true;
    k.dA = f * a;
    k.scale = f;
    if (k.dA > k.room) {  // clamp: the interval's alpha never exceeds 1
        k.scale *= k.room / k.dA;
        k.dA = k.room;
    }
    return k;
}

// Paper mode: a' = w*a, c' = w*c, one sample per hit. Hits with the same depth range (both rigs'
// samples of one surface) are folded into one sample by "over" in hit order, so that the deep
// output (made tidy, where coincident samples merge by OpenEXR's rule, which is not "over")
// flattens like the flat output.
bool IntervalMixer::add_paper(const RaySample& h, const float* c) {
    const double w = h.weight;
    const float a = float(w * h.alpha);
    const double t = 1.0 - tot_.alpha;
    for (int k = 0; k < colours_; ++k) tot_.colour[size_t(k)] += t * w * c[k];
    tot_.alpha += t * a;
    if (joins(h)) {
        const float keep = 1.0f - group_.alpha;
        for (int k = 0; k < colours_; ++k) group_colour_[size_t(k)] += keep * float(w * c[k]);
        group_.alpha += keep * a;
        return false;
    }
    const bool completed = open(h);
    group_.alpha = a;
    for (int k = 0; k < colours_; ++k) group_colour_[size_t(k)] = float(w * c[k]);
    return completed;
}

// Mix mode: one transmittance per view (side, slot), contributions as equivalent samples.
// Contributions of hits with the same depth range (both rigs' samples of one surface at one
// depth, coincident input samples) go into one equivalent sample, relative to the interval's alpha
// before the group: exact for "over", and keeps the deep output free of coincident samples (tidy).
bool IntervalMixer::add_mix(const RaySample& h, const float* c) {
    const Contribution k = contribution(h);
    if (!k.contributes) return false;
    bool completed = false;
    if (!joins(h)) {
        completed = open(h);
        group_room_ = k.room;
    }
    const double group_room = group_room_;
    group_.alpha = float(std::min(1.0, double(group_.alpha) + k.dA / group_room));
    // Plain pointers: the stores would otherwise make the loop reload the vectors' buffers.
    double* total = tot_.colour.data();
    float* group = group_colour_.data();
    for (int j = 0; j < colours_; ++j) {
        const double dC = k.scale * c[j];
        total[j] += dC;
        group[j] = float(double(group[j]) + dC / group_room);
    }
    tot_.alpha += k.dA;
    return completed;
}

IntervalMixer::TotalsStep IntervalMixer::add_to_totals(const RaySample& h, const float* c,
                                                       const OverAccumulator& front) {
    assert(mode_ == AlphaMode::Mix);
    const Contribution k = contribution(h);
    if (!k.contributes) return {};
    const bool opens = !joins(h);
    // Where add() would open a new equivalent sample (completing the last), "over" of the
    // equivalent samples stops if the ray is opaque by then.
    if (opens && front.alpha + (1.0 - front.alpha) * tot_.alpha >= OverAccumulator::kOpaque)
        return {.stopped = true};
    if (opens) {
        open_ = true;
        group_.z = h.z;
        group_.zback = h.zback;
        group_room_ = k.room;
    }
    add_scaled(tot_.colour.data(), c, k.scale, colours_);
    tot_.alpha += k.dA;
    return {.contributes = true, .opens = opens, .dA = k.dA, .group_room = group_room_};
}

IntervalTotals mix_blend_interval(AlphaMode mode, const RaySamples& hits, RaySamples& out) {
    assert(out.colours == hits.colours);
    IntervalMixer mixer;
    mixer.reset(mode, hits.colours);
    auto emit = [&] {
        const size_t o = out.push(mixer.ready());
        std::copy(mixer.ready_colour(), mixer.ready_colour() + hits.colours, out.colour_of(o));
    };
    for (size_t i = 0; i < hits.size(); ++i)
        if (mixer.add(hits.samples[i], hits.colour_of(i))) emit();
    if (mixer.finish()) emit();
    return mixer.totals();
}

void OverAccumulator::reset(int colours) {
    colour.assign(size_t(colours), 0.0);
    alpha = 0.0;
    first_z = 0.0f;
    has_first = false;
    half_z = 0.0f;
    has_half = false;
    taken = 0;
}

bool OverAccumulator::add(const RaySample& s, const float* c) {
    if (opaque()) return false;
    const double t = 1.0 - alpha;
    for (size_t k = 0; k < colour.size(); ++k) colour[k] += t * c[k];
    alpha += t * s.alpha;
    if (!has_first && s.alpha != 0.0f) {
        has_first = true;
        first_z = s.z;
    }
    note_half(s.z);
    ++taken;
    return true;
}

void OverAccumulator::add_interval(const IntervalTotals& interval, uint64_t samples) {
    const double t = 1.0 - alpha;
    for (size_t k = 0; k < colour.size(); ++k) colour[k] += t * interval.colour[k];
    alpha += t * interval.alpha;
    taken += samples;
}

size_t OverAccumulator::add_all(const RaySamples& samples) {
    size_t n = 0;
    for (size_t i = 0; i < samples.size(); ++i) {
        if (!add(samples.samples[i], samples.colour_of(i))) break;
        ++n;
    }
    return n;
}

}  // namespace multirig
