#include "multirig/app/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace multirig {

std::string fmt(const char* format, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, format, v);
    return buf;
}

std::pair<double, double> padded_range(std::span<const std::vector<double>> series,
                                       double margin) {
    double lo = INFINITY, hi = -INFINITY;
    for (const std::vector<double>& values : series)
        for (double v : values) lo = std::min(lo, v), hi = std::max(hi, v);
    const double pad = std::max(1e-6, (hi - lo) * margin);
    return {lo - pad, hi + pad};
}

void polyline(std::ostringstream& s, const Plot& p, const std::vector<double>& xs,
              const std::vector<double>& ys, const char* colour, double width,
              const std::string& css_class) {
    s << "<polyline" << (css_class.empty() ? "" : " class='" + css_class + "'")
      << " fill='none' stroke='" << colour << "' stroke-width='" << width << "' points='";
    for (size_t i = 0; i < xs.size(); ++i)
        s << fmt("%.2f", p.px(xs[i])) << "," << fmt("%.2f", p.py(ys[i])) << " ";
    s << "'/>\n";
}

void plot_frame(std::ostringstream& s, const Plot& p, const std::string& title,
                const std::string& xl, const std::string& yl) {
    s << "<rect x='" << p.x0 << "' y='" << p.y0 << "' width='" << p.w << "' height='" << p.h
      << "' fill='none' stroke='#888'/>\n";
    s << "<text x='" << p.x0 << "' y='" << p.y0 - 8 << "' font-size='14'>" << title << "</text>\n";
    s << "<text x='" << p.x0 + p.w / 2 << "' y='" << p.y0 + p.h + 30
      << "' font-size='12' text-anchor='middle'>" << xl << "</text>\n";
    s << "<text x='" << p.x0 - 45 << "' y='" << p.y0 + p.h / 2 << "' font-size='12'>" << yl
      << "</text>\n";
    for (int i = 0; i <= 4; ++i) {
        double x = p.dx0 + (p.dx1 - p.dx0) * i / 4, y = p.dy0 + (p.dy1 - p.dy0) * i / 4;
        s << "<text x='" << p.px(x) << "' y='" << p.y0 + p.h + 14
          << "' font-size='10' text-anchor='middle'>" << fmt("%.4g", x) << "</text>\n";
        s << "<text x='" << p.x0 - 4 << "' y='" << p.py(y) + 3
          << "' font-size='10' text-anchor='end'>" << fmt("%.4g", y) << "</text>\n";
    }
}

}  // namespace multirig
