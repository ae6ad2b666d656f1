// TuneSession's views (tune_session.h): what the page draws of a composite.
#include "multirig/app/tune/tune_session.h"

#include <algorithm>
#include <cmath>

#include "multirig/base/echoed.h"
#include "multirig/base/error.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/io/png_writer.h"

namespace multirig {

namespace {

constexpr const char* kViewNames[] = {"anaglyph", "sbs", "left", "right", "difference", "parallax"};

// A diverging map for parallax t in [-1, 1]: blue (in front of the screen) - white - red.
void heat_colour(double t, float* rgb) {
    t = std::clamp(t, -1.0, 1.0);
    const float a = float(1 - std::abs(t));
    rgb[0] = t < 0 ? a : 1.0f;
    rgb[1] = a;
    rgb[2] = t > 0 ? a : 1.0f;
}

// The largest |parallax| of an eye's visible pixels.
double parallax_range(const FlatImage& eye) {
    const int pc = eye.find("parallax"), ac = eye.find("A");
    if (pc < 0 || ac < 0) return 0;
    const Bounds& d = eye.data_window;
    double m = 0;
    for (int y = d.y0; y < d.y1; ++y)
        for (int x = d.x0; x < d.x1; ++x) {
            const float p = eye.at(pc, x, y);
            if (eye.at(ac, x, y) > 0 && std::isfinite(p)) m = std::max(m, double(std::abs(p)));
        }
    return m;
}

// One eye's row r, each `step` columns averaged (in linear light), as 8-bit display codes: the
// builtin sRGB curve from its table, an OpenColorIO transform applied to the averages.
void eye_codes(const FlatImage& eye, int r, int step, int n, const DisplayTransform& display,
               std::vector<float>& lin, unsigned char* out) {
    const int W = eye.data_window.width();
    const int rc = eye.find("R"), gc = eye.find("G"), bc = eye.find("B");
    const float* ch[3] = {rc < 0 ? nullptr : eye.channels[size_t(rc)].values.data(),
                          gc < 0 ? nullptr : eye.channels[size_t(gc)].values.data(),
                          bc < 0 ? nullptr : eye.channels[size_t(bc)].values.data()};
    if (!ch[1]) ch[1] = ch[0];  // a missing G or B is R (as the previews)
    if (!ch[2]) ch[2] = ch[0];
    lin.resize(size_t(3 * n));
    const size_t row = eye.index(0, r);
    for (int ox = 0; ox < n; ++ox) {
        const int x0 = ox * step, x1 = std::min(W, x0 + step);
        for (int c = 0; c < 3; ++c) {
            float sum = 0;
            if (ch[c])
                for (int x = x0; x < x1; ++x) sum += ch[c][row + size_t(x)];
            lin[size_t(3 * ox + c)] = sum / float(x1 - x0);
        }
    }
    display.encode_8bit(lin.data(), size_t(n), out);
}

}  // namespace

const char* to_string(TuneView view) { return kViewNames[int(view)]; }

TuneView parse_tune_view(const std::string& text, const std::string& where) {
    for (int k = 0; k < 6; ++k)
        if (text == kViewNames[k]) return TuneView(k);
    throw Error(where, "must be one of anaglyph, sbs, left, right, difference, parallax, not " +
                           echoed(text));
}

TuneImage TuneSession::view(TuneView view, const FrameImages& eyes, const FrameImages* hard,
                            int column_step) const {
    if (view == TuneView::Difference && !hard)
        throw Error("tune view", "difference needs the hard cut's composite");
    const FlatImage &left = eyes.eyes[0], &right = eyes.eyes[1];
    const int W = left.data_window.width();
    const int step = std::max(1, column_step);
    const int n = (W + step - 1) / step;  // columns of one eye
    TuneImage out;
    out.width = view == TuneView::SideBySide ? 2 * n : n;
    out.height = left.data_window.height();
    out.rgba.assign(size_t(out.width) * size_t(out.height) * 4, 255);
    if (view == TuneView::Parallax) out.parallax_max = parallax_range(left);
    const int pc = left.find("parallax"), ac = left.find("A");
    parallel_rows(0, out.height, options().threads, [&](int r) {
        std::vector<float> lin;
        std::vector<unsigned char> a(size_t(3 * n)), b(size_t(3 * n));
        unsigned char* o = out.rgba.data() + size_t(r) * size_t(out.width) * 4;
        auto put = [&](const unsigned char* rgb, int count) {
            for (int x = 0; x < count; ++x, o += 4) std::copy_n(rgb + 3 * x, 3, o);
        };
        switch (view) {
            case TuneView::Anaglyph:  // red of the left as shown, green and blue of the right
                eye_codes(left, r, step, n, display_, lin, a.data());
                eye_codes(right, r, step, n, display_, lin, b.data());
                for (int x = 0; x < n; ++x) b[size_t(3 * x)] = a[size_t(3 * x)];
                put(b.data(), n);
                break;
            case TuneView::SideBySide:
                eye_codes(left, r, step, n, display_, lin, a.data());
                eye_codes(right, r, step, n, display_, lin, b.data());
                put(a.data(), n);
                put(b.data(), n);
                break;
            case TuneView::Left:
            case TuneView::Right:
                eye_codes(view == TuneView::Left ? left : right, r, step, n, display_, lin,
                          a.data());
                put(a.data(), n);
                break;
            case TuneView::Difference:
                eye_codes(left, r, step, n, display_, lin, a.data());
                eye_codes(hard->eyes[0], r, step, n, display_, lin, b.data());
                for (size_t i = 0; i < a.size(); ++i)
                    a[i] = static_cast<unsigned char>(std::min(255, 4 * std::abs(a[i] - b[i])));
                put(a.data(), n);
                break;
            case TuneView::Parallax:
                for (int ox = 0; ox < n; ++ox, o += 4) {
                    const int x = std::min(W - 1, ox * step);  // the box's first column
                    const float p = pc < 0 ? 0.0f : left.at(pc, x, r);
                    float rgb[3] = {0.1f, 0.1f, 0.1f};
                    if (ac >= 0 && left.at(ac, x, r) > 0 && std::isfinite(p))
                        heat_colour(out.parallax_max > 0 ? p / out.parallax_max : 0, rgb);
                    for (int c = 0; c < 3; ++c) o[c] = quantise_8bit(rgb[c]);
                }
                break;
        }
    });
    return out;
}

}  // namespace multirig
