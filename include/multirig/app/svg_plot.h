// The pieces of the inline SVG charts the reports draw (analyze's plots, its per-frame chart):
// a data box mapped onto a pixel box, its frame with ticks, and polylines.
#pragma once

#include <span>
#include <sstream>
#include <utility>
#include <string>
#include <vector>

namespace multirig {

/// printf of one number into a string ("%.3f").
std::string fmt(const char* format, double v);

/// Maps a data box onto a pixel box of the SVG.
struct Plot {
    double x0, y0, w, h;        ///< pixels
    double dx0, dx1, dy0, dy1;  ///< data
    double px(double x) const { return x0 + (x - dx0) / (dx1 - dx0) * w; }
    double py(double y) const { return y0 + h - (y - dy0) / (dy1 - dy0) * h; }
};

/// The range of every value of `series`, widened by `margin` of its span on each side (and
/// never empty): a plot's data box.
std::pair<double, double> padded_range(std::span<const std::vector<double>> series,
                                       double margin);

/// A polyline through (xs[i], ys[i]); `css_class` ("" for none) names it for tests and styles.
void polyline(std::ostringstream& s, const Plot& p, const std::vector<double>& xs,
              const std::vector<double>& ys, const char* colour, double width = 1.5,
              const std::string& css_class = "");

/// The box of `p` with its title, axis labels and five ticks on each axis.
void plot_frame(std::ostringstream& s, const Plot& p, const std::string& title,
                const std::string& xl, const std::string& yl);

}  // namespace multirig
