// Stereo QC of a composited frame, measured from the composite itself (design.md 11, docs/qc.md).
//
// The composite knows the parallax of what every pixel shows (Compositor::EyeRows::
// visible_parallax: the composite's curve at the depth of the first sample that takes the ray's
// alpha to 0.5), so the figures are exact, not estimated by matching the two images. A
// QcAccumulator takes the composited blocks of both eyes (a FrameSession sink: every composite
// runs one, FrameResult::qc) and costs one pass over them; finish() gives the frame's FrameQc.
//
// What is counted: every pixel of both eyes whose ray reaches alpha 0.5 ("visible"), outside the
// floating window's masks. Units: parallax p in pixels (p = x_R - x_L, negative in front of the
// screen, design.md 2) and in % of the width W (100 p / W).
// - Extremes and percentiles: p001 is the value at nearest rank floor(0.001 (N - 1)) of the N
//   counted values in increasing order, p999 at rank N - 1 - floor(0.001 (N - 1)); exact (the
//   accumulator keeps the 0.1 % tails: at most 0.4 % of the pixels, as floats).
// - Histogram: counts in bins of 0.1 % of the width, bin k = [0.1 k, 0.1 (k+1)) %; the end bins
//   (k = -1000, 999) also hold everything beyond -100 % / +100 %.
// - Window violations (left and right edges): a left-eye pixel at column i whose point the right
//   eye would see left of its frame (i + 0.5 + p < 0), or a right-eye pixel whose point the left
//   eye would see right of its frame (i + 0.5 - p > W): content in front of the screen cut by
//   the edge. window_px is the floating-window width that masks every such pixel (the largest
//   i + 1, or W - i), at most ceil(|worst_px|). The criterion does not depend on the masks, so
//   the QC of a masked output counts only what the masks leave. Top and bottom edges: visible
//   pixels with p < 0 in the first or last row, severity "low" (no floating window fixes them;
//   they do not fail the limits).
// - Content per source: the pixels whose visible sample came from each rig's straight segment or
//   each blend (Compositor::segment_source / blend_source), their share, parallax and depth.
// - Verdict: budget_ok when p001 >= min_pct and p999 <= max_pct (and the extremes lie inside the
//   excursion band, when the limits have one); window_ok when no left or right violation;
//   within_limits when both.
//
// Thread safety: a QcAccumulator is fed by one thread (blocks in row order, as FrameSession
// hands them); FrameQc is a plain value. The two eyes may go to two accumulators on two threads
// (add_eye), merged before finish(): every figure is a count, an extreme, a union of marks or
// the tails' union, so the merged figures are those of one accumulator, exactly.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "multirig/pipeline/compositor.h"
#include "multirig/pipeline/qc_settings.h"

namespace multirig {

/// A range of figures in px or %: the extremes and the 0.1 / 99.9 percentiles (NaN: no pixel).
struct QcRange {
    double min = QcLimits::kNone, max = QcLimits::kNone;
    double p001 = QcLimits::kNone, p999 = QcLimits::kNone;
};

struct WindowViolation {
    std::string edge;      ///< "left", "right", "top", "bottom"
    std::string severity;  ///< "violation" (left, right) or "low" (top, bottom)
    /// Half-open ranges [a, b): of rows holding violating pixels (left, right), of columns
    /// (top, bottom).
    std::vector<std::array<int, 2>> rows, columns;
    double worst_px = 0.0;  ///< the most negative parallax of the violating pixels
    int window_px = 0;      ///< the floating-window width that fixes it (0: top, bottom)
    uint64_t pixels = 0;
};

/// The visible pixels of one source (a rig's straight segment or a blend).
struct QcContent {
    int source = 0;    ///< Compositor::segment_source(k) or blend_source(m)
    std::string name;  ///< "rig <name>" or "blend <near>-<far>"
    uint64_t pixels = 0;
    double share = 0.0;  ///< of the counted pixels
    double parallax_min_px = QcLimits::kNone, parallax_max_px = QcLimits::kNone;
    double depth_min = QcLimits::kNone, depth_max = QcLimits::kNone;
};

struct FrameQc {
    static constexpr double kBinPct = 0.1;
    static constexpr int kFirstBin = -1000, kLastBin = 999;

    int width = 0, height = 0;
    QcLimits limits;
    FloatingWidths window;    ///< the masks of the output measured (not counted)
    uint64_t pixels = 0;      ///< counted: visible, both eyes, outside the masks
    uint64_t pixels_all = 0;  ///< both eyes' pixels of the rows composited
    QcRange px, pct;
    uint64_t below_min = 0, above_max = 0;           ///< counted pixels outside [min_pct, max_pct]
    int first_bin = 0;                               ///< histogram: counts[j] is bin first_bin + j
    std::vector<uint64_t> counts;                    ///< from the first to the last non-empty bin
    std::vector<WindowViolation> window_violations;  ///< left, right, top, bottom (those found)
    std::vector<QcContent> content;                  ///< per source with pixels, front to back
    bool budget_ok = true, window_ok = true;

    bool within_limits() const { return budget_ok && window_ok; }
    /// The floating-window widths that fix the left / right violations (0: none).
    FloatingWidths fix_widths() const;
    double outside_share() const {
        return pixels ? double(below_min + above_max) / double(pixels) : 0.0;
    }
    /// The --stats / stamp object (docs/qc.md lists every key).
    nlohmann::json to_json() const;
    /// The outputs' multirig:qc.* header attributes (doubles; NaN where there is no pixel).
    std::map<std::string, double> header_numbers() const;
    /// The names header_numbers gives (written as placeholders when a file is opened).
    static std::vector<std::string> header_number_names();
};

/// Reads back what FrameQc::to_json wrote, the fields the qc command prints; Error(where, ...)
/// naming the first field missing or of the wrong type.
FrameQc frame_qc_from_json(const nlohmann::json& j, const std::string& where);

class QcAccumulator {
  public:
    /// For frames of `compositor` (its camera's size, its rigs and blends name the sources),
    /// judged by `limits`; `window`: the masks the blocks carry (their columns are not counted).
    QcAccumulator(const Compositor& compositor, const QcLimits& limits, FloatingWidths window = {});
    /// One composited block of both eyes (out[eye_index(e)]), in row order.
    void add(const std::array<Compositor::EyeRows, 2>& block);
    /// Eye e (eye_index) of the block alone: add() is add_eye(block, 0) and add_eye(block, 1).
    void add_eye(const std::array<Compositor::EyeRows, 2>& block, int e);
    /// Takes in `other`'s pixels (an accumulator of the same compositor, limits and window that
    /// was fed other blocks or eyes): finish() then gives the figures of both inputs together.
    void merge(const QcAccumulator& other);
    FrameQc finish() const;

  private:
    static constexpr float kInf = std::numeric_limits<float>::infinity();
    struct Source {
        uint64_t pixels = 0;
        float pmin = kInf, pmax = -kInf, zmin = kInf, zmax = -kInf;
    };
    struct Edge {
        std::vector<char> rows;  // left/right: per row; top/bottom: per column
        float worst = 0.0f;
        int window = 0;
        uint64_t pixels = 0;
    };
    void allocate();
    void count(float p, float z, int source);
    void tail(float p);
    void tail_low(float p);
    void tail_high(float p);

    int width_, height_;
    QcLimits limits_;
    FloatingWidths window_;
    std::vector<std::string> source_names_;
    std::vector<Source> sources_;
    std::array<Edge, 4> edges_;  // left, right, top, bottom
    bool allocated_ = false;     // edges_' marks and the tails' room (allocate())
    size_t tail_size_;           // values kept of each tail
    // The smallest and the largest values so far (at least tail_size_ each, once there are that
    // many; unordered), and the cuts a value must pass to join them.
    std::vector<float> low_, high_;
    float low_cut_ = std::numeric_limits<float>::infinity();
    float high_cut_ = -std::numeric_limits<float>::infinity();
    std::vector<uint64_t> bins_;  // kFirstBin .. kLastBin
    uint64_t pixels_ = 0, pixels_all_ = 0, below_ = 0, above_ = 0;
    double pct_per_px_;  // 100 / W
    float min_ = kInf, max_ = -kInf;
};

/// Masks `block` with `window`: the left eye's columns [0, left_px) and the right eye's
/// [W - right_px, W) get every colour channel 0, A 1 (an opaque black window), Z +inf (no scene
/// depth) and parallax 0, and are not visible to the QC (visible_* cleared). The deep rows are
/// left as they are.
void apply_floating_window(std::array<Compositor::EyeRows, 2>& block, const FloatingWidths& window);

}  // namespace multirig
