// The exact geometry of cast rays in one blend interval (design.md 3.1-3.3), for one camera.
//
// Interval m joins rig m ("side 0", near) to rig m+1 ("side 1", far) over depths [za, zb).
// Everything happens in a slice (X, z); rays are named by their pixel coordinate s = i + 0.5 and
// eye e. Units: X, z in scene units; s, columns, delta, parallax in pixels.
//
// The two facts this class is built on (design.md 3.1; derived in docs/ray-shapes.md):
//  - the depth z(t) along a cast ray is one monotone cubic for every ray, row and eye, so t(z) is
//    one function per blend;
//  - for fixed t, X^e(s, t) = (s - cx) z(t)/f + e G(t): affine in s with slope z(t)/f for both
//    eyes. Hence the column of ray s in rig k's camera e at depth z is s + delta_k^e(z), with
//    delta_k^e(z) = e (p_k(z) - p_c(z)) / 2 and p_c(z) = -2 f G(t(z)) / z the composite's
//    parallax: a shift that depends on depth alone.
//
// Outside [za, zb] the functions continue with the straight rays (delta of the near rig is 0 before
// za, of the far rig 0 after zb), so callers may evaluate them at the interval's ends safely.
//
// Shared decisions: taps, tap_crossings and weight are THE functions the engines' decisions rest
// on (through engines/slice_path.h and blend/view_weights.h), so that all engines take
// bit-identical hits. column_of, ray_of, ray_crossings and column_crossings are the nearest rule
// per column and per ray (tests use them as oracles).
// All are pure functions of their arguments and of the constructor's inputs.
//
// Immutable after construction; all members are const and thread-safe to call concurrently.
#pragma once

#include <array>
#include <climits>
#include <vector>

#include "multirig/blend/blend_settings.h"
#include "multirig/deep/deep_sample_rules.h"
#include "multirig/stereo/camera.h"

namespace multirig {

class BlendGeometry {
public:
    /// ray_of's answer when no ray exists (mathematically impossible; outside [0, W) anyway).
    static constexpr int kNoRay = INT_MIN;

    /// `spec` must be valid (validate_blends); violations are asserted, not reported.
    BlendGeometry(const Camera& camera, const Rig& near, const Rig& far, const BlendSettings& spec);

    double za() const { return za_; }
    double zb() const { return zb_; }
    /// Hard shape: the depth where the ray switches rigs, (za + zb)/2. Others: zb.
    double switch_depth() const { return zmid_; }
    const BlendSettings& spec() const { return spec_; }
    const Camera& camera() const { return camera_; }
    /// side 0: the near rig (m), side 1: the far rig (m+1).
    const Rig& rig(int side) const { return side == 0 ? near_ : far_; }

    /// z(t) for t in [0, 1]: Bernstein cubic with control values za, za + l1 D, zb - l2 D, zb
    /// (linear and hard: za + t D). Identical for every ray, row and eye; strictly increasing.
    double z_at(double t) const;
    /// Inverse of z_at on [za, zb] (clamped outside): a table per blend plus safeguarded Newton
    /// steps; |z_at(t_at(z)) - z| <= 1e-9 * zb.
    double t_at(double z) const;

    /// X(t) of the curve of ray s of eye e (z is z_at(t)). Hard: rig m's ray while
    /// z_at(t) < switch_depth(), rig m+1's from there.
    double x_at(Eye e, double s, double t) const;
    /// Values whose convex hull contains X (resp. z) of the sub-curve t in [t0, t1] (t0 < t1):
    /// the de Casteljau control values of the sub-curve for linear and bezier (end values are
    /// exact: [0] = X(t0), [3] = X(t1)); hard, where X jumps at the switch: X(t0), the near and the
    /// far ray's X at the switch, X(t1) (the ends repeated when the switch is not in the range).
    std::array<double, 4> sub_curve_x(Eye e, double s, double t0, double t1) const;
    std::array<double, 4> sub_curve_z(double t0, double t1) const;

    /// delta_k^e(z), k = side: ray s lies in column coordinate s + delta(side, e, z) of that rig's
    /// camera e at depth z (closed form through t_at, no table). delta(0, e, z) == 0 exactly for
    /// z <= za, delta(1, e, z) == 0 exactly for z >= zb. delta(side, Left, z) = -delta(side, Right, z).
    double delta(int side, Eye e, double z) const;
    /// d delta / dz (pixels per scene unit).
    double delta_slope(int side, Eye e, double z) const;

    /// The deep-pixel column that ray s takes in rig `side`'s camera e at depth z:
    /// floor(s + delta(side, e, z)), evaluated as floor(s) + floor((s - floor(s)) + delta) so
    /// that rays a whole number of pixels apart get columns exactly as far apart (no column is
    /// skipped by rounding). May be outside [0, W) (the caller drops it: frame edge).
    int column_of(int side, Eye e, double s, double z) const;
    /// The ray i (s = i + 0.5) that takes column c of rig `side` at depth z: the unique i with
    /// column_of(side, e, i + 0.5, z) == c, exactly: i = c - floor(0.5 + delta) (the same as
    /// ceil(c - 0.5 - delta) in exact arithmetic). kNoRay never happens (kept for the contract;
    /// asserted). May be outside [0, W): the caller drops it.
    int ray_of(int side, Eye e, int c, double z) const;

    /// The taps of a cast ray in rig `side`'s camera e at depth z (design.md 3.6): ray i reads
    /// column i + n with slot weight 1 - f (slot 0) and, with linear taps, column i + n + 1 with
    /// slot weight f (slot 1). Linear: n = floor(delta + kTapSnap), f = delta - n, set to 0 below
    /// kTapSnap (a delta within 1e-9 of an integer snaps to it, so identical rigs stay exact);
    /// nearest (and hard): n = floor(0.5 + delta) (= column_of(side, e, 0.5, z) - 0), f = 0.
    struct Taps {
        int n = 0;
        double f = 0.0;
    };
    static constexpr double kTapSnap = 1e-9;
    Taps taps(int side, Eye e, double z) const;
    /// taps(0, e, z) and taps(1, e, z) at once (the composite parallax evaluated once): the same
    /// values, bit for bit.
    std::array<Taps, 2> taps_both(Eye e, double z) const;
    /// 2 with linear taps (BlendSettings::linear_taps), else 1: the slots each ray reads per side.
    int slots() const { return linear_taps_ ? 2 : 1; }
    /// Depths in (z0, z1) where taps(side, e, .).n changes, ascending (for nearest taps the same
    /// as ray_crossings; for linear the depths where delta + kTapSnap crosses an integer). The
    /// engines' shared crossings (engines/slice_path.h).
    void tap_crossings(int side, Eye e, double z0, double z1, std::vector<double>& out) const;

    /// Depths in the open range (z0, z1) where column_of(side, e, s, .) changes, ascending:
    /// the depths where s + delta crosses an integer (|s + delta - n| <= 1e-6 there; found by
    /// bracketing on monotone pieces of delta + safeguarded Newton, relative depth tolerance
    /// 1e-12), and for the hard shape also switch_depth() when the column jumps there. Between
    /// consecutive returned depths column_of is constant. Appends to `out` (cleared first).
    /// Each returned depth is one "explicit intersection test" of the march engine.
    void column_crossings(int side, Eye e, double s, double z0, double z1,
                          std::vector<double>& out) const;
    /// Depths in (z0, z1) where ray_of(side, e, c, .) changes for any c (c - 0.5 - delta crosses
    /// an integer; hard: plus the switch where the column jumps), ascending: the same depths for
    /// every column c, and equal to column_crossings of every ray s = i + 0.5 (tap_crossings
    /// for nearest taps).
    void ray_crossings(int side, Eye e, double z0, double z1, std::vector<double>& out) const;

    /// Blend weight of rig `side` at depth z (design.md 3.3, the text, not the paper's swapped
    /// formulas): u = clamp((z - za)/(zb - za), 0, 1), w_1 = u (smooth: u^2 (3 - 2u)), w_0 = 1 - w_1.
    /// Hard: w_0 = 1 before switch_depth(), 0 from it; w_1 = 1 - w_0.
    double weight(int side, double z) const;
    /// Weight of a hit [z0, z1) with alpha `alpha` (z0 <= z1, clamped into [za, zb]): for a point
    /// sample (z0 == z1) weight(side, z0); for a volume piece the mean of weight(side, z) over the
    /// piece's opacity (volume_opacity_moments: the medium is homogeneous), so that mixing the
    /// rigs' pieces with it is the depth-continuous mix of their views: rig k's piece adds
    /// T_k * int w_k dalpha, whatever the pieces' lengths. (The weight at the piece's middle
    /// over-weights the back of the piece, where less opacity is: on fog seen through a 40-unit
    /// piece of one rig and short pieces of the other that lost 0.07 of alpha; docs/quality.md.)
    /// weight(0, ...) + weight(1, ...) == 1 for the same piece, as for points.
    double weight(int side, double z0, double z1, float alpha) const;
    /// The same from the piece's opacity in double with its optical depth (no logarithm: the
    /// compositor's hot path, split_volume with tau).
    double weight(int side, double z0, double z1, const PieceOpacity& piece) const;
    /// The u of weight(side, z), clamp((z - za)/(zb - za), 0, 1): what a volume piece's weight
    /// reads of its two ends.
    double blend_u(double z) const;
    /// weight(side, z0, z1, piece) with u0 = blend_u(z0) and u1 = blend_u(z1) given, bit for bit
    /// the same (the compositor keeps them per tap-path segment: two divisions less a piece). A
    /// point (z0 == z1) and the hard shape do not read them.
    double weight(int side, double z0, double z1, const PieceOpacity& piece, double u0,
                  double u1) const;
    /// Parallax x_R - x_L of the composite at depth z (pixels): (b^L(t) - b^R(t)) / a(t) =
    /// -2 f G(t(z)) / z inside (za, zb); p_near(z) for z <= za, p_far(z) for z >= zb (hard:
    /// p_near before switch_depth(), p_far from it).
    double composite_parallax(double z) const;
    /// d p_c / dz (one-sided from the inside at za and zb; hard: the straight rigs' slopes).
    double composite_parallax_slope(double z) const;
    /// Depths in (za, zb) where d p_c / dz == 0, ascending (roots of a quartic, isolated exactly).
    const std::vector<double>& parallax_extrema() const { return pc_extrema_; }

private:
    Taps taps_of_delta(double d) const;
    double G_at(double t) const;
    double dG_dt(double t) const;
    double dz_dt(double t) const;
    void crossings(int side, Eye e, double offset, double z0, double z1,
                   std::vector<double>& out) const;

    Camera camera_;
    Rig near_, far_;
    BlendSettings spec_;
    bool linear_taps_ = false;
    double za_ = 0, zb_ = 0, zmid_ = 0;
    bool curved_ = false;            // z(t) cubic (bezier unless l1 = l2 = 1/3); else linear in t
    std::array<double, 4> zc_{};     // control values of z(t)
    std::array<double, 4> gc_{};     // control values of G(t) (linear: gc_[0], gc_[3] used)
    std::vector<double> t_table_;    // t at uniformly spaced z in [za, zb]
    std::array<std::vector<double>, 2> delta_breaks_;  // per side: interior monotone breaks
    std::vector<double> pc_extrema_;
};

}  // namespace multirig
