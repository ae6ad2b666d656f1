#include "multirig/app/frames_analysis.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "multirig/app/svg_plot.h"
#include "multirig/blend/blend_analysis.h"

namespace multirig {
using nlohmann::json;

namespace {

// An odd sample count puts the middle sample at mid-blend exactly.
constexpr int kSamples = 513;

FrameAnalysis analyze_frame(const Shot& shot, int frame) {
    FrameAnalysis a;
    a.rigs = resolve_frame_rigs(shot, frame);
    const ShotAnalysis an = analyze_shot(a.rigs.camera, a.rigs.rigs, a.rigs.blends, kSamples);
    for (size_t m = 0; m < a.rigs.blends.size(); ++m) {
        const ParallaxCurve& c = an.curves[m];
        a.blends.push_back({a.rigs.blends[m].start, a.rigs.blends[m].end, c.p_start, c.p_end,
                            c.p_composite[kSamples / 2]});
    }
    return a;
}

}  // namespace

std::vector<FrameAnalysis> analyze_frames(const Shot& shot, const std::vector<int>& frames) {
    std::vector<FrameAnalysis> out;
    for (int f : frames) out.push_back(analyze_frame(shot, f));
    return out;
}

std::string frames_analysis_text(const std::vector<FrameAnalysis>& frames) {
    std::ostringstream s;
    if (frames.empty()) return "";
    s << "frame";
    for (size_t m = 0; m < frames[0].blends.size(); ++m)
        s << "   blend " << m << " [start, end)     p_start    p_end    p_mid";
    for (const Rig& r : frames[0].rigs.rigs)
        s << "   " << r.name << ": interaxial  convergence   hit_px";
    s << "\n";
    for (const FrameAnalysis& f : frames) {
        s << fmt("%5.0f", f.rigs.frame);
        for (const FrameBlendValues& b : f.blends)
            s << "   [" << fmt("%8.3f", b.start) << ", " << fmt("%8.3f", b.end) << ")"
              << fmt("%10.3f", b.p_start) << fmt("%9.3f", b.p_end) << fmt("%9.3f", b.p_mid);
        for (const Rig& r : f.rigs.rigs)
            s << "   " << std::string(r.name.size() + 1, ' ') << fmt("%11.5f", r.interaxial)
              << fmt("%13.4f", r.convergence(f.rigs.camera)) << fmt("%9.3f", r.hit_px);
        s << "\n";
    }
    s << "(depths in scene units, parallax in pixels: p_start the near rig's at start, p_end the "
         "far rig's at end, p_mid the composite's at mid-blend)\n";
    return s.str();
}

json frames_analysis_json(const std::vector<FrameAnalysis>& frames) {
    json out = json::array();
    for (const FrameAnalysis& f : frames) {
        json blends = json::array();
        for (const FrameBlendValues& b : f.blends)
            blends.push_back({{"start", b.start}, {"end", b.end}, {"p_start", b.p_start},
                              {"p_end", b.p_end}, {"p_mid", b.p_mid}});
        out.push_back({{"frame", f.rigs.frame}, {"blends", blends},
                       {"rigs", f.rigs.to_json()["rigs"]}});
    }
    return out;
}

std::string frames_analysis_svg(const std::vector<FrameAnalysis>& frames) {
    const double pw = 620, ph = 240, margin = 70;
    const size_t blends = frames.empty() ? 0 : frames[0].blends.size();
    std::ostringstream s;
    s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << pw + 2 * margin << "' height='"
      << double(blends) * 2 * (ph + 2 * margin) + margin << "' font-family='sans-serif'>\n";
    if (frames.empty()) return s.str() + "</svg>\n";
    std::vector<double> xs;
    for (const FrameAnalysis& f : frames) xs.push_back(f.rigs.frame);
    const double x0 = xs.front(), x1 = std::max(xs.back(), xs.front() + 1);
    for (size_t m = 0; m < blends; ++m) {
        std::vector<double> za, zb, ps, pe, pm;
        for (const FrameAnalysis& f : frames) {
            za.push_back(f.blends[m].start), zb.push_back(f.blends[m].end);
            ps.push_back(f.blends[m].p_start), pe.push_back(f.blends[m].p_end);
            pm.push_back(f.blends[m].p_mid);
        }
        const auto [d0, d1] = padded_range(std::vector{za, zb}, 0.08);
        const auto [q0, q1] = padded_range(std::vector{ps, pe}, 0.08);
        const double top = margin + double(m) * 2 * (ph + 2 * margin);
        const Plot z{margin, top, pw, ph, x0, x1, d0, d1};
        const Plot p{margin, top + ph + 2 * margin, pw, ph, x0, x1, q0, q1};
        plot_frame(s, z, "blend " + std::to_string(m) + ": the interval over the frames", "frame",
                   "z");
        polyline(s, z, xs, za, "#2a6", 2, "blend-start");
        polyline(s, z, xs, zb, "#26a", 2, "blend-end");
        plot_frame(s, p, "blend " + std::to_string(m) + ": parallax at its ends and mid-blend",
                   "frame", "px");
        polyline(s, p, xs, ps, "#2a6", 2, "p-start");
        polyline(s, p, xs, pe, "#26a", 2, "p-end");
        polyline(s, p, xs, pm, "#a62", 1.5, "p-mid");
    }
    return s.str() + "</svg>\n";
}

}  // namespace multirig
