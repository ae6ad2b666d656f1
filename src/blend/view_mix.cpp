#include "multirig/blend/view_mix.h"

#include <algorithm>
#include <cassert>
#include <cstdint>

namespace multirig {

namespace {

// Paper mode: a' = w*a, c' = w*c, one sample per hit.
void mix_paper(const RaySamples& hits, RaySamples& out, IntervalTotals& tot) {
    const int nc = hits.colours;
    // Hits with the same depth range (both rigs' samples of one surface) are folded into one
    // sample by "over" in hit order, so that the deep output (made tidy, where coincident
    // samples merge by OpenEXR's rule, which is not "over") flattens like the flat output.
    const size_t first_out = out.size();
    for (size_t i = 0; i < hits.size(); ++i) {
        const RaySample& h = hits.samples[i];
        const double w = h.weight;
        const float a = float(w * h.alpha);
        const float* c = hits.colour_of(i);
        const double t = 1.0 - tot.alpha;
        for (int k = 0; k < nc; ++k) tot.colour[size_t(k)] += t * w * c[k];
        tot.alpha += t * a;
        const size_t last = out.size() - 1;
        if (out.size() > first_out && out.samples[last].z == h.z &&
            out.samples[last].zback == h.zback) {
            float* oc = out.colour_of(last);
            const float keep = 1.0f - out.samples[last].alpha;
            for (int k = 0; k < nc; ++k) oc[k] += keep * float(w * c[k]);
            out.samples[last].alpha += keep * a;
            continue;
        }
        RaySample s = h;
        s.alpha = a;
        const size_t o = out.push(s);
        float* oc = out.colour_of(o);
        for (int k = 0; k < nc; ++k) oc[k] = float(w * c[k]);
    }
}

// Mix mode: one transmittance per view (side, slot), contributions as equivalent samples.
void mix_views(const RaySamples& hits, RaySamples& out, IntervalTotals& tot) {
    const int nc = hits.colours;
    double T[2][2] = {{1.0, 1.0}, {1.0, 1.0}};  // [side][slot]
    // Contributions of hits with the same depth range (both rigs' samples of one surface at one
    // depth, coincident input samples) go into one equivalent sample, relative to the interval's
    // alpha before the group: exact for "over", and keeps the deep output free of coincident
    // samples (tidy).
    size_t group = SIZE_MAX;  // index in `out` of the current group's sample
    double group_room = 0.0;
    for (size_t i = 0; i < hits.size(); ++i) {
        const RaySample& h = hits.samples[i];
        assert(h.side == 0 || h.side == 1);
        assert(h.slot == 0 || h.slot == 1);
        double* Tk = T[h.side];
        if (h.tap_step > 0) Tk[0] = Tk[1];
        if (h.tap_step < 0) Tk[1] = Tk[0];
        const double a = std::clamp(double(h.alpha), 0.0, 1.0);
        const double f = double(h.weight) * Tk[h.slot];
        Tk[h.slot] *= 1.0 - a;
        const double room = 1.0 - tot.alpha;
        if (f == 0.0 || room <= 0.0) continue;
        double dA = f * a;
        double scale = f;
        if (dA > room) {  // clamp: the interval's alpha never exceeds 1
            scale *= room / dA;
            dA = room;
        }
        const bool joins = group != SIZE_MAX && out.samples[group].z == h.z &&
                           out.samples[group].zback == h.zback;
        if (!joins) {
            RaySample s = h;
            s.alpha = 0.0f;
            group = out.push(s);
            group_room = room;
        }
        RaySample& s = out.samples[group];
        s.alpha = float(std::min(1.0, double(s.alpha) + dA / group_room));
        const float* c = hits.colour_of(i);
        float* oc = out.colour_of(group);
        for (int k = 0; k < nc; ++k) {
            const double dC = scale * c[k];
            tot.colour[size_t(k)] += dC;
            oc[k] = float(double(oc[k]) + dC / group_room);
        }
        tot.alpha += dA;
    }
}

}  // namespace

IntervalTotals mix_blend_interval(AlphaMode mode, const RaySamples& hits, RaySamples& out) {
    assert(out.colours == hits.colours);
    IntervalTotals tot;
    tot.colour.assign(size_t(hits.colours), 0.0);
    if (mode == AlphaMode::Paper)
        mix_paper(hits, out, tot);
    else
        mix_views(hits, out, tot);
    return tot;
}

void OverAccumulator::reset(int colours) {
    colour.assign(size_t(colours), 0.0);
    alpha = 0.0;
    first_z = 0.0f;
    has_first = false;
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
    ++taken;
    return true;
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
