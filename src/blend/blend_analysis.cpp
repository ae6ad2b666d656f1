#include "multirig/blend/blend_analysis.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace multirig {

ShotAnalysis analyze_shot(const Camera& camera, const std::vector<Rig>& rigs,
                          const std::vector<BlendSettings>& blends, int samples) {
    ShotAnalysis a{ShotGeometry(camera, rigs, blends), {}, clip_planes_of_blends(blends)};
    for (const BlendGeometry& g : a.geometry.geometries())
        a.curves.push_back(analyze_blend(g, samples));
    return a;
}

ParallaxCurve analyze_blend(const BlendGeometry& g, int samples) {
    assert(samples >= 2);
    const Camera& cam = g.camera();
    const Rig &near = g.rig(0), &far = g.rig(1);
    const double za = g.za(), zb = g.zb();
    ParallaxCurve pc;
    for (int j = 0; j < samples; ++j) {
        double z = j == samples - 1 ? zb : za + (zb - za) * j / (samples - 1);
        pc.z.push_back(z);
        pc.p_near.push_back(near.parallax(cam, z));
        pc.p_far.push_back(far.parallax(cam, z));
        pc.p_composite.push_back(g.composite_parallax(z));
    }
    pc.p_start = near.parallax(cam, za);
    pc.p_end = far.parallax(cam, zb);

    if (g.spec().shape == RayShape::Hard) {
        double zm = g.switch_depth();
        pc.value_jump = far.parallax(cam, zm) - near.parallax(cam, zm);
        if (pc.value_jump < 0) pc.reversals.push_back({zm, zm});
    } else {
        // p_c is smooth inside; its sign of slope is constant between consecutive extrema.
        std::vector<double> knots{za};
        for (double z : g.parallax_extrema()) knots.push_back(z);
        knots.push_back(zb);
        for (size_t k = 0; k + 1 < knots.size(); ++k) {
            double a = knots[k], b = knots[k + 1];
            if (g.composite_parallax_slope(0.5 * (a + b)) >= 0) continue;
            if (!pc.reversals.empty() && pc.reversals.back().second == a)
                pc.reversals.back().second = b;  // a flat inflection inside one decrease
            else
                pc.reversals.push_back({a, b});
        }
        const double f = cam.focal_px;
        pc.slope_jump_start =
            std::abs(g.composite_parallax_slope(za) - f * near.interaxial / (za * za));
        pc.slope_jump_end =
            std::abs(g.composite_parallax_slope(zb) - f * far.interaxial / (zb * zb));
    }
    pc.monotone = pc.reversals.empty();
    return pc;
}

std::vector<std::array<double, 2>> cast_ray_polyline(const BlendGeometry& g, Eye e, double s,
                                                     int points) {
    assert(points >= 2);
    std::vector<std::array<double, 2>> out;
    const bool hard = g.spec().shape == RayShape::Hard;
    bool switched = false;
    for (int j = 0; j < points; ++j) {
        double t = j == points - 1 ? 1.0 : double(j) / (points - 1);
        double zm = g.switch_depth();
        if (hard && !switched && g.z_at(t) >= zm) {
            out.push_back({g.rig(0).ray_x(g.camera(), e, s, zm), zm});
            out.push_back({g.rig(1).ray_x(g.camera(), e, s, zm), zm});
            switched = true;
            if (g.z_at(t) == zm) continue;
        }
        out.push_back({g.x_at(e, s, t), g.z_at(t)});
    }
    return out;
}

std::vector<std::array<double, 2>> cast_ray_path(const Camera& camera, const std::vector<Rig>& rigs,
                                                 const std::vector<BlendGeometry>& blends, Eye e,
                                                 double s, double z_min, double z_max,
                                                 int points_per_blend) {
    assert(!rigs.empty() && blends.size() == rigs.size() - 1 && points_per_blend >= 2);
    std::vector<std::array<double, 2>> out;
    if (!(z_min < z_max)) return out;
    auto add = [&](double X, double z) {
        if (z < z_min || z > z_max) return;
        out.push_back({X, z});
    };
    // Straight piece of rig k over [lo, hi], clipped.
    auto straight = [&](size_t k, double lo, double hi) {
        lo = std::max(lo, z_min);
        hi = std::min(hi, z_max);
        if (lo > hi) return;
        // The previous curve already ended at lo (C0 continuity: same point).
        if (out.empty() || out.back()[1] != lo) add(rigs[k].ray_x(camera, e, s, lo), lo);
        if (hi > lo) add(rigs[k].ray_x(camera, e, s, hi), hi);
    };
    double z = z_min;
    for (size_t m = 0; m < blends.size(); ++m) {
        const BlendGeometry& g = blends[m];
        straight(m, z, g.za());
        std::vector<std::array<double, 2>> curve;
        if (g.spec().shape == RayShape::Hard) {
            double zm = g.switch_depth();
            curve = {{rigs[m].ray_x(camera, e, s, g.za()), g.za()},
                     {rigs[m].ray_x(camera, e, s, zm), zm},
                     {rigs[m + 1].ray_x(camera, e, s, zm), zm},
                     {rigs[m + 1].ray_x(camera, e, s, g.zb()), g.zb()}};
            // Clip points: on the near ray before the switch, the far ray after.
            if (z_min > g.za() && z_min < g.zb()) {
                const Rig& r = z_min < zm ? rigs[m] : rigs[m + 1];
                curve.push_back({r.ray_x(camera, e, s, z_min), z_min});
            }
            if (z_max > g.za() && z_max < g.zb()) {
                const Rig& r = z_max < zm ? rigs[m] : rigs[m + 1];
                curve.push_back({r.ray_x(camera, e, s, z_max), z_max});
            }
        } else {
            curve = cast_ray_polyline(g, e, s, points_per_blend);
            for (double zc : {z_min, z_max})
                if (zc > g.za() && zc < g.zb()) {
                    double t = g.t_at(zc);
                    curve.push_back({g.x_at(e, s, t), zc});
                }
        }
        // Ascending z; the hard switch's two points keep their order (stable sort).
        std::stable_sort(curve.begin(), curve.end(),
                         [](const auto& a, const auto& b) { return a[1] < b[1]; });
        for (const auto& p : curve) {
            // The straight piece already ended at za (C0 continuity: same point).
            if (p[1] == g.za() && !out.empty() && out.back()[1] == g.za()) continue;
            add(p[0], p[1]);
        }
        z = g.zb();
    }
    straight(rigs.size() - 1, z, z_max);
    return out;
}

}  // namespace multirig
