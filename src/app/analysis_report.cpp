#include "multirig/app/analysis_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "multirig/app/svg_plot.h"
#include "multirig/base/error.h"

namespace multirig {

namespace {
// "[za, zb), bezier (ratio 1, tension 0.666667), weights linear, ...": every blend key, the
// bezier shape's own in brackets after it.
std::string settings_text(const BlendSettings& b) {
    std::ostringstream rest;
    std::string bezier;
    for (const BlendKey& k : blend_keys()) {
        const std::string name = k.name, value = blend_value_text(k.value(b));
        if (name == "start" || name == "end" || name == "shape") continue;
        if (k.bezier_only)
            bezier += (bezier.empty() ? "" : ", ") + name + " " + value;
        else
            rest << ", " << name << " " << value;
    }
    std::ostringstream s;
    s << "[" << b.start << ", " << b.end << "), " << to_string(b.shape) << " (" << bezier << ")"
      << rest.str() << (b.shape == RayShape::Hard ? " (hard: neither applies)" : "");
    return s.str();
}

std::string plane_text(double z) { return std::isfinite(z) ? format_number(z) : "inf"; }
// A plane in JSON: null for infinity (JSON has no infinity).
nlohmann::json plane_json(double z) { return std::isfinite(z) ? nlohmann::json(z) : nullptr; }
nlohmann::json planes_json(const ClipPlanes& c) {
    return {{"near", plane_json(c.near)}, {"far", plane_json(c.far)}};
}
}  // namespace

std::string analysis_text(const ShotAnalysis& a, int rows) {
    std::ostringstream s;
    // What each rig should render (the renderer's clipping planes; renders from elsewhere should
    // be clipped the same, or the compositor warns).
    s << "clipping planes (design.md 2):";
    for (size_t k = 0; k < a.geometry.rigs().size() && k < a.planes.size(); ++k)
        s << (k ? ", " : " ") << a.geometry.rigs()[k].name << " [" << plane_text(a.planes[k].near)
          << ", " << plane_text(a.planes[k].far) << ")";
    s << "\n";
    for (size_t m = 0; m < a.geometry.geometries().size(); ++m) {
        const BlendGeometry& g = a.geometry.geometries()[m];
        const ParallaxCurve& c = a.curves[m];
        s << "blend " << m << ": " << g.rig(0).name << " -> " << g.rig(1).name << ", "
          << settings_text(g.spec()) << "\n";
        s << "        z     p_" << g.rig(0).name << "     p_" << g.rig(1).name << "     p_c (px)\n";
        for (int r = 0; r < rows; ++r) {
            double z = g.za() + (g.zb() - g.za()) * r / (rows - 1);
            s << fmt("%9.3f", z) << fmt("%10.3f", g.rig(0).parallax(a.geometry.camera(), z))
              << fmt("%10.3f", g.rig(1).parallax(a.geometry.camera(), z))
              << fmt("%10.3f", g.composite_parallax(z)) << "\n";
        }
        s << "  consistent: " << (c.p_start < c.p_end ? "yes" : "NO") << " (p_" << g.rig(0).name
          << "(za) = " << fmt("%.3f", c.p_start) << " px, p_" << g.rig(1).name
          << "(zb) = " << fmt("%.3f", c.p_end) << " px)\n";
        s << "  monotone: " << (c.monotone ? "yes" : "NO, depth reversal");
        for (const auto& [z0, z1] : c.reversals)
            s << " [" << fmt("%.3f", z0) << ", " << fmt("%.3f", z1) << "]";
        s << "\n  slope jump at start: " << fmt("%.4g", c.slope_jump_start)
          << " px/unit, at end: " << fmt("%.4g", c.slope_jump_end) << " px/unit ("
          << (c.slope_jump_start < 1e-6 && c.slope_jump_end < 1e-6 ? "C1" : "not C1") << ")\n";
        if (c.value_jump != 0)
            s << "  parallax jump at the cut z = " << fmt("%.3f", g.switch_depth()) << ": "
              << fmt("%.3f", c.value_jump) << " px\n";
    }
    return s.str();
}

nlohmann::json analysis_json(const ShotAnalysis& a) {
    nlohmann::json out = nlohmann::json::array();
    for (size_t m = 0; m < a.geometry.geometries().size(); ++m) {
        const BlendGeometry& g = a.geometry.geometries()[m];
        const ParallaxCurve& c = a.curves[m];
        nlohmann::json b;
        b["near"] = g.rig(0).name;
        b["far"] = g.rig(1).name;
        b.update(blend_settings_json(g.spec()));
        b["consistent"] = c.p_start < c.p_end;
        b["p_near_start"] = c.p_start;
        b["p_far_end"] = c.p_end;
        b["monotone"] = c.monotone;
        b["reversals"] = nlohmann::json::array();
        for (const auto& [z0, z1] : c.reversals) b["reversals"].push_back({z0, z1});
        b["slope_jump_start"] = c.slope_jump_start;
        b["slope_jump_end"] = c.slope_jump_end;
        b["value_jump"] = c.value_jump;
        b["z"] = c.z;
        b["p_near"] = c.p_near;
        b["p_far"] = c.p_far;
        b["p_composite"] = c.p_composite;
        out.push_back(b);
    }
    // Each rig's clipping planes (design.md 2; far: null for infinity).
    nlohmann::json rigs = nlohmann::json::array();
    for (size_t k = 0; k < a.geometry.rigs().size() && k < a.planes.size(); ++k) {
        nlohmann::json r = planes_json(a.planes[k]);
        r["name"] = a.geometry.rigs()[k].name;
        rigs.push_back(r);
    }
    return nlohmann::json{{"blends", out}, {"rigs", rigs}};
}

namespace {

}  // namespace

std::string analysis_svg(const ShotAnalysis& a) {
    const double panel_w = 520, panel_h = 320, margin = 70;
    const double W = 2 * (panel_w + margin) + margin;
    const double H = double(a.geometry.geometries().size()) * (panel_h + 2 * margin) + margin;
    std::ostringstream s;
    s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H
      << "' font-family='sans-serif'>\n<rect width='100%' height='100%' fill='white'/>\n";
    for (size_t m = 0; m < a.geometry.geometries().size(); ++m) {
        const BlendGeometry& g = a.geometry.geometries()[m];
        const ParallaxCurve& c = a.curves[m];
        double top = margin + double(m) * (panel_h + 2 * margin);
        // Parallax plot.
        double lo = std::min({*std::min_element(c.p_near.begin(), c.p_near.end()),
                              *std::min_element(c.p_far.begin(), c.p_far.end()),
                              *std::min_element(c.p_composite.begin(), c.p_composite.end())});
        double hi = std::max({*std::max_element(c.p_near.begin(), c.p_near.end()),
                              *std::max_element(c.p_far.begin(), c.p_far.end()),
                              *std::max_element(c.p_composite.begin(), c.p_composite.end())});
        if (hi - lo < 1e-9) hi = lo + 1;
        Plot p{margin, top, panel_w, panel_h, g.za(), g.zb(), lo, hi};
        plot_frame(s, p,
              "blend " + std::to_string(m) + ": parallax (px), " + to_string(g.spec().shape) +
                  (c.monotone ? ", monotone" : ", DEPTH REVERSAL"),
              "z (scene units)", "p");
        polyline(s, p, c.z, c.p_near, "#1f77b4");
        polyline(s, p, c.z, c.p_far, "#2ca02c");
        polyline(s, p, c.z, c.p_composite, "#d62728", 2.5);
        for (const auto& [z0, z1] : c.reversals)
            s << "<rect x='" << p.px(z0) << "' y='" << p.y0 << "' width='"
              << std::max(2.0, p.px(z1) - p.px(z0)) << "' height='" << p.h
              << "' fill='#d62728' opacity='0.15'/>\n";
        s << "<text x='" << p.x0 + 8 << "' y='" << p.y0 + 16 << "' font-size='11' fill='#1f77b4'>p_"
          << g.rig(0).name << "</text><text x='" << p.x0 + 8 << "' y='" << p.y0 + 30
          << "' font-size='11' fill='#2ca02c'>p_" << g.rig(1).name << "</text><text x='" << p.x0 + 8
          << "' y='" << p.y0 + 44 << "' font-size='11' fill='#d62728'>p_c</text>\n";

        // Top view of a slice: X across, z up; a few cast rays of both eyes, with both rigs'
        // straight rays of the same pixel dashed.
        double z_lo = g.za() - 0.25 * (g.zb() - g.za()), z_hi = g.zb() + 0.25 * (g.zb() - g.za());
        z_lo = std::max(z_lo, 0.05 * g.za());
        std::vector<double> columns;
        for (int i = 0; i < 5; ++i)
            columns.push_back(a.geometry.camera().width * (0.05 + 0.225 * i));
        double xmin = 1e300, xmax = -1e300;
        std::vector<std::vector<std::array<double, 2>>> rays;
        std::vector<Eye> ray_eyes;
        std::vector<BlendGeometry> one{g};
        std::vector<Rig> pair{g.rig(0), g.rig(1)};
        for (double sc : columns) {
            for (Eye e : {Eye::Left, Eye::Right}) {
                auto path = cast_ray_path(a.geometry.camera(), pair, one, e, sc, z_lo, z_hi, 64);
                for (const auto& pt : path) {
                    xmin = std::min(xmin, pt[0]);
                    xmax = std::max(xmax, pt[0]);
                }
                rays.push_back(std::move(path));
                ray_eyes.push_back(e);
            }
        }
        Plot q{2 * margin + panel_w, top, panel_w, panel_h, xmin, xmax, z_lo, z_hi};
        plot_frame(s, q, "cast rays in a slice (top view; red left eye, blue right)", "X (scene units)",
              "z");
        for (double z : {g.za(), g.zb()})
            s << "<line x1='" << q.x0 << "' x2='" << q.x0 + q.w << "' y1='" << q.py(z) << "' y2='"
              << q.py(z) << "' stroke='#bbb' stroke-dasharray='4 3'/>\n";
        for (size_t r = 0; r < rays.size(); ++r) {
            std::vector<double> xs, zs;
            for (const auto& pt : rays[r]) {
                xs.push_back(pt[0]);
                zs.push_back(pt[1]);
            }
            polyline(s, q, xs, zs, ray_eyes[r] == Eye::Left ? "#d62728" : "#1f77b4", 1.2);
        }
    }
    s << "</svg>\n";
    return s.str();
}

}  // namespace multirig
