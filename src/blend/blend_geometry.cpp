#include "multirig/blend/blend_geometry.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "multirig/deep/deep_sample_rules.h"

namespace multirig {

namespace {

// The z(t) inverse table: uniform in z, refined by safeguarded Newton steps.
constexpr int kTableIntervals = 256;

double bernstein(const std::array<double, 4>& c, double t) {
    double u = 1 - t;
    return u * u * u * c[0] + 3 * u * u * t * c[1] + 3 * u * t * t * c[2] + t * t * t * c[3];
}

double bernstein_dt(const std::array<double, 4>& c, double t) {
    double u = 1 - t;
    return 3 * (u * u * (c[1] - c[0]) + 2 * u * t * (c[2] - c[1]) + t * t * (c[3] - c[2]));
}

// Blossom of a cubic Bernstein polynomial: the sub-curve on [t0, t1] has control values
// b(t0,t0,t0), b(t0,t0,t1), b(t0,t1,t1), b(t1,t1,t1) (de Casteljau with mixed parameters).
double blossom(const std::array<double, 4>& c, double u1, double u2, double u3) {
    double a[3], b[2];
    for (int i = 0; i < 3; ++i) a[i] = (1 - u1) * c[i] + u1 * c[i + 1];
    for (int i = 0; i < 2; ++i) b[i] = (1 - u2) * a[i] + u2 * a[i + 1];
    return (1 - u3) * b[0] + u3 * b[1];
}

std::array<double, 4> sub_bezier(const std::array<double, 4>& c, double t0, double t1) {
    return {blossom(c, t0, t0, t0), blossom(c, t0, t0, t1), blossom(c, t0, t1, t1),
            blossom(c, t1, t1, t1)};
}

// Power-basis polynomials on [0, 1], coefficient i of t^i.
using Poly = std::vector<double>;

Poly power_basis(const std::array<double, 4>& c) {
    return {c[0], 3 * (c[1] - c[0]), 3 * (c[2] - 2 * c[1] + c[0]), c[3] - 3 * c[2] + 3 * c[1] - c[0]};
}

Poly derivative(const Poly& p) {
    Poly d;
    for (size_t i = 1; i < p.size(); ++i) d.push_back(double(i) * p[i]);
    return d;
}

Poly multiply(const Poly& a, const Poly& b) {
    if (a.empty() || b.empty()) return {};
    Poly r(a.size() + b.size() - 1, 0.0);
    for (size_t i = 0; i < a.size(); ++i)
        for (size_t j = 0; j < b.size(); ++j) r[i + j] += a[i] * b[j];
    return r;
}

Poly add(Poly a, const Poly& b, double scale) {
    if (a.size() < b.size()) a.resize(b.size(), 0.0);
    for (size_t i = 0; i < b.size(); ++i) a[i] += scale * b[i];
    return a;
}

double evaluate(const Poly& p, double t) {
    double v = 0;
    for (size_t i = p.size(); i-- > 0;) v = v * t + p[i];
    return v;
}

// Roots of p in the open interval (0, 1), ascending. The roots of p' split [0, 1] into pieces on
// which p is monotone; each piece with a sign change holds exactly one root, found by bisection.
// Exact isolation (no sampling) so that no extremum of the low-degree polynomials we need is lost.
std::vector<double> roots_in_unit(Poly p) {
    double scale = 0;
    for (double v : p) scale = std::max(scale, std::abs(v));
    while (!p.empty() && std::abs(p.back()) <= 1e-14 * scale) p.pop_back();
    if (p.size() <= 1) return {};
    std::vector<double> knots{0.0};
    for (double r : roots_in_unit(derivative(p))) knots.push_back(r);
    knots.push_back(1.0);
    std::vector<double> roots;
    for (size_t k = 0; k + 1 < knots.size(); ++k) {
        double lo = knots[k], hi = knots[k + 1];
        double flo = evaluate(p, lo), fhi = evaluate(p, hi);
        if (flo == 0 || fhi == 0 || (flo < 0) == (fhi < 0)) continue;
        for (int it = 0; it < 80 && hi - lo > 1e-16; ++it) {
            double mid = 0.5 * (lo + hi);
            double fm = evaluate(p, mid);
            if ((fm < 0) == (flo < 0)) {
                lo = mid;
                flo = fm;
            } else {
                hi = mid;
            }
        }
        double r = 0.5 * (lo + hi);
        if (r > 0 && r < 1) roots.push_back(r);
    }
    return roots;
}

// Which formula a depth uses: the near rig's straight ray, the blend curve, the far rig's ray.
enum Branch { kNear, kCurve, kFar };

}  // namespace

BlendGeometry::BlendGeometry(const Camera& camera, const Rig& near, const Rig& far,
                             const BlendSettings& spec)
    : camera_(camera),
      near_(near),
      far_(far),
      spec_(spec),
      linear_taps_(spec.linear_taps()),
      za_(spec.start),
      zb_(spec.end) {
    assert(za_ > 0 && za_ < zb_);
    assert(spec.shape != RayShape::Bezier || (spec.tension > 0 && spec.tension <= 1));
    assert(spec.shape != RayShape::Bezier || spec.ratio > 0);
    const double f = camera.focal_px, D = zb_ - za_;
    zmid_ = spec.shape == RayShape::Hard ? 0.5 * (za_ + zb_) : zb_;
    const double l1 = spec.tension * spec.ratio / (1 + spec.ratio);
    const double l2 = spec.tension / (1 + spec.ratio);
    // z(t) is linear when l1 = l2 = 1/3 (the default tension 2/3 and ratio 1): t(z) needs no
    // Newton steps then (they cost 6% of a dense blend's compositing: commit b7d0eef).
    curved_ = spec.shape == RayShape::Bezier &&
              !(std::abs(l1 - 1.0 / 3) <= 1e-12 && std::abs(l2 - 1.0 / 3) <= 1e-12);

    // G's control values (docs/ray-shapes.md): the ray of rig k is
    // X = (s - cx) z/f + e (b_k/2 - h_k z/(2f)), so the s-independent part per eye is e*gamma.
    const double g0 = near.interaxial / 2 - near.hit_px * za_ / (2 * f);
    const double g3 = far.interaxial / 2 - far.hit_px * zb_ / (2 * f);
    // Degree-elevated straight segments where a control polygon is straight, so that one
    // Bernstein evaluator serves all shapes.
    zc_ = curved_ ? std::array<double, 4>{za_, za_ + l1 * D, zb_ - l2 * D, zb_}
                  : std::array<double, 4>{za_, za_ + D / 3, zb_ - D / 3, zb_};
    if (spec.shape == RayShape::Bezier)
        gc_ = {g0, g0 - near.hit_px * l1 * D / (2 * f), g3 + far.hit_px * l2 * D / (2 * f), g3};
    else
        gc_ = {g0, g0 + (g3 - g0) / 3, g3 - (g3 - g0) / 3, g3};

    if (curved_) {
        t_table_.resize(kTableIntervals + 1);
        t_table_[0] = 0;
        t_table_[kTableIntervals] = 1;
        for (int j = 1; j < kTableIntervals; ++j) {
            double target = za_ + D * j / kTableIntervals, lo = 0, hi = 1;
            for (int it = 0; it < 64; ++it) {
                double mid = 0.5 * (lo + hi);
                (bernstein(zc_, mid) < target ? lo : hi) = mid;
            }
            t_table_[j] = 0.5 * (lo + hi);
        }
    }

    if (spec.shape != RayShape::Hard) {
        // d delta_k/dz = 0  <=>  2 (G' z - G z') + b_k z' = 0; d p_c/dz = 0  <=>  G' z - G z' = 0.
        Poly z = power_basis(zc_), g = power_basis(gc_);
        Poly m = add(multiply(derivative(g), z), multiply(g, derivative(z)), -1.0);
        for (double t : roots_in_unit(m)) pc_extrema_.push_back(z_at(t));
        for (int side = 0; side < 2; ++side) {
            Poly n = add(multiply(m, {2.0}), derivative(z), rig(side).interaxial);
            for (double t : roots_in_unit(n)) delta_breaks_[side].push_back(z_at(t));
        }
    }
}

double BlendGeometry::z_at(double t) const {
    if (!curved_) return za_ + t * (zb_ - za_);
    return bernstein(zc_, t);
}

double BlendGeometry::dz_dt(double t) const {
    if (!curved_) return zb_ - za_;
    return bernstein_dt(zc_, t);
}

double BlendGeometry::t_at(double z) const {
    if (z <= za_) return 0;
    if (z >= zb_) return 1;
    const double D = zb_ - za_;
    if (!curved_) return (z - za_) / D;
    double x = (z - za_) / D * kTableIntervals;
    int j = std::min(int(x), kTableIntervals - 1);
    double lo = t_table_[j], hi = t_table_[j + 1];
    double t = lo + (hi - lo) * (x - j);
    // Newton from the table's guess, kept inside the bracket (bisection when it would leave it).
    for (int it = 0; it < 16; ++it) {
        double r = bernstein(zc_, t) - z;
        if (r == 0) break;
        (r < 0 ? lo : hi) = t;
        double d = bernstein_dt(zc_, t);
        double next = d > 0 ? t - r / d : 0.5 * (lo + hi);
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
        if (std::abs(next - t) <= 1e-16) {
            t = next;
            break;
        }
        t = next;
    }
    return t;
}

double BlendGeometry::G_at(double t) const {
    if (spec_.shape == RayShape::Hard) {
        // Decided on z, as delta and composite_parallax do, so that x_at and delta agree at t = 1/2.
        double z = z_at(t);
        const Rig& r = z < zmid_ ? near_ : far_;
        return r.interaxial / 2 - r.hit_px * z / (2 * camera_.focal_px);
    }
    return bernstein(gc_, t);
}

double BlendGeometry::dG_dt(double t) const {
    if (spec_.shape == RayShape::Hard) {
        const Rig& r = z_at(t) < zmid_ ? near_ : far_;
        return -r.hit_px * (zb_ - za_) / (2 * camera_.focal_px);
    }
    return bernstein_dt(gc_, t);
}

double BlendGeometry::x_at(Eye e, double s, double t) const {
    return (s - camera_.cx) * z_at(t) / camera_.focal_px + sign(e) * G_at(t);
}

std::array<double, 4> BlendGeometry::sub_curve_z(double t0, double t1) const {
    return sub_bezier(zc_, t0, t1);
}

std::array<double, 4> BlendGeometry::sub_curve_x(Eye e, double s, double t0, double t1) const {
    if (spec_.shape == RayShape::Hard) {
        double x0 = x_at(e, s, t0), x1 = x_at(e, s, t1);
        if (z_at(t0) < zmid_ && zmid_ <= z_at(t1)) {
            return {x0, near_.ray_x(camera_, e, s, zmid_), far_.ray_x(camera_, e, s, zmid_), x1};
        }
        return {x0, x0, x1, x1};
    }
    std::array<double, 4> c;
    for (int i = 0; i < 4; ++i)
        c[i] = (s - camera_.cx) * zc_[i] / camera_.focal_px + sign(e) * gc_[i];
    return sub_bezier(c, t0, t1);
}

// The branch every depth uses; delta, column_of and the crossings all go through it.
static Branch branch_of(RayShape shape, double z, double za, double zb, double zmid) {
    if (shape == RayShape::Hard) return z < zmid ? kNear : kFar;
    if (z <= za) return kNear;
    if (z >= zb) return kFar;
    return kCurve;
}

double BlendGeometry::composite_parallax(double z) const {
    switch (branch_of(spec_.shape, z, za_, zb_, zmid_)) {
        case kNear: return near_.parallax(camera_, z);
        case kFar: return far_.parallax(camera_, z);
        default: return -2 * camera_.focal_px * G_at(t_at(z)) / z;
    }
}

double BlendGeometry::composite_parallax_slope(double z) const {
    const double f = camera_.focal_px;
    Branch b = branch_of(spec_.shape, z, za_, zb_, zmid_);
    if (spec_.shape != RayShape::Hard && z >= za_ && z <= zb_) b = kCurve;  // one-sided inside
    switch (b) {
        case kNear: return f * near_.interaxial / (z * z);
        case kFar: return f * far_.interaxial / (z * z);
        default: {
            double t = t_at(z);
            return -2 * f * (dG_dt(t) / (dz_dt(t) * z) - G_at(t) / (z * z));
        }
    }
}

namespace {

// delta on a given branch (so that a piece's end points use the piece's own formula).
struct DeltaEval {
    const BlendGeometry& g;
    int side;
    double e;
    double value(Branch b, double z) const {
        if ((b == kNear && side == 0) || (b == kFar && side == 1)) return 0.0;
        double pk = g.rig(side).parallax(g.camera(), z);
        double pc = b == kNear   ? g.rig(0).parallax(g.camera(), z)
                    : b == kFar ? g.rig(1).parallax(g.camera(), z)
                                : g.composite_parallax(z);
        return e * (pk - pc) / 2;
    }
    double slope(Branch b, double z) const {
        if ((b == kNear && side == 0) || (b == kFar && side == 1)) return 0.0;
        const double f = g.camera().focal_px;
        double pk = f * g.rig(side).interaxial / (z * z);
        double pc = b == kNear   ? f * g.rig(0).interaxial / (z * z)
                    : b == kFar ? f * g.rig(1).interaxial / (z * z)
                                : g.composite_parallax_slope(z);
        return e * (pk - pc) / 2;
    }
};

}  // namespace

double BlendGeometry::delta(int side, Eye e, double z) const {
    return DeltaEval{*this, side, double(sign(e))}.value(branch_of(spec_.shape, z, za_, zb_, zmid_), z);
}

double BlendGeometry::delta_slope(int side, Eye e, double z) const {
    return DeltaEval{*this, side, double(sign(e))}.slope(branch_of(spec_.shape, z, za_, zb_, zmid_), z);
}

// floor(s + delta) evaluated as floor(s) + floor(frac(s) + delta): the fractional part of s is
// exact, so rays one pixel apart get columns exactly one apart. Evaluating s + delta directly
// rounds differently on either side of a power of two (1.9999999999999998 + 1 rounds to 3), which
// would leave a column with no ray at some depths and break column_of/ray_of agreement.
int BlendGeometry::column_of(int side, Eye e, double s, double z) const {
    double whole = std::floor(s);
    return int(whole) + int(std::floor((s - whole) + delta(side, e, z)));
}

int BlendGeometry::ray_of(int side, Eye e, int c, double z) const {
    // Ray i = c - k has column i + floor(0.5 + delta) = c exactly, with k = floor(0.5 + delta).
    int i = c - int(std::floor(0.5 + delta(side, e, z)));
    if (column_of(side, e, i + 0.5, z) == c) return i;
    assert(false && "column_of and ray_of disagree");
    return kNoRay;
}

BlendGeometry::Taps BlendGeometry::taps_of_delta(double d) const {
    if (!linear_taps_) return {int(std::floor(0.5 + d)), 0.0};
    const double n = std::floor(kTapSnap + d);
    const double f = d - n;
    return {int(n), f < kTapSnap ? 0.0 : f};
}

BlendGeometry::Taps BlendGeometry::taps(int side, Eye e, double z) const {
    return taps_of_delta(delta(side, e, z));
}

std::array<BlendGeometry::Taps, 2> BlendGeometry::taps_both(Eye e, double z) const {
    // DeltaEval::value for both sides, with the composite's parallax computed once.
    const Branch b = branch_of(spec_.shape, z, za_, zb_, zmid_);
    const double pc = b == kNear  ? near_.parallax(camera_, z)
                      : b == kFar ? far_.parallax(camera_, z)
                                  : composite_parallax(z);
    std::array<Taps, 2> out;
    for (int side = 0; side < 2; ++side) {
        const bool straight = (b == kNear && side == 0) || (b == kFar && side == 1);
        const double d =
            straight ? 0.0 : double(sign(e)) * (rig(side).parallax(camera_, z) - pc) / 2;
        out[size_t(side)] = taps_of_delta(d);
    }
    return out;
}

void BlendGeometry::tap_crossings(int side, Eye e, double z0, double z1,
                                  std::vector<double>& out) const {
    // The same offset as taps(), so that the crossings are where n changes.
    crossings(side, e, linear_taps_ ? kTapSnap : 0.5, z0, z1, out);
}

void BlendGeometry::crossings(int side, Eye e, double offset, double z0, double z1,
                              std::vector<double>& out) const {
    out.clear();
    if (!(z0 < z1)) return;
    DeltaEval de{*this, side, double(sign(e))};
    // Pieces on which delta is continuous and monotone: split at za, zb, the extrema of delta and
    // (hard) the switch.
    std::vector<double> cuts{z0};
    auto cut = [&](double z) {
        if (z > z0 && z < z1) cuts.push_back(z);
    };
    if (spec_.shape == RayShape::Hard) {
        cut(zmid_);
    } else {
        cut(za_);
        cut(zb_);
        for (double z : delta_breaks_[side]) cut(z);
    }
    cuts.push_back(z1);
    std::sort(cuts.begin(), cuts.end());

    for (size_t k = 0; k + 1 < cuts.size(); ++k) {
        double a = cuts[k], b = cuts[k + 1];
        if (!(a < b)) continue;
        Branch br = branch_of(spec_.shape, 0.5 * (a + b), za_, zb_, zmid_);
        double va = offset + de.value(br, a), vb = offset + de.value(br, b);
        // floor(v) changes at each integer n in (min, max].
        // A jump of the column at the hard switch is a change of column_of too.
        if (k + 2 < cuts.size() && spec_.shape == RayShape::Hard && b == zmid_) {
            double left = std::floor(offset + de.value(kNear, b));
            double right = std::floor(offset + de.value(kFar, b));
            if (left != right) out.push_back(b);
        }
        if (va == vb) continue;
        double vlo = std::min(va, vb), vhi = std::max(va, vb);
        bool rising = vb > va;
        std::vector<double> piece;
        for (double n = std::floor(vlo) + 1; n <= vhi; n += 1) {
            // Safeguarded Newton on v(z) - n over [a, b].
            double lo = a, hi = b;
            double z = a + (b - a) * (n - va) / (vb - va);
            if (!(z > lo && z < hi)) z = 0.5 * (lo + hi);
            for (int it = 0; it < 100; ++it) {
                double r = offset + de.value(br, z) - n;
                if (r == 0) break;
                if ((r < 0) == rising) lo = z; else hi = z;
                double d = de.slope(br, z);
                double next = d != 0 ? z - r / d : 0.5 * (lo + hi);
                if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
                bool done = std::abs(next - z) <= 1e-13 * z || hi - lo <= 1e-13 * z;
                z = next;
                if (done) break;
            }
            piece.push_back(z);
        }
        if (!rising) std::reverse(piece.begin(), piece.end());
        for (double z : piece)
            if (z > z0 && z < z1) out.push_back(z);
    }
    std::sort(out.begin(), out.end());
    // Piece ends shared by two pieces may be found twice.
    auto last = std::unique(out.begin(), out.end(), [](double x, double y) {
        return std::abs(x - y) <= 1e-12 * std::max(std::abs(x), std::abs(y));
    });
    out.erase(last, out.end());
}

void BlendGeometry::column_crossings(int side, Eye e, double s, double z0, double z1,
                                     std::vector<double>& out) const {
    // The same fractional part as column_of, so that the crossings are where it changes.
    crossings(side, e, s - std::floor(s), z0, z1, out);
}

void BlendGeometry::ray_crossings(int side, Eye e, double z0, double z1,
                                  std::vector<double>& out) const {
    // ray_of(c) = c - floor(0.5 + delta) changes where 0.5 + delta crosses an integer: the same
    // depths for every c.
    crossings(side, e, 0.5, z0, z1, out);
}

double BlendGeometry::blend_u(double z) const {
    return std::clamp((z - za_) / (zb_ - za_), 0.0, 1.0);
}

double BlendGeometry::weight(int side, double z) const {
    double w1;
    if (spec_.shape == RayShape::Hard) {
        w1 = z < zmid_ ? 0.0 : 1.0;
    } else {
        const double u = blend_u(z);
        w1 = spec_.weights == WeightCurve::Smooth ? u * u * (3 - 2 * u) : u;
    }
    return side == 0 ? 1 - w1 : w1;
}

double BlendGeometry::weight(int side, double z0, double z1, float alpha) const {
    return weight(side, z0, z1, piece_opacity(std::clamp(double(alpha), 0.0, 1.0)));
}

double BlendGeometry::weight(int side, double z0, double z1, const PieceOpacity& piece) const {
    // A point and the hard step do not read u.
    if (!(z1 > z0) || spec_.shape == RayShape::Hard) return weight(side, z0, z1, piece, 0.0, 0.0);
    // (Hits are clipped to the blend, but as floats: blend_u clamps the rounding.)
    return weight(side, z0, z1, piece, blend_u(z0), blend_u(z1));
}

double BlendGeometry::weight(int side, double z0, double z1, const PieceOpacity& piece, double u0,
                             double u1) const {
    assert(z0 <= z1);
    if (!(z1 > z0)) return weight(side, z0);
    assert(spec_.shape == RayShape::Hard || (u0 == blend_u(z0) && u1 == blend_u(z1)));
    const float alpha = float(piece.alpha);
    double w1;
    if (spec_.shape == RayShape::Hard) {
        // A step at the switch: the share of the piece's opacity behind it (engines cut there,
        // so a piece straddles it only when called from elsewhere).
        const double x = std::clamp((zmid_ - z0) / (z1 - z0), 0.0, 1.0);
        w1 = alpha > 0.0f ? 1.0 - double(split_alpha(alpha, x)) / double(alpha) : 1.0 - x;
    } else {
        // u = u0 + h s over the piece, s in [0, 1]; E[w(u)] from the moments of s.
        const double h = u1 - u0;
        if (spec_.weights == WeightCurve::Smooth) {
            // E[3u^2 - 2u^3] with E[u^2], E[u^3] expanded in powers of s.
            const auto [m1, m2, m3] = volume_opacity_moments(piece);
            const double eu2 = u0 * u0 + 2 * u0 * h * m1 + h * h * m2;
            const double eu3 = u0 * u0 * u0 + 3 * u0 * u0 * h * m1 + 3 * u0 * h * h * m2 +
                               h * h * h * m3;
            w1 = 3 * eu2 - 2 * eu3;
        } else {
            w1 = u0 + h * volume_opacity_mean(piece);  // E[u]
        }
        w1 = std::clamp(w1, 0.0, 1.0);
    }
    return side == 0 ? 1 - w1 : w1;
}

}  // namespace multirig
