// TuneSession (tune_session.h): the kept frame, its state, the check of the page's values and
// the composites. Its views are tune_views.cpp, its Save tune_save.cpp.
#include "multirig/app/tune/tune_session.h"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <functional>
#include <optional>

#include "multirig/app/analysis_report.h"
#include "multirig/base/error.h"
#include "multirig/base/json.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/base/threads.h"

namespace multirig {

using nlohmann::json;

namespace {

// The control a message is about: its JSON path without the shot file ("blends[0].start").
std::string field_of(const std::string& where, const std::string& file) {
    std::string f = where.rfind(file, 0) == 0 ? where.substr(file.size()) : where;
    while (!f.empty() && (f[0] == ':' || f[0] == ' ')) f.erase(0, 1);
    return f;
}

// One key for a frame and a list of blends (every key given).
std::string blends_key(int frame, const std::vector<BlendSettings>& blends) {
    json j = json::array();
    for (const BlendSettings& b : blends) j.push_back(blend_settings_json(b));
    return std::to_string(frame) + ":" + j.dump();
}

// A frame's rigs as the page's table shows them (typed, or read from its renders' headers).
json rigs_json(const Shot& frame_shot) {
    json rigs = json::array();
    for (const ShotRig& r : frame_shot.rigs)
        rigs.push_back({{"name", r.rig.name},
                        {"interaxial", r.rig.interaxial},
                        {"convergence", r.convergence ? json(*r.convergence) : json(nullptr)},
                        {"hit_px", r.rig.hit_px}});
    return rigs;
}

// The frame the page's values are for: "frame" when given, else the current one.
std::optional<int> values_frame(const json& values, int current) {
    if (!values.is_object() || !values.contains("frame")) return current;
    const json& f = values.at("frame");
    if (!f.is_number_integer()) return std::nullopt;
    const auto v = f.get<long long>();
    if (v < INT_MIN || v > INT_MAX) return std::nullopt;
    return int(v);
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

}  // namespace

TuneSession::TuneSession(const std::string& shot_file, std::vector<int> frames, int frame,
                         const FrameJobOptions& options, size_t kept_frames)
    : options_(options), frame_(frame) {
    options_.threads = resolve_threads(options.threads);
    file_shot_ = std::make_unique<Shot>(load_shot(shot_file, frame));
    // The heat map needs the parallax channel; it changes no other channel (compositor.h).
    session_shot_ = std::make_unique<Shot>(*file_shot_);
    session_shot_->output.parallax = true;
    if (!std::binary_search(frames.begin(), frames.end(), frame))
        throw Error("--frame", std::to_string(frame) + " is not in --frames");
    frames_ = std::make_unique<TuneFrames>(*session_shot_, std::move(frames), options_,
                                           kept_frames);
    const Camera& camera = shot_camera(*session_shot_);
    width_ = camera.width;
    height_ = camera.height;
    display_ = options.display ? *options.display : DisplayTransform::open(file_shot_->output.ocio);
    saved_ = file_shot_->blends;
    composite(frame, saved_at(frame), {}, options.cancel);
}

TuneSession::~TuneSession() = default;

int TuneSession::width() const { return width_; }
int TuneSession::height() const { return height_; }

void TuneSession::focus(int frame) {
    if (!frames_->in_range(frame)) return;
    frame_ = frame;
    frames_->focus(frame);
}

json TuneSession::histogram(int frame) const {
    std::lock_guard lock(histogram_mutex_);
    const auto h = histograms_.find(frame);
    return h == histograms_.end() ? json(nullptr) : h->second;
}

int TuneSession::preview_step() const {
    const double frame_seconds = std::max(full_seconds_.load(), preview_frame_seconds_.load());
    return std::clamp(int(std::ceil(frame_seconds / kPreviewSeconds)), 1, kPreviewMaxStep);
}

std::vector<BlendSettings> TuneSession::saved_at(int frame) const {
    Shot s = *file_shot_;
    s.blends = saved_;
    s.keys = blend_keys_of(file_shot_->keys);
    return shot_values_at(s, frame).blends;
}

json TuneSession::state() const {
    // The values saved last at the current frame, and the blends' keys (the page's A/B).
    json saved = json::array();
    for (const BlendSettings& b : saved_at(frame())) saved.push_back(blend_settings_json(b));
    return {{"shot", file_shot_->file},
            {"frame", frame()},
            {"frames", frames()},
            {"kept_frames", kept_frames()},
            {"width", width()},
            {"height", height()},
            {"threads", options().threads},
            {"display", display_.description()},
            // The frame's own values (frame_rigs.h): typed, or read from its renders' headers.
            {"rigs", rigs_json(*frames_->frame_shot(frame_))},
            {"saved",
             {{"blends", saved}, {"keys", tune_keys_json(blend_keys_of(file_shot_->keys))}}},
            {"keys", tune_keys_json(file_shot_->keys)},  // the rigs' too (shown, not edited)
            {"histogram", histogram(frame_)},
            {"full_ms", 1000 * full_seconds_.load()},
            {"preview_step", preview_step()},
            {"blend_keys", blend_keys_json()},
            // The stereo QC comes with each full-frame image (/api/render's "qc"), of the
            // values shown: none before the first.
            {"qc", nullptr}};
}

// The page's blend values at the check's frame: each keyed value from its keys (the page's, else
// the file's), through the shot's own evaluation (shot_values_at). A bad key is a refusal.
void TuneSession::at_frame(const json& values, const Shot& frame_shot, const std::string& root,
                           TuneCheck& out) const {
    try {
        out.keys = values.contains("keys")
                       ? parse_tune_keys(values.at("keys"), out.blends.size(), root)
                       : blend_keys_of(file_shot_->keys);
        Shot s = frame_shot;  // its rigs already at the frame: only the blends' keys are put in
        s.blends = out.blends;
        s.keys = out.keys;
        out.blends = shot_values_at(s, out.frame).blends;
    } catch (const Error& e) {
        out.refusals.push_back({field_of(e.where(), file_shot_->file), e.what()});
        return;
    }
    std::vector<ShotKey> all = out.keys;
    for (const ShotKey& k : file_shot_->keys)
        if (k.owner == KeyOwner::Rig) all.push_back(k);
    out.curves = key_curves_json(all, frames());
}

namespace {

// The page's blends, one per pair of rigs, through the shot file's own parser.
void parse_page_blends(const json& values, size_t n, const std::string& root, TuneCheck& out,
                       const std::function<void(const Error&)>& refuse) {
    if (!values.is_object() || !values.contains("blends") || !values.at("blends").is_array() ||
        values.at("blends").size() != n) {
        refuse(Error(json_path(root, "blends"), "must be an array with one blend per pair of "
                                                "rigs (" + std::to_string(n) + ")"));
        return;
    }
    for (size_t m = 0; m < n; ++m) {
        try {
            out.blends.push_back(parse_blend_settings(
                values.at("blends")[m], json_path(root, "blends[" + std::to_string(m) + "]")));
        } catch (const Error& e) {
            refuse(e);
        }
    }
}

// A tension that reverses depth (analyze's verdict) is refused, with the largest that does not.
void refuse_reversals(const Camera& camera, const std::vector<Rig>& rigs, const ShotAnalysis& a,
                      const std::string& root, TuneCheck& out,
                      const std::function<void(const Error&)>& refuse) {
    for (size_t m = 0; m < out.blends.size(); ++m) {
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
}

}  // namespace

// The frame, then the page's blends and keys at it, then the blend rules and analyze's verdict:
// each step only when the one before passed.
TuneCheck TuneSession::check(const json& values) const {
    TuneCheck out;
    const std::string& file = file_shot_->file;
    const std::string root = file + ":";
    const std::function<void(const Error&)> refuse = [&](const Error& e) {
        out.refusals.push_back({field_of(e.where(), file), e.what()});
    };
    const std::optional<int> frame = values_frame(values, frame_);
    if (!frame || !frames_->in_range(*frame)) {
        refuse(Error(json_path(root, "frame"), "must be a frame of the range tune was given"));
        return out;
    }
    out.frame = *frame;
    std::shared_ptr<const Shot> at;
    try {
        at = frames_->frame_shot(*frame);
    } catch (const Error& e) {
        refuse(e);
        return out;
    }
    out.rigs = rigs_json(*at);
    parse_page_blends(values, file_shot_->rigs.size() - 1, root, out, refuse);
    if (out.ok()) at_frame(values, *at, root, out);
    const Camera& camera = shot_camera(*at);
    const std::vector<Rig> rigs = at->rig_list();
    try {
        if (out.ok()) validate_blends(camera, rigs, out.blends, options().allow_inconsistent, root);
    } catch (const Error& e) {
        refuse(e);
    }
    if (out.ok()) {
        const ShotAnalysis a = analyze_shot(camera, rigs, out.blends, 128);
        out.analysis = analysis_json(a);
        refuse_reversals(camera, rigs, a, root, out, refuse);
    }
    if (!out.ok()) out.blends.clear();
    return out;
}

std::shared_ptr<const FrameImages> TuneSession::composite(int frame,
                                                          const std::vector<BlendSettings>& blends,
                                                          const RowSubset& rows,
                                                          const CancelFlag* cancel) {
    const std::string key = blends_key(frame, blends);
    if (rows.all()) {
        const auto hit = std::find_if(cache_.begin(), cache_.end(),
                                      [&](const Cached& c) { return c.key == key; });
        if (hit != cache_.end()) {
            frame_ = frame;
            frames_->focus(frame);
            std::rotate(cache_.begin(), hit, hit + 1);
            return cache_.front().images;
        }
    }
    const std::shared_ptr<FrameSession> session = frames_->get(frame, cancel);
    frame_ = frame;
    // Prefetching waits while a composite runs (tune_frames.h): the two share the cores.
    frames_->begin_composite();
    Composited out;
    try {
        out = composite_rows(*session, blends, key, rows, cancel);
    } catch (...) {
        frames_->end_composite();
        throw;
    }
    frames_->end_composite();
    if (rows.all())
        remember(frame, key, out);
    else
        preview_frame_seconds_ = out.seconds * rows.step;
    return out.images;
}

// FrameSession::images' steps, each eye holding the subset's rows only: a preview neither
// allocates nor clears a whole frame.
TuneSession::Composited TuneSession::composite_rows(FrameSession& session,
                                                    const std::vector<BlendSettings>& blends,
                                                    const std::string& key, const RowSubset& rows,
                                                    const CancelFlag* cancel) {
    Composited out;
    const auto made = std::make_shared<FrameImages>();
    FrameImages& images = *made;
    out.images = made;
    images.result = session.new_result();
    const auto t0 = std::chrono::steady_clock::now();
    auto tc = t0;  // the start of the composite that gives the image
    in_thread_arena(options().threads, [&] {
        const Compositor c = session.compositor(blends, false, images.result);
        const FrameChannels ch = session.channels(c, images.result);
        const int W = width(), H = height();
        for (FlatImage& eye : images.eyes)
            eye = make_flat_image({0, 0, W, H}, {0, 0, W, rows.count(H)}, ch.flat);
        const BlockSink copy = [&](const std::array<Compositor::EyeRows, 2>& out) {
            for (size_t e = 0; e < 2; ++e) {
                const FlatImage& block = out[e].flat;
                FlatImage& eye = images.eyes[e];
                for (int y = block.data_window.y0; y < block.data_window.y1; ++y) {
                    if (!rows.has(y)) continue;
                    const int r = (y - rows.first) / rows.step;
                    for (size_t k = 0; k < block.channels.size(); ++k)
                        std::copy_n(block.channels[k].values.begin() + ptrdiff_t(block.index(0, y)),
                                    W, eye.channels[k].values.begin() + ptrdiff_t(eye.index(0, r)));
                }
            }
        };
        out.window = floating_window(session, c, key, rows, cancel, images.result);
        tc = std::chrono::steady_clock::now();
        session.composite(c, rows, {copy}, cancel, images.result, out.window);
    });
    const auto t1 = std::chrono::steady_clock::now();
    images.result.seconds = std::chrono::duration<double>(t1 - t0).count();
    out.seconds = std::chrono::duration<double>(t1 - tc).count();
    return out;
}

// A whole frame is cached (the last kTuneCachedImages), gives the preview's step and, the first
// time for its frame, the frame's depth histogram.
void TuneSession::remember(int frame, const std::string& key, const Composited& c) {
    // The preview's step is made from one pass over the frame (a preview never measures).
    full_seconds_ = c.seconds;
    last_window_ = c.window;
    {
        std::lock_guard lock(histogram_mutex_);
        if (!histograms_.count(frame)) {
            if (histograms_.size() >= 256) histograms_.clear();
            histograms_[frame] = depth_histogram(*c.images);
        }
        // The QC chart's (a few KiB a frame: bounded as the chart's frames are).
        if (c.images->result.qc) {
            if (measured_.size() >= 4096) measured_.clear();
            measured_[frame] = *c.images->result.qc;
        }
    }
    cache_.insert(cache_.begin(), {key, c.images, c.window});
    if (cache_.size() > kTuneCachedImages) cache_.resize(kTuneCachedImages);
}

// A whole frame's masks are the frame job's own decision, measured for these values. A preview
// cannot measure "auto" (that takes the whole frame), so it reuses the whole frame's masks.
FloatingWidths TuneSession::floating_window(FrameSession& session, const Compositor& compositor,
                                            const std::string& key, const RowSubset& rows,
                                            const CancelFlag* cancel, FrameResult& result) {
    const bool measures =
        session.shot().output.floating_window.mode == FloatingWindowSetting::Mode::Auto;
    if (rows.all() || !measures) return session.floating_window(compositor, result, cancel);
    const auto hit =
        std::find_if(cache_.begin(), cache_.end(), [&](const Cached& c) { return c.key == key; });
    return hit != cache_.end() ? hit->window : last_window_;
}

std::vector<BlendSettings> TuneSession::hard_cut(std::vector<BlendSettings> blends) {
    for (BlendSettings& b : blends) b.shape = RayShape::Hard;
    return blends;
}

}  // namespace multirig
