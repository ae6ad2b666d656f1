#include "multirig/app/tune_session.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <tuple>

#include "multirig/app/analysis_report.h"
#include "multirig/base/echoed.h"
#include "multirig/base/error.h"
#include "multirig/base/json.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/base/regular_file.h"
#include "multirig/io/output_file.h"
#include "multirig/io/png_writer.h"
#include "multirig/pipeline/frame_outputs.h"

namespace multirig {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kViewNames[] = {"anaglyph", "sbs", "left", "right", "difference", "parallax"};

// The control a message is about: its JSON path without the shot file ("blends[0].start").
std::string field_of(const std::string& where, const std::string& file) {
    std::string f = where.rfind(file, 0) == 0 ? where.substr(file.size()) : where;
    while (!f.empty() && (f[0] == ':' || f[0] == ' ')) f.erase(0, 1);
    return f;
}

// One key for a list of blends (every key given).
std::string blends_key(const std::vector<BlendSettings>& blends) {
    json j = json::array();
    for (const BlendSettings& b : blends) j.push_back(blend_settings_json(b));
    return j.dump();
}

// The largest tension in (0, b.tension) whose p_c(z) is monotone (bisection on analyze_blend),
// or 0 when even a small one reverses depth.
double largest_monotone_tension(const Camera& camera, const Rig& near, const Rig& far,
                                BlendSettings b) {
    double lo = 0, hi = b.tension;
    for (int k = 0; k < 24; ++k) {
        b.tension = 0.5 * (lo + hi);
        (analyze_blend(BlendGeometry(camera, near, far, b), 128).monotone ? lo : hi) = b.tension;
    }
    return lo;
}

// Log-spaced histogram of the depth of the first visible sample (the Z channel where A > 0) of
// both eyes, to its 99.5th percentile: {"edges": [n + 1 depths], "counts": [n]}; empty lists
// when nothing is visible.
json depth_histogram(const FrameImages& images, int bins = 64) {
    std::vector<float> z;
    for (const FlatImage& eye : images.eyes) {
        const int zc = eye.find("Z"), ac = eye.find("A");
        if (zc < 0 || ac < 0) continue;
        const auto& zs = eye.channels[size_t(zc)].values;
        const auto& as = eye.channels[size_t(ac)].values;
        for (size_t i = 0; i < zs.size(); ++i)
            if (as[i] > 0 && std::isfinite(zs[i]) && zs[i] > 0) z.push_back(zs[i]);
    }
    json out{{"edges", json::array()}, {"counts", json::array()}};
    if (z.empty()) return out;
    // Up to the 99.5th percentile (a far backdrop would squeeze the rest into a few bins); the
    // depths beyond count in the last bin.
    const auto top = z.begin() + ptrdiff_t(double(z.size() - 1) * 0.995);
    std::nth_element(z.begin(), top, z.end());
    const double lo = std::log(double(*std::min_element(z.begin(), z.end())));
    const double hi = std::max(lo + 1e-6, std::log(double(*top) * 1.0001));
    std::vector<int> counts(size_t(bins), 0);
    for (const float v : z) {
        const int k = int((std::log(double(v)) - lo) / (hi - lo) * bins);
        ++counts[size_t(std::clamp(k, 0, bins - 1))];
    }
    for (int k = 0; k <= bins; ++k) out["edges"].push_back(std::exp(lo + (hi - lo) * k / bins));
    out["counts"] = counts;
    return out;
}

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

// The indent of a JSON file's text (the spaces before its second line's first key), for a Save
// that changes as few bytes as it can; -1 (one line) when it has no line break inside.
int json_indent(const std::string& text) {
    const size_t nl = text.find('\n');
    if (nl == std::string::npos || nl + 1 >= text.size()) return -1;
    size_t k = nl + 1;
    while (k < text.size() && text[k] == ' ') ++k;
    return int(k - nl - 1);
}

// Where the values of a JSON text lie, so that Save changes the bytes of the values it changes and
// nothing else (the file's layout, comments in strings, number spellings stay). The text is valid
// JSON (parsed before); every loop still stops at its end.
class JsonSpans {
  public:
    explicit JsonSpans(const std::string& text) : t_(text) {}
    struct Span {
        size_t begin = 0, end = 0;
    };
    /// The value that starts at or after `at`.
    Span value(size_t at) const {
        size_t i = skip_space(at);
        const size_t b = i;
        i = skip_value(i);
        return {b, i};
    }
    /// The members of the object at `object`: (key, value span), in order.
    std::vector<std::pair<std::string, Span>> members(Span object) const {
        std::vector<std::pair<std::string, Span>> out;
        size_t i = skip_space(object.begin + 1);
        while (i < object.end && t_[i] == '"') {
            const size_t k = skip_string(i);
            const std::string key = json::parse(t_.substr(i, k - i)).get<std::string>();
            i = skip_space(k) + 1;  // ':'
            const Span v = value(i);
            out.emplace_back(key, v);
            i = skip_space(v.end);
            if (i < object.end && t_[i] == ',') i = skip_space(i + 1);
        }
        return out;
    }
    /// The elements of the array at `array`.
    std::vector<Span> elements(Span array) const {
        std::vector<Span> out;
        size_t i = skip_space(array.begin + 1);
        while (i < array.end && t_[i] != ']') {
            out.push_back(value(i));
            i = skip_space(out.back().end);
            if (i < array.end && t_[i] == ',') ++i;
        }
        return out;
    }

  private:
    size_t skip_space(size_t i) const {
        while (i < t_.size() && std::isspace(static_cast<unsigned char>(t_[i]))) ++i;
        return i;
    }
    size_t skip_string(size_t i) const {
        for (++i; i < t_.size() && t_[i] != '"'; ++i)
            if (t_[i] == '\\') ++i;
        return std::min(t_.size(), i + 1);
    }
    size_t skip_value(size_t i) const {
        if (i >= t_.size()) return i;
        if (t_[i] == '"') return skip_string(i);
        if (t_[i] == '{' || t_[i] == '[') {
            int depth = 0;
            for (; i < t_.size(); ++i) {
                const char c = t_[i];
                if (c == '"')
                    i = skip_string(i) - 1;
                else if (c == '{' || c == '[')
                    ++depth;
                else if ((c == '}' || c == ']') && --depth == 0)
                    return i + 1;
            }
            return i;
        }
        while (i < t_.size() && !std::strchr(",}] \t\r\n", t_[i])) ++i;
        return i;
    }
    const std::string& t_;
};

// `text` with blends[m][key] = value for each edit, changing only those values' bytes (a key
// the blend lacks is added after its last member, laid out as that member is).
std::string edit_blend_keys(const std::string& text,
                            const std::vector<std::tuple<size_t, std::string, json>>& edits) {
    const JsonSpans spans(text);
    const JsonSpans::Span root = spans.value(0);
    JsonSpans::Span blends{};
    for (const auto& [key, span] : spans.members(root))
        if (key == "blends") blends = span;
    const auto list = spans.elements(blends);
    struct Replace {
        size_t at, length;
        std::string with;
    };
    std::vector<Replace> out;
    for (const auto& edit : edits) {
        // Not a structured binding: clang 14 (the fuzz build) cannot capture one in a lambda.
        const size_t m = std::get<0>(edit);
        const std::string& key = std::get<1>(edit);
        const json& value = std::get<2>(edit);
        const auto members = spans.members(list.at(m));
        const auto hit = std::find_if(members.begin(), members.end(),
                                      [&](const auto& kv) { return kv.first == key; });
        if (hit != members.end()) {
            out.push_back({hit->second.begin, hit->second.end - hit->second.begin, value.dump()});
            continue;
        }
        std::string sep = ", ";
        size_t at = list.at(m).begin + 1;
        if (!members.empty()) {
            // The layout of the last member: the spaces (and line break) before its key.
            const size_t key_at = text.rfind('"', text.rfind(':', members.back().second.begin) - 1);
            const size_t q = text.rfind('"', key_at - 1);
            size_t ws = q;
            while (ws > 0 && std::isspace(static_cast<unsigned char>(text[ws - 1]))) --ws;
            const std::string before = text.substr(ws, q - ws);
            sep = "," + (before.empty() ? std::string(" ") : before);
            at = members.back().second.end;
        } else {
            sep = "";
        }
        out.push_back({at, 0, sep + json(key).dump() + ": " + value.dump()});
    }
    std::sort(out.begin(), out.end(),
              [](const Replace& a, const Replace& b) { return a.at > b.at; });
    std::string result = text;
    for (const Replace& r : out) result.replace(r.at, r.length, r.with);
    return result;
}

std::vector<std::string> split_lines(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

}  // namespace

const char* to_string(TuneView view) { return kViewNames[int(view)]; }

TuneView parse_tune_view(const std::string& text, const std::string& where) {
    for (int k = 0; k < 6; ++k)
        if (text == kViewNames[k]) return TuneView(k);
    throw Error(where, "must be one of anaglyph, sbs, left, right, difference, parallax, not " +
                           echoed(text));
}

TuneSession::TuneSession(const std::string& shot_file, int frame, const FrameJobOptions& options)
    : frame_(frame) {
    file_shot_ = std::make_unique<Shot>(load_shot(shot_file, frame));
    // The heat map needs the parallax channel; it changes no other channel (compositor.h).
    session_shot_ = std::make_unique<Shot>(*file_shot_);
    session_shot_->output.parallax = true;
    session_ = std::make_unique<FrameSession>(*session_shot_, frame, options, SessionRows::Keep);
    display_ = options.display ? *options.display : DisplayTransform::open(file_shot_->output.ocio);
    saved_ = file_shot_->blends;
    histogram_ = depth_histogram(*composite(saved_, {}, options.cancel));
}

TuneSession::~TuneSession() = default;

int TuneSession::width() const { return shot_camera(session_->shot()).width; }
int TuneSession::height() const { return shot_camera(session_->shot()).height; }

int TuneSession::preview_step() const {
    return std::clamp(int(std::ceil(full_seconds_ / kPreviewSeconds)), 1, kPreviewMaxStep);
}

json TuneSession::state() const {
    json rigs = json::array();
    // The frame's own values (frame_rigs.h): typed, or read from its renders' headers.
    for (const ShotRig& r : session_->shot().rigs)
        rigs.push_back({{"name", r.rig.name},
                        {"interaxial", r.rig.interaxial},
                        {"convergence", r.convergence ? json(*r.convergence) : json(nullptr)},
                        {"hit_px", r.rig.hit_px}});
    json saved = json::array();
    for (const BlendSettings& b : saved_) saved.push_back(blend_settings_json(b));
    return {{"shot", file_shot_->file},
            {"frame", frame_},
            {"width", width()},
            {"height", height()},
            {"threads", options().threads},
            {"display", display_.description()},
            {"rigs", rigs},
            {"saved", {{"blends", saved}}},
            {"histogram", histogram_},
            {"full_ms", 1000 * full_seconds_},
            {"preview_step", preview_step()},
            // The stereo QC comes with each full-frame image (/api/render's "qc"), of the
            // values shown: none before the first.
            {"qc", nullptr}};
}

TuneCheck TuneSession::check(const json& values) const {
    TuneCheck out;
    const std::string& file = file_shot_->file;
    const std::string root = file + ":";
    auto refuse = [&](const Error& e) {
        out.refusals.push_back({field_of(e.where(), file), e.what()});
    };
    const size_t n = file_shot_->rigs.size() - 1;
    if (!values.is_object() || !values.contains("blends") || !values.at("blends").is_array() ||
        values.at("blends").size() != n) {
        refuse(
            Error(json_path(root, "blends"),
                  "must be an array with one blend per pair of rigs (" + std::to_string(n) + ")"));
        return out;
    }
    for (size_t m = 0; m < n; ++m) {
        try {
            out.blends.push_back(parse_blend_settings(
                values.at("blends")[m], json_path(root, "blends[" + std::to_string(m) + "]")));
        } catch (const Error& e) {
            refuse(e);
        }
    }
    const Camera& camera = shot_camera(session_->shot());
    const std::vector<Rig> rigs = session_->shot().rig_list();
    try {
        if (out.ok()) validate_blends(camera, rigs, out.blends, options().allow_inconsistent, root);
    } catch (const Error& e) {
        refuse(e);
    }
    if (!out.ok()) {
        out.blends.clear();
        return out;
    }
    const ShotAnalysis a = analyze_shot(camera, rigs, out.blends, 128);
    out.analysis = analysis_json(a);
    // A tension that reverses depth (analyze's verdict) is refused, with the range that is not.
    for (size_t m = 0; m < n; ++m) {
        const BlendSettings& b = out.blends[m];
        const ParallaxCurve& c = a.curves[m];
        if (b.shape != RayShape::Bezier || c.monotone) continue;
        std::string where = json_path(root, "blends[" + std::to_string(m) + "].tension");
        std::string what = format_number(b.tension) + " reverses depth: p_c falls over z";
        for (const auto& [z0, z1] : c.reversals)
            what += " [" + format_number(z0) + ", " + format_number(z1) + "]";
        const double t = largest_monotone_tension(camera, rigs[m], rigs[m + 1], b);
        what += t > 0 ? " (multirig analyze); at most " + format_number(t) + " keeps it monotone"
                      : " (multirig analyze)";
        refuse(Error(where, what));
    }
    if (!out.ok()) out.blends.clear();
    return out;
}

std::shared_ptr<const FrameImages> TuneSession::composite(const std::vector<BlendSettings>& blends,
                                                          const RowSubset& rows,
                                                          const CancelFlag* cancel) {
    const std::string key = blends_key(blends);
    if (rows.all()) {
        const auto hit = std::find_if(cache_.begin(), cache_.end(),
                                      [&](const Cached& c) { return c.key == key; });
        if (hit != cache_.end()) {
            std::rotate(cache_.begin(), hit, hit + 1);
            return cache_.front().images;
        }
    }
    // FrameSession::images' steps, each eye holding the subset's rows only: a preview neither
    // allocates nor clears a whole frame.
    auto images = std::make_shared<FrameImages>();
    images->result = session_->new_result();
    const auto t0 = std::chrono::steady_clock::now();
    in_thread_arena(options().threads, [&] {
        const Compositor c = session_->compositor(blends, false, images->result);
        const FrameChannels ch = session_->channels(c, images->result);
        const int W = width(), H = height();
        for (FlatImage& eye : images->eyes)
            eye = make_flat_image({0, 0, W, H}, {0, 0, W, rows.count(H)}, ch.flat);
        const BlockSink copy = [&](const std::array<Compositor::EyeRows, 2>& out) {
            for (size_t e = 0; e < 2; ++e) {
                const FlatImage& block = out[e].flat;
                FlatImage& eye = images->eyes[e];
                for (int y = block.data_window.y0; y < block.data_window.y1; ++y) {
                    if (!rows.has(y)) continue;
                    const int r = (y - rows.first) / rows.step;
                    for (size_t k = 0; k < block.channels.size(); ++k)
                        std::copy_n(block.channels[k].values.begin() + ptrdiff_t(block.index(0, y)),
                                    W, eye.channels[k].values.begin() + ptrdiff_t(eye.index(0, r)));
                }
            }
        };
        session_->composite(c, rows, {copy}, cancel, images->result);
    });
    images->result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (rows.all()) {
        full_seconds_ = images->result.seconds;
        cache_.insert(cache_.begin(), {key, images});
        if (cache_.size() > kTuneCachedImages) cache_.resize(kTuneCachedImages);
    }
    return images;
}

std::vector<BlendSettings> TuneSession::hard_cut(std::vector<BlendSettings> blends) {
    for (BlendSettings& b : blends) b.shape = RayShape::Hard;
    return blends;
}

namespace {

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
    if (display.builtin()) {
        const Srgb8Table& table = srgb_table();
        for (int i = 0; i < 3 * n; ++i) out[i] = table(lin[size_t(i)]);
        return;
    }
    display.apply(lin.data(), size_t(n));
    for (int i = 0; i < 3 * n; ++i) out[i] = quantise_8bit(lin[size_t(i)]);
}

}  // namespace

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

TuneSession::SaveDraft TuneSession::draft_save(const std::vector<BlendSettings>& blends,
                                               const std::string& name) const {
    SaveDraft d;
    d.blends = blends;
    d.file = file_shot_->file;
    if (!name.empty()) {
        // Save as: a bare name beside the shot file, under the output rules (docs/shot-file.md).
        if (name.find('/') != std::string::npos || name == "." || name == "..")
            throw Error("save as",
                        "a bare file name in the shot's folder, not a path: " + echoed(name));
        check_output_name(name, {".json"}, "save as");
        d.file = (fs::path(file_shot_->file).parent_path() / name).string();
        ShotFiles files = shot_files(*file_shot_, frame_);
        files.outputs.push_back({"save as", d.file, name});
        check_distinct_files(files.outputs, files.inputs);
        std::error_code ec;
        if (fs::exists(d.file, ec))
            throw Error("save as", echoed(name) + " exists: Save as writes a new shot file");
    }
    const std::string before =
        read_regular_file(file_shot_->file, kJsonFileMaxBytes, "a shot file");
    nlohmann::ordered_json j;
    try {
        j = nlohmann::ordered_json::parse(before);
    } catch (const nlohmann::json::exception&) {
        throw Error(file_shot_->file, "is no longer valid JSON: it changed since tune read it");
    }
    if (!j.contains("blends") || !j["blends"].is_array() || j["blends"].size() != blends.size())
        throw Error(file_shot_->file, "its blends changed since tune read it");
    std::vector<std::tuple<size_t, std::string, json>> edits;
    for (size_t m = 0; m < blends.size(); ++m) {
        const json now = blend_settings_json(blends[m]), was = blend_settings_json(saved_[m]);
        for (const auto& [key, value] : now.items()) {
            if (value == was.at(key)) continue;
            j["blends"][m][key] = value;
            edits.emplace_back(m, key, value);
            d.changed.push_back("blends[" + std::to_string(m) + "]." + key + ": " +
                                was.at(key).dump() + " -> " + value.dump());
        }
    }
    // The file's own bytes with only the changed values edited; should that not read back as
    // the intended JSON (it always should), the whole file laid out again instead.
    d.text = edit_blend_keys(before, edits);
    try {
        if (nlohmann::ordered_json::parse(d.text) != j) d.text = j.dump(json_indent(before)) + "\n";
    } catch (const nlohmann::json::exception&) {
        d.text = j.dump(json_indent(before)) + "\n";
    }
    // The shot's own parser has the last word on what is written.
    const Shot check = parse_shot(json::parse(d.text), d.file, frame_);
    validate_shot(check, options().allow_inconsistent);
    d.diff = line_diff(before, d.text);
    return d;
}

void TuneSession::save(const SaveDraft& draft) {
    write_text_file(draft.file, draft.text);
    saved_ = draft.blends;
    file_shot_->file = draft.file;
    file_shot_->blends = draft.blends;
}

std::string line_diff(const std::string& before, const std::string& after) {
    const std::vector<std::string> a = split_lines(before), b = split_lines(after);
    // Longest common subsequence of lines; shot files are a few hundred lines at most.
    if (a.size() * b.size() > size_t(4) << 20) return "(too long to compare)\n";
    std::vector<std::vector<int>> l(a.size() + 1, std::vector<int>(b.size() + 1, 0));
    for (size_t i = a.size(); i-- > 0;)
        for (size_t k = b.size(); k-- > 0;)
            l[i][k] = a[i] == b[k] ? l[i + 1][k + 1] + 1 : std::max(l[i + 1][k], l[i][k + 1]);
    std::string out;
    size_t i = 0, k = 0;
    bool in_change = false;
    while (i < a.size() || k < b.size()) {
        if (i < a.size() && k < b.size() && a[i] == b[k]) {
            in_change = false;
            ++i, ++k;
            continue;
        }
        if (!in_change) {
            out += "@@ line " + std::to_string(i + 1) + "\n";
            if (i > 0) out += "  " + a[i - 1] + "\n";
            in_change = true;
        }
        if (k >= b.size() || (i < a.size() && l[i + 1][k] >= l[i][k + 1]))
            out += "- " + a[i++] + "\n";
        else
            out += "+ " + b[k++] + "\n";
    }
    return out;
}

}  // namespace multirig
