#include "multirig/render/curved_truth.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <map>

#include "multirig/base/error.h"
#include "multirig/base/json.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/blend/blend_analysis.h"
#include "multirig/deep/flatten.h"

namespace multirig {

RenderOptions curved_render_options_as_render(const CurvedRenderOptions& options) {
    RenderOptions r;
    r.spp = options.spp;
    r.seed = options.seed;
    r.jitter = options.jitter;
    r.threads = options.threads;
    return r;
}

namespace {

// Where the last rig's straight ray is ended before trace_path continues it to infinity: well
// behind every blend, so that the tail is a genuine segment with the last rig's direction.
double tail_depth(const std::vector<BlendGeometry>& geometries) {
    double z = 1.0;
    for (const auto& g : geometries) z = std::max(z, g.zb());
    return 2.0 * z;
}

}  // namespace

namespace {

// The cast rays of one eye as a function of s: every point of cast_ray_path has the same depth
// for every ray, and X affine in s (design.md 3.1: X^e(s, t) = a(t) s + b^e(t); straight pieces
// are affine too), so the path of any s is x0 + s * dxds at fixed depths. Built once per eye, it
// makes a ray's path a few multiply-adds instead of a curve evaluation per point.
struct CastRayTemplate {
    std::vector<double> z, x0, dxds;
    std::vector<size_t> piece_begin;  // index of each piece's first point; pieces meet at jumps

    CastRayTemplate(const Camera& camera, const std::vector<Rig>& rigs,
                    const std::vector<BlendGeometry>& geometries, Eye e, int points_per_blend) {
        assert(!rigs.empty() && geometries.size() + 1 == rigs.size() && points_per_blend >= 2);
        const double tail = tail_depth(geometries);
        const auto p0 =
            cast_ray_path(camera, rigs, geometries, e, 0.0, 0.0, tail, points_per_blend);
        const auto p1 =
            cast_ray_path(camera, rigs, geometries, e, 1.0, 0.0, tail, points_per_blend);
        assert(p0.size() == p1.size() && p0.size() >= 2);
        piece_begin.push_back(0);
        for (size_t k = 0; k < p0.size(); ++k) {
            assert(p0[k][1] == p1[k][1]);
            // Two points at the same depth: a hard switch, the ray jumps (no segment between).
            if (k > 0 && p0[k][1] == p0[k - 1][1] && k - piece_begin.back() >= 2)
                piece_begin.push_back(k);
            z.push_back(p0[k][1]);
            x0.push_back(p0[k][0]);
            dxds.push_back(p1[k][0] - p0[k][0]);
        }
        piece_begin.push_back(z.size());
        assert(piece_begin[piece_begin.size() - 1] - piece_begin[piece_begin.size() - 2] >= 2);
    }

    size_t pieces() const { return piece_begin.size() - 1; }
    // Points of piece p of ray (s, y) into `out`.
    void piece(size_t p, const Camera& camera, double s, double y,
               std::vector<Imath::V3d>& out) const {
        const double sy = camera.row_slope(y);
        out.clear();
        for (size_t k = piece_begin[p]; k < piece_begin[p + 1]; ++k)
            out.emplace_back(x0[k] + s * dxds[k], sy * z[k], z[k]);
    }

    std::vector<PathSample> trace(const Scene& scene, const Camera& camera, double s, double y,
                                  std::vector<Imath::V3d>& points) const {
        std::vector<PathSample> out;
        for (size_t p = 0; p < pieces(); ++p) {
            piece(p, camera, s, y, points);
            auto part = trace_path(scene, points, p + 1 == pieces());
            const bool opaque =
                !part.empty() && part.back().alpha >= 1.0f && !part.back().is_volume();
            out.insert(out.end(), part.begin(), part.end());
            if (opaque) break;  // trace_path ends at the first opaque surface; so does the ray
        }
        return out;
    }
};

}  // namespace

std::vector<PathSample> trace_cast_ray(const Scene& scene, const Camera& camera,
                                       const std::vector<Rig>& rigs,
                                       const std::vector<BlendGeometry>& geometries, Eye e,
                                       double s, double y, int points_per_blend) {
    std::vector<Imath::V3d> points;
    return CastRayTemplate(camera, rigs, geometries, e, points_per_blend)
        .trace(scene, camera, s, y, points);
}

int auto_points_per_blend(const std::vector<BlendGeometry>& geometries, double max_error_px) {
    int points = 2;
    for (const auto& g : geometries) {
        if (g.spec().shape == RayShape::Hard) continue;
        const double W = g.camera().width;
        auto worst = [&](int n) {
            double w = 0;
            for (double s : {0.5, 0.25 * W, 0.5 * W, 0.75 * W, W - 0.5})
                for (Eye e : {Eye::Left, Eye::Right})
                    w = std::max(w, polyline_error_px(g, e, s, n));
            return w;
        };
        // The chord error falls as 1/n^2: start from the estimate, then make sure.
        int n = 8;
        const double e8 = worst(n);
        if (e8 > max_error_px) n = int(std::ceil(8.0 * std::sqrt(e8 / max_error_px)));
        while (worst(n) > max_error_px && n < (1 << 16)) n = n + n / 4 + 1;
        points = std::max(points, n);
    }
    return points;
}

double polyline_error_px(const BlendGeometry& g, Eye e, double s, int points) {
    assert(points >= 2);
    if (g.spec().shape == RayShape::Hard) return 0.0;  // straight pieces: exact
    const double f = g.camera().focal_px;
    double worst = 0;
    for (int k = 0; k + 1 < points; ++k) {
        const double t0 = double(k) / (points - 1), t1 = double(k + 1) / (points - 1);
        const double z0 = g.z_at(t0), z1 = g.z_at(t1);
        const double x0 = g.x_at(e, s, t0), x1 = g.x_at(e, s, t1);
        const double zm = 0.5 * (z0 + z1);
        const double chord = x0 + (x1 - x0) * (zm - z0) / (z1 - z0);
        const double curve = g.x_at(e, s, g.t_at(zm));
        worst = std::max(worst, f * std::abs(curve - chord) / zm);
    }
    return worst;
}

FlatImage render_curved(const Scene& scene, const Camera& camera, const std::vector<Rig>& rigs,
                        const std::vector<BlendSettings>& blends, Eye eye, Bounds region,
                        const CurvedRenderOptions& options) {
    if (rigs.empty()) throw Error("rigs", "at least one rig is needed");
    if (options.spp < 1) throw Error("spp", "must be >= 1");
    if (options.points_per_blend != 0 && options.points_per_blend < 2)
        throw Error("points_per_blend", "must be 0 (automatic) or >= 2");
    if (!(options.max_polyline_error_px > 0)) throw Error("max_polyline_error_px", "must be > 0");
    validate_blends(camera, rigs, blends, options.allow_inconsistent, "blends");
    const ShotGeometry shot(camera, rigs, blends);
    const std::vector<BlendGeometry>& geometries = shot.geometries();

    const Bounds display{0, 0, camera.width, camera.height};
    FlatImage img = make_flat_image(display, region,
                                    {{"R", SampleType::Float},
                                     {"G", SampleType::Float},
                                     {"B", SampleType::Float},
                                     {"A", SampleType::Float},
                                     {"Z", SampleType::Float}});
    if (region.empty()) return img;
    const RenderOptions ro = curved_render_options_as_render(options);
    const int points = options.points_per_blend
                           ? options.points_per_blend
                           : auto_points_per_blend(geometries, options.max_polyline_error_px);
    const CastRayTemplate tpl(camera, rigs, geometries, eye, points);

    parallel_rows(region.y0, region.y1, options.threads, [&](int j) {
        std::map<int, std::pair<double, int>> first_hits;  // object -> (sum of depths, rays)
        std::vector<Imath::V3d> buffer;
        for (int i = region.x0; i < region.x1; ++i) {
            const auto offsets = subpixel_offsets(rigs[0], eye, i, j, ro);
            double r = 0, g = 0, b = 0, a = 0;
            first_hits.clear();
            for (const auto& uv : offsets) {
                const auto samples = tpl.trace(scene, camera, i + uv.x, j + uv.y, buffer);
                const Rgba c = composite(samples);
                r += c.color.x;
                g += c.color.y;
                b += c.color.z;
                a += c.alpha;
                for (const auto& smp : samples) {
                    if (smp.alpha > 0) {
                        auto& h = first_hits[smp.object];
                        h.first += smp.z;
                        h.second += 1;
                        break;
                    }
                }
            }
            const double n = double(offsets.size());
            double z = 0;
            bool any = false;
            for (const auto& [object, h] : first_hits) {
                const double mean = h.first / h.second;
                if (!any || mean < z) z = mean;
                any = true;
            }
            img.at(0, i, j) = float(r / n);
            img.at(1, i, j) = float(g / n);
            img.at(2, i, j) = float(b / n);
            img.at(3, i, j) = float(a / n);
            img.at(4, i, j) = any ? float(z) : kEmptyDepth;  // as flatten() and the compositor
        }
    });
    return img;
}

ImageError compare_rgba(const FlatImage& a, const FlatImage& b) {
    ImageError err;
    const Bounds w = a.data_window.intersect(b.data_window);
    if (w.empty()) return err;
    auto chans = [](const FlatImage& img) {
        int r = img.find("R"), g = img.find("G"), bl = img.find("B"), al = img.find("A");
        if (r < 0 || al < 0) throw Error("compare", "image lacks R or A");
        return std::array<int, 4>{r, g < 0 ? r : g, bl < 0 ? r : bl, al};
    };
    const auto ca = chans(a), cb = chans(b);
    double sum = 0, sum_a = 0;
    uint64_t over = 0;
    for (int y = w.y0; y < w.y1; ++y) {
        for (int x = w.x0; x < w.x1; ++x) {
            double worst = 0;
            for (int c = 0; c < 4; ++c) {
                double d =
                    std::abs(double(a.at(ca[size_t(c)], x, y)) - double(b.at(cb[size_t(c)], x, y)));
                if (!std::isfinite(d)) d = 1.0;
                sum += d;
                if (c == 3) sum_a += d;
                worst = std::max(worst, d);
            }
            err.max_abs_rgba = std::max(err.max_abs_rgba, worst);
            if (worst > 0.1) ++over;
        }
    }
    err.pixels = w.area();
    err.mean_abs_rgba = sum / (4.0 * double(err.pixels));
    err.mean_abs_alpha = sum_a / double(err.pixels);
    err.fraction_over_0_1 = double(over) / double(err.pixels);
    return err;
}

}  // namespace multirig
