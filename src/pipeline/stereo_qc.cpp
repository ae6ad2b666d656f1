#include "multirig/pipeline/stereo_qc.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "multirig/base/error.h"
#include "multirig/base/json.h"
#include "multirig/deep/flatten.h"

namespace multirig {

using nlohmann::json;

namespace {

constexpr const char* kEdgeNames[4] = {"left", "right", "top", "bottom"};
enum EdgeIndex { kLeft = 0, kRight = 1, kTop = 2, kBottom = 3 };

// A number or null (NaN).
json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

double number_from(const json& j, const char* key, const std::string& where) {
    if (!j.is_object() || !j.contains(key)) throw Error(json_path(where, key), "missing");
    const json& v = j.at(key);
    if (v.is_null()) return QcLimits::kNone;
    if (!v.is_number()) throw Error(json_path(where, key), "must be a number or null");
    return v.get<double>();
}

template <class T>
T integer_from(const json& j, const char* key, const std::string& where) {
    if (!j.is_object() || !j.contains(key)) throw Error(json_path(where, key), "missing");
    const json& v = j.at(key);
    if (!v.is_number_integer()) throw Error(json_path(where, key), "must be an integer");
    return v.get<T>();
}

bool bool_from(const json& j, const char* key, const std::string& where) {
    if (!j.is_object() || !j.contains(key)) throw Error(json_path(where, key), "missing");
    if (!j.at(key).is_boolean()) throw Error(json_path(where, key), "must be true or false");
    return j.at(key).get<bool>();
}

const json& array_from(const json& j, const char* key, const std::string& where) {
    if (!j.is_object() || !j.contains(key) || !j.at(key).is_array())
        throw Error(json_path(where, key), "must be a list");
    return j.at(key);
}

json range_json(const QcRange& r) {
    return {{"min", number_or_null(r.min)},
            {"max", number_or_null(r.max)},
            {"p001", number_or_null(r.p001)},
            {"p999", number_or_null(r.p999)}};
}

QcRange range_from(const json& j, const char* key, const std::string& where) {
    const std::string w = json_path(where, key);
    if (!j.is_object() || !j.contains(key)) throw Error(w, "missing");
    const json& r = j.at(key);
    return {number_from(r, "min", w), number_from(r, "max", w), number_from(r, "p001", w),
            number_from(r, "p999", w)};
}

// [[a, b), ...] of the set entries of `marks`.
std::vector<std::array<int, 2>> runs(const std::vector<char>& marks) {
    std::vector<std::array<int, 2>> out;
    for (int k = 0; k < int(marks.size()); ++k) {
        if (!marks[size_t(k)]) continue;
        if (!out.empty() && out.back()[1] == k)
            out.back()[1] = k + 1;
        else
            out.push_back({k, k + 1});
    }
    return out;
}

json runs_json(const std::vector<std::array<int, 2>>& r) {
    json out = json::array();
    for (const auto& [a, b] : r) out.push_back({a, b});
    return out;
}

std::vector<std::array<int, 2>> runs_from(const json& j, const char* key,
                                          const std::string& where) {
    std::vector<std::array<int, 2>> out;
    const json& list = array_from(j, key, where);
    for (size_t k = 0; k < list.size(); ++k) {
        const json& r = list[k];
        if (!r.is_array() || r.size() != 2 || !r[0].is_number_integer() ||
            !r[1].is_number_integer())
            throw Error(json_path(where, key) + "[" + std::to_string(k) + "]",
                        "must be a pair of integers [first, end)");
        out.push_back({r[0].get<int>(), r[1].get<int>()});
    }
    return out;
}

}  // namespace

// ---- limits ----------------------------------------------------------------------------------

QcLimits QcLimits::tv() { return QcLimits{}; }

QcLimits QcLimits::cinema(double screen_width_m, double negative_factor) {
    QcLimits l;
    l.preset = "cinema";
    l.screen_width_m = screen_width_m;
    l.negative_factor = negative_factor;
    l.max_pct = 100.0 * kEyeSeparationM / screen_width_m;
    l.min_pct = -negative_factor * l.max_pct;
    l.excursion_min_pct = l.excursion_max_pct = kNone;
    return l;
}

QcLimits QcLimits::numbers(double min_pct, double max_pct) {
    QcLimits l;
    l.preset = "numbers";
    l.min_pct = min_pct;
    l.max_pct = max_pct;
    l.excursion_min_pct = l.excursion_max_pct = kNone;
    return l;
}

std::string QcLimits::to_string() const {
    std::string s = preset;
    if (preset == "cinema") s += " " + format_number(screen_width_m) + " m";
    s += ": " + format_number(min_pct) + " % .. +" + format_number(max_pct) + " %";
    if (has_excursions())
        s += " (excursions " + format_number(excursion_min_pct) + " % .. +" +
             format_number(excursion_max_pct) + " %)";
    return s;
}

json QcLimits::to_json() const {
    json j = {{"preset", preset}, {"min_pct", min_pct}, {"max_pct", max_pct}};
    if (has_excursions()) {
        j["excursion_min_pct"] = excursion_min_pct;
        j["excursion_max_pct"] = excursion_max_pct;
    }
    if (preset == "cinema") {
        j["screen_width_m"] = screen_width_m;
        j["negative_factor"] = negative_factor;
    }
    return j;
}

std::string FloatingWindowSetting::to_string() const {
    switch (mode) {
        case Mode::None:
            return "none";
        case Mode::Width:
            return std::to_string(px) + " px";
        case Mode::Auto:
            return "auto";
    }
    return "none";
}

// ---- the accumulator -------------------------------------------------------------------------

QcAccumulator::QcAccumulator(const Compositor& compositor, const QcLimits& limits,
                             FloatingWidths window)
    : width_(compositor.camera().width),
      height_(compositor.camera().height),
      limits_(limits),
      window_(window),
      bins_(size_t(FrameQc::kLastBin - FrameQc::kFirstBin + 1), 0),
      pct_per_px_(100.0 / double(compositor.camera().width)) {
    const auto& rigs = compositor.rigs();
    for (size_t k = 0; k < rigs.size(); ++k) {
        source_names_.push_back("rig " + rigs[k].name);
        if (k + 1 < rigs.size())
            source_names_.push_back("blend " + rigs[k].name + "-" + rigs[k + 1].name);
    }
    sources_.resize(source_names_.size());
    // Rank floor(0.001 (N - 1)) of at most 2 W H values: the tails hold that many and one more.
    const uint64_t most = 2 * uint64_t(width_) * uint64_t(height_);
    tail_size_ = size_t(most ? (most - 1) / 1000 + 1 : 1);
}

// The per-edge marks and the tails' room, made with the first block rather than up front: a
// frame refused at its first read (a hostile header's width) then never allocates them.
void QcAccumulator::allocate() {
    if (allocated_) return;
    allocated_ = true;
    edges_[kLeft].rows.assign(size_t(height_), 0);
    edges_[kRight].rows.assign(size_t(height_), 0);
    edges_[kTop].rows.assign(size_t(width_), 0);
    edges_[kBottom].rows.assign(size_t(width_), 0);
    low_.reserve(2 * tail_size_);
    high_.reserve(2 * tail_size_);
}

// Each tail takes every value beyond its cut; at twice its size it keeps the tail_size_ most
// extreme (nth_element) and moves its cut to the least of them. Amortized O(1) per value, where
// a heap was O(log n) for every value of a frame whose depth runs the heap's way (a ground seen
// from far to near, top to bottom: 2.2x the whole QC's time).
void QcAccumulator::tail(float p) {
    tail_low(p);
    tail_high(p);
}

inline void QcAccumulator::tail_low(float p) {
    if (p < low_cut_) {
        low_.push_back(p);
        if (low_.size() == 2 * tail_size_) {
            std::nth_element(low_.begin(), low_.begin() + ptrdiff_t(tail_size_ - 1), low_.end());
            low_.resize(tail_size_);
            low_cut_ = low_.back();
        }
    }
}

inline void QcAccumulator::tail_high(float p) {
    if (p > high_cut_) {
        high_.push_back(p);
        if (high_.size() == 2 * tail_size_) {
            std::nth_element(high_.begin(), high_.begin() + ptrdiff_t(tail_size_ - 1), high_.end(),
                             std::greater<float>());
            high_.resize(tail_size_);
            high_cut_ = high_.back();
        }
    }
}

// Inlined into add(): a call per pixel, and floor() as a libm call (no SSE4.1 in the baseline),
// were most of the QC's time.
[[gnu::always_inline]] inline void QcAccumulator::count(float p, float z, int source) {
    min_ = std::min(min_, p);
    max_ = std::max(max_, p);
    ++pixels_;
    tail(p);
    const double pct = double(p) * pct_per_px_;
    // floor(pct / 0.1), clamped to the end bins.
    const double x = std::clamp(pct * (1.0 / FrameQc::kBinPct), double(FrameQc::kFirstBin),
                                double(FrameQc::kLastBin));
    int k = int(x);
    k -= x < double(k) ? 1 : 0;
    ++bins_[size_t(k - FrameQc::kFirstBin)];
    below_ += pct < limits_.min_pct ? 1 : 0;
    above_ += pct > limits_.max_pct ? 1 : 0;
    if (source < 0 || size_t(source) >= sources_.size()) return;
    Source& s = sources_[size_t(source)];
    ++s.pixels;
    s.pmin = std::min(s.pmin, p);
    s.pmax = std::max(s.pmax, p);
    s.zmin = std::min(s.zmin, z);
    s.zmax = std::max(s.zmax, z);
}

void QcAccumulator::add(const std::array<Compositor::EyeRows, 2>& block) {
    add_eye(block, 0);
    add_eye(block, 1);
}

void QcAccumulator::add_eye(const std::array<Compositor::EyeRows, 2>& block, int e) {
    allocate();
    const int W = width_;
    {
        const Compositor::EyeRows& rows = block[size_t(e)];
        const Bounds& d = rows.flat.data_window;
        if (size_t(d.area()) != rows.visible_parallax.size())
            throw Error("stereo QC", "a block without its visible parallax");
        // The masked columns of this eye: [lo, hi) is counted.
        const int lo = e == 0 ? window_.left_px : 0;
        const int hi = e == 1 ? W - window_.right_px : W;
        for (int y = d.y0; y < d.y1; ++y) {
            const size_t row = size_t(y - d.y0) * size_t(W);
            for (int i = lo; i < hi; ++i) {
                const float p = rows.visible_parallax[row + size_t(i)];
                if (!(p == p)) continue;  // not visible
                count(p, rows.visible_depth[row + size_t(i)], rows.visible_source[row + size_t(i)]);
                if (!(p < 0.0f)) continue;
                // Cut by the left edge: the right eye sees the point left of its frame; by the
                // right edge: the left eye sees it right of its frame.
                const double x = i + 0.5;
                Edge* cut = nullptr;
                int need = 0;
                if (e == 0 && x + p < 0.0) cut = &edges_[kLeft], need = i + 1;
                if (e == 1 && x - p > W) cut = &edges_[kRight], need = W - i;
                if (cut) {
                    cut->rows[size_t(y)] = 1;
                    cut->worst = cut->pixels++ ? std::min(cut->worst, p) : p;
                    cut->window = std::max(cut->window, need);
                }
                for (const int edge : {kTop, kBottom}) {
                    if (y != (edge == kTop ? 0 : height_ - 1)) continue;
                    Edge& t = edges_[size_t(edge)];
                    t.rows[size_t(i)] = 1;
                    t.worst = t.pixels++ ? std::min(t.worst, p) : p;
                }
            }
        }
        pixels_all_ += uint64_t(d.area());
    }
}

void QcAccumulator::merge(const QcAccumulator& other) {
    if (!other.allocated_) return;
    allocate();
    for (size_t edge = 0; edge < edges_.size(); ++edge) {
        Edge& t = edges_[edge];
        const Edge& o = other.edges_[edge];
        if (o.pixels == 0) continue;
        for (size_t k = 0; k < t.rows.size(); ++k) t.rows[k] |= o.rows[k];
        t.worst = t.pixels ? std::min(t.worst, o.worst) : o.worst;
        t.window = std::max(t.window, o.window);
        t.pixels += o.pixels;
    }
    for (size_t s = 0; s < sources_.size(); ++s) {
        Source& t = sources_[s];
        const Source& o = other.sources_[s];
        t.pixels += o.pixels;
        t.pmin = std::min(t.pmin, o.pmin);
        t.pmax = std::max(t.pmax, o.pmax);
        t.zmin = std::min(t.zmin, o.zmin);
        t.zmax = std::max(t.zmax, o.zmax);
    }
    // Each tail holds its input's tail_size_ most extreme values (or all of them): their union
    // holds those of both inputs.
    for (const float p : other.low_) tail_low(p);
    for (const float p : other.high_) tail_high(p);
    for (size_t k = 0; k < bins_.size(); ++k) bins_[k] += other.bins_[k];
    pixels_ += other.pixels_;
    pixels_all_ += other.pixels_all_;
    below_ += other.below_;
    above_ += other.above_;
    min_ = std::min(min_, other.min_);
    max_ = std::max(max_, other.max_);
}

FrameQc QcAccumulator::finish() const {
    FrameQc q;
    q.width = width_;
    q.height = height_;
    q.limits = limits_;
    q.window = window_;
    q.pixels = pixels_;
    q.pixels_all = pixels_all_;
    q.below_min = below_;
    q.above_max = above_;
    if (pixels_ > 0) {
        const size_t r = size_t((pixels_ - 1) / 1000);
        std::vector<float> low = low_, high = high_;
        std::sort(low.begin(), low.end());
        std::sort(high.begin(), high.end(), std::greater<float>());
        q.px = {min_, max_, low[r], high[r]};
        const auto pct = [&](double v) { return 100.0 * v / double(width_); };
        q.pct = {pct(q.px.min), pct(q.px.max), pct(q.px.p001), pct(q.px.p999)};
        size_t first = 0, last = bins_.size();
        while (bins_[first] == 0) ++first;
        while (bins_[last - 1] == 0) --last;
        q.first_bin = FrameQc::kFirstBin + int(first);
        q.counts.assign(bins_.begin() + ptrdiff_t(first), bins_.begin() + ptrdiff_t(last));
        q.budget_ok = q.pct.p001 >= limits_.min_pct && q.pct.p999 <= limits_.max_pct &&
                      (!limits_.has_excursions() || (q.pct.min >= limits_.excursion_min_pct &&
                                                     q.pct.max <= limits_.excursion_max_pct));
    }
    for (int edge = 0; edge < 4; ++edge) {
        const Edge& t = edges_[size_t(edge)];
        if (t.pixels == 0) continue;
        WindowViolation v;
        v.edge = kEdgeNames[edge];
        v.severity = edge < kTop ? "violation" : "low";
        (edge < kTop ? v.rows : v.columns) = runs(t.rows);
        if (edge >= kTop) v.rows = {{edge == kTop ? 0 : height_ - 1, edge == kTop ? 1 : height_}};
        v.worst_px = t.worst;
        v.window_px = t.window;
        v.pixels = t.pixels;
        if (edge < kTop) q.window_ok = false;
        q.window_violations.push_back(std::move(v));
    }
    for (size_t s = 0; s < sources_.size(); ++s) {
        const Source& src = sources_[s];
        if (src.pixels == 0) continue;
        q.content.push_back({int(s), source_names_[s], src.pixels,
                             double(src.pixels) / double(pixels_), src.pmin, src.pmax, src.zmin,
                             src.zmax});
    }
    return q;
}

// ---- the frame's figures ---------------------------------------------------------------------

FloatingWidths FrameQc::fix_widths() const {
    FloatingWidths w;
    for (const WindowViolation& v : window_violations) {
        if (v.edge == "left") w.left_px = v.window_px;
        if (v.edge == "right") w.right_px = v.window_px;
    }
    return w;
}

json FrameQc::to_json() const {
    json violations = json::array();
    for (const WindowViolation& v : window_violations) {
        json j = {{"edge", v.edge},         {"severity", v.severity},   {"rows", runs_json(v.rows)},
                  {"worst_px", v.worst_px}, {"window_px", v.window_px}, {"pixels", v.pixels}};
        if (!v.columns.empty()) j["columns"] = runs_json(v.columns);
        violations.push_back(std::move(j));
    }
    json sources = json::array();
    for (const QcContent& c : content)
        sources.push_back(
            {{"source", c.source},
             {"name", c.name},
             {"pixels", c.pixels},
             {"share", c.share},
             {"parallax_px", {{"min", c.parallax_min_px}, {"max", c.parallax_max_px}}},
             {"depth", {{"min", c.depth_min}, {"max", c.depth_max}}}});
    return {{"width", width},
            {"height", height},
            {"limits", limits.to_json()},
            {"floating_window", {{"left_px", window.left_px}, {"right_px", window.right_px}}},
            {"pixels", pixels},
            {"pixels_all", pixels_all},
            {"parallax_px", range_json(px)},
            {"parallax_pct", range_json(pct)},
            {"budget_pct",
             {{"used", number_or_null(pct.p999 - pct.p001)},
              {"limits", limits.max_pct - limits.min_pct}}},
            {"outside_limits",
             {{"below", below_min},
              {"above", above_max},
              {"pixels", below_min + above_max},
              {"share", outside_share()}}},
            {"histogram", {{"bin_pct", kBinPct}, {"first_bin", first_bin}, {"counts", counts}}},
            {"window_violations", violations},
            {"content", sources},
            {"budget_ok", budget_ok},
            {"window_ok", window_ok},
            {"within_limits", within_limits()}};
}

std::vector<std::string> FrameQc::header_number_names() {
    std::vector<std::string> names;
    for (const char* unit : {"px", "pct"})
        for (const char* f : {"min", "max", "p001", "p999"})
            names.push_back(std::string("multirig:qc.parallax_") + unit + "." + f);
    for (const char* n : {"outside_share", "window_left_px", "window_right_px", "within_limits"})
        names.push_back(std::string("multirig:qc.") + n);
    return names;
}

std::map<std::string, double> FrameQc::header_numbers() const {
    const std::vector<std::string> names = header_number_names();
    const FloatingWidths fix = fix_widths();
    const double values[] = {px.min,
                             px.max,
                             px.p001,
                             px.p999,
                             pct.min,
                             pct.max,
                             pct.p001,
                             pct.p999,
                             outside_share(),
                             double(fix.left_px),
                             double(fix.right_px),
                             within_limits() ? 1.0 : 0.0};
    static_assert(std::size(values) == 12);
    std::map<std::string, double> out;
    for (size_t k = 0; k < names.size(); ++k) out[names[k]] = values[k];
    return out;
}

FrameQc frame_qc_from_json(const json& j, const std::string& where) {
    if (!j.is_object()) throw Error(where, "must be an object");
    FrameQc q;
    q.width = integer_from<int>(j, "width", where);
    q.height = integer_from<int>(j, "height", where);
    const std::string lw = json_path(where, "limits");
    if (!j.contains("limits") || !j.at("limits").is_object()) throw Error(lw, "must be an object");
    const json& l = j.at("limits");
    q.limits.preset = json_string(l, "preset", lw);
    q.limits.min_pct = number_from(l, "min_pct", lw);
    q.limits.max_pct = number_from(l, "max_pct", lw);
    q.limits.excursion_min_pct = json_number_or(l, "excursion_min_pct", QcLimits::kNone, lw);
    q.limits.excursion_max_pct = json_number_or(l, "excursion_max_pct", QcLimits::kNone, lw);
    const std::string fw = json_path(where, "floating_window");
    if (!j.contains("floating_window")) throw Error(fw, "missing");
    q.window.left_px = integer_from<int>(j.at("floating_window"), "left_px", fw);
    q.window.right_px = integer_from<int>(j.at("floating_window"), "right_px", fw);
    q.pixels = integer_from<uint64_t>(j, "pixels", where);
    q.pixels_all = integer_from<uint64_t>(j, "pixels_all", where);
    q.px = range_from(j, "parallax_px", where);
    q.pct = range_from(j, "parallax_pct", where);
    const std::string ow = json_path(where, "outside_limits");
    if (!j.contains("outside_limits")) throw Error(ow, "missing");
    q.below_min = integer_from<uint64_t>(j.at("outside_limits"), "below", ow);
    q.above_max = integer_from<uint64_t>(j.at("outside_limits"), "above", ow);
    const std::string hw = json_path(where, "histogram");
    if (!j.contains("histogram")) throw Error(hw, "missing");
    q.first_bin = integer_from<int>(j.at("histogram"), "first_bin", hw);
    for (const json& c : array_from(j.at("histogram"), "counts", hw)) {
        if (!c.is_number_unsigned()) throw Error(json_path(hw, "counts"), "must be counts");
        q.counts.push_back(c.get<uint64_t>());
    }
    const json& violations = array_from(j, "window_violations", where);
    for (size_t k = 0; k < violations.size(); ++k) {
        const std::string vw =
            json_path(where, "window_violations") + "[" + std::to_string(k) + "]";
        const json& v = violations[k];
        WindowViolation out;
        out.edge = json_string(v, "edge", vw);
        out.severity = json_string(v, "severity", vw);
        out.rows = runs_from(v, "rows", vw);
        if (v.contains("columns")) out.columns = runs_from(v, "columns", vw);
        out.worst_px = number_from(v, "worst_px", vw);
        out.window_px = integer_from<int>(v, "window_px", vw);
        out.pixels = integer_from<uint64_t>(v, "pixels", vw);
        q.window_violations.push_back(std::move(out));
    }
    const json& content = array_from(j, "content", where);
    for (size_t k = 0; k < content.size(); ++k) {
        const std::string cw = json_path(where, "content") + "[" + std::to_string(k) + "]";
        const json& c = content[k];
        QcContent out;
        out.source = integer_from<int>(c, "source", cw);
        out.name = json_string(c, "name", cw);
        out.pixels = integer_from<uint64_t>(c, "pixels", cw);
        out.share = number_from(c, "share", cw);
        const QcRange p{number_from(c.value("parallax_px", json()), "min", cw),
                        number_from(c.value("parallax_px", json()), "max", cw)};
        out.parallax_min_px = p.min;
        out.parallax_max_px = p.max;
        out.depth_min = number_from(c.value("depth", json()), "min", cw);
        out.depth_max = number_from(c.value("depth", json()), "max", cw);
        q.content.push_back(std::move(out));
    }
    q.budget_ok = bool_from(j, "budget_ok", where);
    q.window_ok = bool_from(j, "window_ok", where);
    return q;
}

// ---- the floating window ---------------------------------------------------------------------

void apply_floating_window(std::array<Compositor::EyeRows, 2>& block,
                           const FloatingWidths& window) {
    for (int e = 0; e < 2; ++e) {
        Compositor::EyeRows& rows = block[size_t(e)];
        FlatImage& flat = rows.flat;
        const Bounds& d = flat.data_window;
        const int W = d.width();
        const int lo = e == 0 ? 0 : W - std::clamp(window.right_px, 0, W);
        const int hi = e == 0 ? std::clamp(window.left_px, 0, W) : W;
        if (lo >= hi) continue;
        for (size_t c = 0; c < flat.channels.size(); ++c) {
            const std::string& name = flat.channels[c].spec.name;
            const float v = name == "A" ? 1.0f : name == "Z" ? kEmptyDepth : 0.0f;
            for (int y = d.y0; y < d.y1; ++y)
                for (int i = d.x0 + lo; i < d.x0 + hi; ++i) flat.at(int(c), i, y) = v;
        }
        for (int y = d.y0; y < d.y1; ++y) {
            const size_t row = size_t(y - d.y0) * size_t(W);
            for (int i = lo; i < hi; ++i) {
                rows.visible_parallax[row + size_t(i)] = Compositor::kNotVisible;
                rows.visible_depth[row + size_t(i)] = Compositor::kNotVisible;
                rows.visible_source[row + size_t(i)] = -1;
            }
        }
    }
}

}  // namespace multirig
