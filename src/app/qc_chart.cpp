#include "multirig/app/qc_chart.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace multirig {

namespace {

std::string num(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", v);
    return b;
}

// Maps [lo, hi] onto [top + height, top] (up the page).
struct Scale {
    double lo, hi, top, height;
    double operator()(double v) const { return top + height - (v - lo) / (hi - lo) * height; }
};

}  // namespace

std::string qc_depth_chart_svg(const std::vector<std::pair<int, FrameQc>>& frames,
                               const QcLimits& limits) {
    const int W = 900, H = 260, L = 56, R = 16, T = 26, B = 40;
    const double pw = W - L - R, ph = H - T - B;
    double lo = std::min(0.0, limits.min_pct), hi = std::max(0.0, limits.max_pct);
    if (limits.has_excursions()) {
        lo = std::min(lo, limits.excursion_min_pct);
        hi = std::max(hi, limits.excursion_max_pct);
    }
    for (const auto& [frame, q] : frames)
        if (std::isfinite(q.pct.min)) {
            lo = std::min(lo, q.pct.min);
            hi = std::max(hi, q.pct.max);
        }
    const double pad = 0.08 * (hi - lo);
    const Scale y{lo - pad, hi + pad, double(T), ph};
    std::ostringstream s;
    s << "<svg id='depth-chart' xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='"
      << H << "' font-family='sans-serif' font-size='11'><rect width='100%' height='100%' "
      << "fill='white'/><text x='" << L << "' y='16' font-size='13'>parallax per frame, % of the "
      << "width (bar: 0.1 to 99.9 percentile, line: extremes; band: " << limits.to_string()
      << ")</text>";
    const auto band = [&](double a, double b, const char* cls, const char* fill) {
        s << "<rect class='" << cls << "' x='" << L << "' width='" << pw << "' y='" << num(y(b))
          << "' height='" << num(y(a) - y(b)) << "' fill='" << fill << "'/>";
    };
    if (limits.has_excursions())
        band(limits.excursion_min_pct, limits.excursion_max_pct, "qc-excursions", "#eef7ee");
    band(limits.min_pct, limits.max_pct, "qc-limits", "#c8e6c9");
    // Ticks: about six round steps.
    const double span = y.hi - y.lo, raw = span / 6;
    const double p = std::pow(10.0, std::floor(std::log10(raw)));
    const double step = raw <= p ? p : raw <= 2 * p ? 2 * p : raw <= 5 * p ? 5 * p : 10 * p;
    for (double v = std::ceil(y.lo / step) * step; v <= y.hi; v += step)
        s << "<line x1='" << L << "' x2='" << L + pw << "' y1='" << num(y(v)) << "' y2='"
          << num(y(v)) << "' stroke='#e3e6eb'/><text x='" << L - 6 << "' y='" << num(y(v) + 4)
          << "' text-anchor='end'>" << num(v) << "</text>";
    s << "<line class='qc-screen' x1='" << L << "' x2='" << L + pw << "' y1='" << num(y(0))
      << "' y2='" << num(y(0)) << "' stroke='#555' stroke-dasharray='4 3'/>";
    const size_t n = std::max<size_t>(1, frames.size());
    const double bw = pw / double(n);
    const size_t label_every = (n + 14) / 15;
    for (size_t i = 0; i < frames.size(); ++i) {
        const auto& [frame, q] = frames[i];
        const double x = L + bw * (double(i) + 0.5);
        if (i % label_every == 0)
            s << "<text x='" << num(x) << "' y='" << T + ph + 14 << "' text-anchor='middle'>"
              << frame << "</text>";
        if (!std::isfinite(q.pct.min)) continue;
        const char* colour = q.budget_ok ? "#2e7d32" : "#c62828";
        const double w = std::clamp(bw * 0.5, 2.0, 14.0);
        s << "<g class='qc-frame' data-frame='" << frame << "'><title>frame " << frame << ": "
          << num(q.pct.min) << " .. " << num(q.pct.max) << " % (0.1 / 99.9: " << num(q.pct.p001)
          << " / " << num(q.pct.p999) << " %)" << (q.within_limits() ? "" : ", outside the limits")
          << "</title>"
          << "<line x1='" << num(x) << "' x2='" << num(x) << "' y1='" << num(y(q.pct.min))
          << "' y2='" << num(y(q.pct.max)) << "' stroke='" << colour << "'/>"
          << "<rect x='" << num(x - w / 2) << "' width='" << num(w) << "' y='" << num(y(q.pct.p999))
          << "' height='" << num(std::max(1.0, y(q.pct.p001) - y(q.pct.p999))) << "' fill='"
          << colour << "'/>";
        if (!q.window_ok)
            s << "<circle class='qc-violation' cx='" << num(x) << "' cy='" << num(y(q.pct.min))
              << "' r='6' fill='none' stroke='#c62828' stroke-width='2'/>";
        s << "</g>";
    }
    s << "<text x='" << L + pw / 2 << "' y='" << H - 6 << "' text-anchor='middle'>frame (red: "
      << "outside the limits; ring: a window violation)</text></svg>";
    return s.str();
}

std::string qc_histogram_svg(const FrameQc& q) {
    const int W = 160, H = 48;
    const QcLimits& l = q.limits;
    // Bins in view: the histogram's and the limits', with a little room.
    const double bin = FrameQc::kBinPct;
    double first = std::floor(l.min_pct / bin) - 3, last = std::ceil(l.max_pct / bin) + 3;
    if (!q.counts.empty()) {
        first = std::min(first, double(q.first_bin));
        last = std::max(last, double(q.first_bin + int(q.counts.size())));
    }
    const double bins = last - first, bw = W / bins;
    uint64_t top = 1;
    for (uint64_t c : q.counts) top = std::max(top, c);
    std::ostringstream s;
    s << "<svg class='qc-histogram' xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='"
      << H << "'><rect width='100%' height='100%' fill='#f5f6f8'/>";
    for (size_t j = 0; j < q.counts.size(); ++j) {
        if (q.counts[j] == 0) continue;
        const double h = std::max(1.0, (H - 2) * double(q.counts[j]) / double(top));
        const double x = (double(q.first_bin) + double(j) - first) * bw;
        s << "<rect x='" << num(x) << "' y='" << num(H - h) << "' width='" << num(std::max(1.0, bw))
          << "' height='" << num(h) << "' fill='#1565c0'/>";
    }
    for (const double v : {l.min_pct, l.max_pct})
        s << "<line class='qc-limit' x1='" << num((v / bin - first) * bw) << "' x2='"
          << num((v / bin - first) * bw) << "' y1='0' y2='" << H
          << "' stroke='#2e7d32' stroke-width='1.5'/>";
    s << "<line x1='" << num((0 - first) * bw) << "' x2='" << num((0 - first) * bw)
      << "' y1='0' y2='" << H << "' stroke='#555' stroke-dasharray='2 2'/></svg>";
    return s.str();
}

}  // namespace multirig
