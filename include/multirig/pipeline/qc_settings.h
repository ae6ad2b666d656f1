// What a shot asks of its stereo QC (design.md 11, docs/qc.md): the limits each frame is judged
// against, and the floating window its flat outputs get. Parsed and validated in shot.cpp (the
// shot's "qc" and "output.floating_window" keys); the figures themselves are stereo_qc.h's.
//
// Units: parallax limits in % of the image width W (p / W * 100, p = x_R - x_L in pixels,
// design.md 2: negative in front of the screen); widths in pixels; screen widths in metres.
#pragma once

#include <limits>
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace multirig {

struct QcLimits {
    static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
    /// The eyes' separation the cinema preset keeps the far parallax under (metres).
    static constexpr double kEyeSeparationM = 0.065;
    static constexpr double kCinemaNegativeFactor = 2.5;

    std::string preset = "tv";  ///< "tv", "cinema" or "numbers"
    double min_pct = -1.0;      ///< the nearest a frame's 0.1 percentile may be (< max_pct)
    double max_pct = 2.0;       ///< the farthest its 99.9 percentile may be
    /// The band a frame's extremes may reach (tv: -2.5 .. +4); kNone when the limits have none.
    double excursion_min_pct = -2.5, excursion_max_pct = 4.0;
    double screen_width_m = kNone;   ///< cinema: the screen width
    double negative_factor = kNone;  ///< cinema: min_pct = -negative_factor * max_pct

    /// Sky's 3D technical guidelines (46-70" screens): -1 % .. +2 %, excursions -2.5 % .. +4 %.
    static QcLimits tv();
    /// max_pct = 65 mm / screen width, min_pct = -negative_factor * max_pct; no excursion band.
    /// Both must be > 0 (checked by the shot's parser, which names the key).
    static QcLimits cinema(double screen_width_m, double negative_factor = kCinemaNegativeFactor);
    /// Explicit limits, min_pct < max_pct; no excursion band.
    static QcLimits numbers(double min_pct, double max_pct);

    bool has_excursions() const { return excursion_min_pct == excursion_min_pct; }
    /// "tv: -1 % .. +2 % (excursions -2.5 % .. +4 %)".
    std::string to_string() const;
    nlohmann::json to_json() const;
};

/// output.floating_window: black masks on the left edge of the left eye and the right edge of
/// the right eye of the flat, stereo and preview outputs (the deep output is left as it is).
struct FloatingWindowSetting {
    enum class Mode { None, Width, Auto };
    Mode mode = Mode::None;
    int px = 0;  ///< Mode::Width: both edges' width

    bool on() const { return mode != Mode::None; }
    /// "none", "12 px" or "auto".
    std::string to_string() const;
};

/// The widths a frame's masks have (columns of the left eye's left edge, of the right eye's
/// right edge).
struct FloatingWidths {
    int left_px = 0, right_px = 0;
    bool any() const { return left_px > 0 || right_px > 0; }
};

}  // namespace multirig
