// Weights and view mixing inside a blend interval (design.md 3.3), and front-to-back "over"
// (design.md 3.5). Pure functions over plain data; thread-safe.
//
// Colours are premultiplied by alpha (EXR). A RaySamples holds the samples of one cast ray (or of
// one blend interval of it) with `colours` colour channels each, in the compositor's output
// channel order.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "multirig/blend/blend_settings.h"

namespace multirig {

/// One sample (or depth piece of one) on a cast ray: [z, zback), point when zback == z. For blend
/// hits, `alpha` and the colour are the piece's own values (volume pieces already split by
/// 1 - (1-a)^x), and `side`/`weight` say which rig of the blend and with what weight (after the
/// frame-edge rule). `rig` and `sample` name the source sample (for id channels of deep output).
struct RaySample {
    float z = 0.0f, zback = 0.0f;
    float alpha = 0.0f;
    int16_t side = -1;   ///< 0 near, 1 far rig of the blend; -1 outside a blend
    int16_t slot = 0;    ///< the tap of the blend hit (CastRayHit::slot)
    /// The first step of the side's tap shift n since its previous hit on this ray (from za for
    /// its first): +1, -1 or 0 (mix_blend_interval's slot transmittances follow it).
    int16_t tap_step = 0;
    double weight = 1.0;  // double: w and 1 - w must sum to 1 (identity property)
    int32_t rig = -1;    ///< index of the source rig, -1 when none
    uint64_t sample = 0; ///< sample index in that rig-eye's DeepRows
};

struct RaySamples {
    int colours = 0;
    std::vector<RaySample> samples;
    std::vector<float> colour;  ///< samples.size() * colours, sample-major

    void reset(int colour_count) {
        colours = colour_count;
        samples.clear();
        colour.clear();
    }
    size_t size() const { return samples.size(); }
    /// Appends a sample with all colours 0; returns its index.
    size_t push(const RaySample& s) {
        samples.push_back(s);
        colour.resize(colour.size() + size_t(colours), 0.0f);
        return samples.size() - 1;
    }
    float* colour_of(size_t i) { return colour.data() + i * size_t(colours); }
    const float* colour_of(size_t i) const { return colour.data() + i * size_t(colours); }
};

/// What a blend interval contributed, on its own (before the front segment is applied).
struct IntervalTotals {
    double alpha = 0.0;            ///< the interval's A (mix: sum of dA, <= 1)
    std::vector<double> colour;    ///< the interval's premultiplied C per channel
};

/// Turns one blend interval's hits (depth order: canonical hit order; side, weight, alpha and
/// colour set) into ordinary samples appended to `out` (same `colours`), which composite with
/// plain "over" to the interval's result:
/// - Paper: a' = w*a, c' = w*c, one sample per hit (the paper's f1/f2 with the erratum applied:
///   the weights come from the caller).
/// - Mix: per view transmittance T_{k,slot} (1 at the interval start); a hit of side k, slot q
///   adds dA = w*T_{k,q}*a, dC = w*T_{k,q}*c, then T_{k,q} *= 1 - a. Where the side's tap shift
///   stepped before the hit (tap_step, design.md 3.6) the slot that keeps its column keeps its
///   transmittance and the other starts from it: +1: T_{k,0} <- T_{k,1}; -1: T_{k,1} <- T_{k,0}
///   (after either, both are equal, so further steps change nothing); dA is clamped so that the
///   interval's alpha never exceeds 1 (dC scaled alike). Each contribution becomes a
///   tidy-equivalent sample a_eq = dA / (1 - A_before), c_eq = dC / (1 - A_before), A_before = the
///   interval's alpha so far. Contributions made when A_before is already 1 are dropped.
///   Consecutive hits with the same [z, zback) give one equivalent sample (their contributions
///   summed over the alpha before the first of them), which is exact for "over" and avoids
///   coincident samples.
/// Returns the interval's totals (mix: the sums of dA and dC; paper: the over of the samples).
IntervalTotals mix_blend_interval(AlphaMode mode, const RaySamples& hits, RaySamples& out);

struct OverAccumulator;

/// mix_blend_interval one hit at a time, so that the compositor can composite each equivalent
/// sample as soon as it is complete and stop at the ray's opacity without weighing the hits
/// behind (mix_blend_interval is this over a list: the same arithmetic, bit for bit). An
/// equivalent sample is complete when a hit does not join it, or at finish().
class IntervalMixer {
public:
    /// Starts an interval: transmittances 1, totals 0, no equivalent sample.
    void reset(AlphaMode mode, int colours);
    /// Adds the next hit (canonical order; side, slot, tap_step, weight, alpha set; `colour`
    /// its `colours` values). True when it completed the previous equivalent sample: ready().
    bool add(const RaySample& hit, const float* colour);
    /// Mix mode, for a ray that needs the interval's totals alone (flat output; design.md 3.3:
    /// the interval's (C, A) is composited after the front segment): the same transmittances,
    /// clamp and totals as add(), without forming the equivalent samples. `front` is the ray
    /// before the interval. A contributing hit that starts a new equivalent sample once the ray
    /// with the interval so far is opaque is not added to the totals (stopped: "over" of the
    /// equivalent samples stops there). The test is on the totals in double, where "over" sums
    /// float equivalent samples: a ray within about 1e-7 of the threshold may stop one sample
    /// apart. An interval is mixed with add() or with add_to_totals(), not both (ready() and
    /// finish() mean nothing after add_to_totals).
    struct TotalsStep {
        bool stopped = false;
        bool contributes = false;  // the hit added to the totals
        bool opens = false;        // it starts an equivalent sample (a new depth range)
        double dA = 0.0;           // its alpha contribution
        double group_room = 0.0;   // 1 - the interval's alpha before its equivalent sample
        /// Whether the hit makes its equivalent sample's float alpha non-zero, as add() would:
        /// its depth is the composite's Z when no visible sample came before.
        bool shows() const { return contributes && float(std::min(1.0, dA / group_room)) != 0.0f; }
    };
    TotalsStep add_to_totals(const RaySample& hit, const float* colour,
                             const OverAccumulator& front);
    /// Completes the last equivalent sample: true when there is one (ready()).
    bool finish();
    const RaySample& ready() const { return ready_; }
    const float* ready_colour() const { return ready_colour_.data(); }
    /// The interval's totals over the hits added so far.
    const IntervalTotals& totals() const { return tot_; }

private:
    struct Contribution {
        bool contributes = false;  // false: no weight or no room left; the hit adds nothing
        double room = 0.0;         // 1 - the interval's alpha before the hit
        double dA = 0.0, scale = 0.0;
    };
    inline Contribution contribution(const RaySample& h);  // defined and used in view_mix.cpp
    bool add_paper(const RaySample& h, const float* c);
    bool add_mix(const RaySample& h, const float* c);
    // Opens a new equivalent sample from `h` (alpha and colour 0); true when that completed one.
    bool open(const RaySample& h);
    bool joins(const RaySample& h) const {
        return open_ && group_.z == h.z && group_.zback == h.zback;
    }

    AlphaMode mode_ = AlphaMode::Mix;
    int colours_ = 0;
    double T_[2][2] = {{1.0, 1.0}, {1.0, 1.0}};  // mix: [side][slot]
    IntervalTotals tot_;
    bool open_ = false;
    double group_room_ = 0.0;  // mix: 1 - the interval's alpha before the open sample
    RaySample group_, ready_;
    std::vector<float> group_colour_, ready_colour_;
};

/// Front-to-back "over" with early exit (design.md 3.5): C += (1-A)*c, A += (1-A)*a; once
/// A >= 1 - 1e-6 further samples are ignored. Accumulates in double (why, and why flatten's
/// over_sample stays float: deep/flatten.h).
struct OverAccumulator {
    static constexpr double kOpaque = 1.0 - 1e-6;
    std::vector<double> colour;
    double alpha = 0.0;
    float first_z = 0.0f;       ///< depth of the first sample with non-zero alpha
    bool has_first = false;
    /// Depth of the first sample that takes alpha to 0.5 (the stereo QC's visible depth,
    /// design.md 11); add_interval leaves it to the caller, who knows the interval's samples.
    float half_z = 0.0f;
    bool has_half = false;
    uint64_t taken = 0;         ///< samples composited (not ignored)

    void reset(int colours);
    bool opaque() const { return alpha >= kOpaque; }
    static constexpr double kHalf = 0.5;
    /// Records `z` as half_z when alpha has reached kHalf and none is recorded yet.
    void note_half(float z) {
        if (!has_half && alpha >= kHalf) {
            has_half = true;
            half_z = z;
        }
    }
    /// Composites one sample; returns false (and does nothing) when already opaque.
    bool add(const RaySample& s, const float* sample_colour);
    /// Composites an interval's totals behind what is composited so far, as its equivalent samples
    /// would (`samples` of them): C += (1-A)*C_interval, A += (1-A)*A_interval.
    void add_interval(const IntervalTotals& interval, uint64_t samples);
    /// Composites every sample of `samples` in order (stops at opacity); returns samples taken.
    size_t add_all(const RaySamples& samples);
};

}  // namespace multirig
