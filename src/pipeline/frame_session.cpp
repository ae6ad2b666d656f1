#include "multirig/pipeline/frame_session.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <deque>
#include <optional>
#include <string>

#include "multirig/base/error.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/base/threads.h"

namespace multirig {

namespace {

// 1234567 -> "1,234,567".
std::string with_thousands(uint64_t n) {
    std::string digits = std::to_string(n), out;
    for (size_t k = 0; k < digits.size(); ++k) {
        if (k > 0 && (digits.size() - k) % 3 == 0) out += ',';
        out += digits[k];
    }
    return out;
}

// One warning per blend whose far rig's renders lose rays behind it (CompositeStats::
// rays_lost_behind_blend): they are not clipped at its near plane (design.md 2).
void warn_lost_behind_blend(const Compositor& compositor, FrameResult& result) {
    const CompositeStats& st = result.stats;
    for (size_t m = 0; m < st.rays_lost_behind_blend.size(); ++m) {
        const uint64_t lost = st.rays_lost_behind_blend[m];
        if (lost == 0) continue;
        char share[32];
        std::snprintf(share, sizeof share, "%.1f%%",
                      st.rays ? 100.0 * double(lost) / double(st.rays) : 0.0);
        result.warnings.push_back(
            "rig " + compositor.rigs()[m + 1].name + ": " + with_thousands(lost) + " rays (" +
            share + ") lose what lies behind the blend: its renders are not clipped at near " +
            format_number(compositor.blends()[m].start) + " (design.md 2)");
    }
}

// Copies a block's flat rows into the whole frame's image (same channels, full width).
void copy_rows(const FlatImage& block, FlatImage& frame) {
    const size_t offset = frame.index(block.data_window.x0, block.data_window.y0);
    for (size_t c = 0; c < block.channels.size(); ++c)
        std::copy(block.channels[c].values.begin(), block.channels[c].values.end(),
                  frame.channels[c].values.begin() + ptrdiff_t(offset));
}

using EyeBlock = std::array<Compositor::EyeRows, 2>;

// Rows of a subset, each composited on its own (every row is its own slice), in parallel, then
// handed over in row order. `rows[k]` is (the block holding it, y).
template <class Hand>
void composite_subset(const Compositor& compositor,
                      const std::vector<std::pair<const RigRows*, int>>& rows, int threads,
                      Hand&& hand, CompositeStats& stats) {
    std::vector<EyeBlock> out(rows.size());
    std::vector<CompositeStats> row_stats(rows.size());
    parallel_rows(0, int(rows.size()), threads, [&](int k) {
        const auto& [block, y] = rows[size_t(k)];
        compositor.composite_rows(block->pointers(), y, y + 1, out[size_t(k)],
                                  row_stats[size_t(k)]);
    });
    for (size_t k = 0; k < rows.size(); ++k) {
        stats.add(row_stats[k]);
        hand(out[k]);
    }
}

}  // namespace

int RowSubset::count(int height) const {
    return first >= height ? 0 : (height - 1 - first) / step + 1;
}

void RowSubset::check(const std::string& where) const {
    if (step < 1) throw Error(where, "step must be at least 1, not " + std::to_string(step));
    if (first < 0 || first >= step)
        throw Error(where, "first row must be in [0, " + std::to_string(step) + "), not " +
                               std::to_string(first));
}

FrameSession::FrameSession(const Shot& shot, int frame, const FrameJobOptions& options,
                           SessionRows rows)
    : frame_(frame), options_(options), keep_(rows == SessionRows::Keep) {
    options_.threads = resolve_threads(options.threads);
    opened_ = timed([&](FrameResult& result) {
        inputs_ = std::make_unique<FrameInputs>(shot, frame, options_.max_memory, options_.threads);
        shot_ = std::make_unique<Shot>(shot_at_frame(shot, inputs_->frame_rigs()));
        result.rigs = inputs_->frame_rigs();
        for (const auto& w : inputs_->warnings()) result.warnings.push_back(w);
        if (!keep_) return;
        const int H = shot_->camera->height;
        const int block = std::max(1, options_.block_rows);
        for (int y0 = 0; y0 < H; y0 += block) {
            check_cancel(options_.cancel);
            const int y1 = std::min(H, y0 + block);
            kept_.push_back({y0, y1, inputs_->read_block(y0, y1, options_.threads, result.read)});
        }
    });
}

FrameSession::~FrameSession() = default;
FrameSession::FrameSession(FrameSession&&) noexcept = default;

// Runs `steps` on a new result in one arena of the session's threads, timing it.
template <class Steps>
FrameResult FrameSession::timed(Steps&& steps) {
    FrameResult result = inputs_ ? new_result() : FrameResult{};
    result.frame = frame_;
    in_thread_arena(options_.threads, [&] {
        const auto t0 = std::chrono::steady_clock::now();
        steps(result);
        result.seconds +=
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    });
    result.stats.threads = options_.threads;
    return result;
}

FrameResult FrameSession::new_result() const { return opened_; }

Compositor FrameSession::compositor(const std::vector<BlendSettings>& blends, bool deep_output,
                                    FrameResult& result) const {
    CompositorOptions co;
    co.engine = options_.engine.value_or(shot_->engine);
    co.engine_options = options_.engine_options;
    co.allow_inconsistent = options_.allow_inconsistent;
    co.deep_output = deep_output;
    co.parallax_channel = shot_->output.parallax;
    co.threads = options_.threads;
    Compositor c(shot_camera(*shot_), shot_->rig_list(), blends, co, shot_->file + ":");
    for (const auto& w : c.warnings()) result.warnings.push_back(w);
    return c;
}

FrameChannels FrameSession::channels(const Compositor& compositor, FrameResult& result) const {
    const RigRows lists = inputs_->channel_lists();
    const auto shapes = lists.pointers();
    for (const auto& w : compositor.channel_warnings(shapes)) result.warnings.push_back(w);
    return {compositor.output_channels(shapes), compositor.deep_output_channels(shapes)};
}

void FrameSession::composite(const Compositor& compositor, const RowSubset& rows,
                             const std::vector<BlockSink>& sinks, const CancelFlag* cancel,
                             FrameResult& result, const FloatingWidths& window) {
    rows.check("row subset");
    // The QC's pass over a block runs beside the sinks (the writers), one task per eye, each
    // eye into its own accumulator (merged at the end: the same figures, stereo_qc.h): all
    // only read the block, and on the frame's one thread between blocks the pass held the other
    // threads idle (docs/benchmarks.md, "The castle composite against the commit before QC").
    std::array<QcAccumulator, 2> qc{QcAccumulator(compositor, shot_->qc, window),
                                    QcAccumulator(compositor, shot_->qc, window)};
    const Hand hand = [&](EyeBlock& out) {
        if (window.any()) apply_floating_window(out, window);
        const EyeBlock& block = out;
        parallel_rows(0, 3, options_.threads, [&](int task) {
            if (task < 2)
                qc[size_t(task)].add_eye(block, task);
            else
                for (const BlockSink& sink : sinks) sink(block);
        });
    };
    if (rows.all())
        composite_every_row(compositor, hand, cancel, result);
    else
        composite_row_subset(compositor, rows, hand, cancel, result);
    warn_lost_behind_blend(compositor, result);
    qc[0].merge(qc[1]);
    result.qc = qc[0].finish();
}

// The block composited last is handed (QC, sinks) while the next one is read and composited, so
// that neither stage's uneven tasks (a writer's deflate, the QC's eyes) leave a thread idle; it
// costs one more block in memory. Blocks are still handed one at a time, in row order (with one
// thread: hand, then composite, in turn). Progress is reported as a block is handed.
void FrameSession::composite_every_row(const Compositor& compositor, const Hand& hand,
                                       const CancelFlag* cancel, FrameResult& result) {
    const int H = compositor.camera().height;
    const int block = std::max(1, options_.block_rows);
    EyeBlock handing;
    int handing_end = -1;  // the end row of `handing`; -1: none
    for (int y0 = 0, b = 0; y0 < H; y0 += block, ++b) {
        check_cancel(options_.cancel);
        check_cancel(cancel);
        const int y1 = std::min(H, y0 + block);
        EyeBlock out;
        CompositeStats stats;
        const int handed = handing_end;
        parallel_rows(0, 2, options_.threads, [&](int task) {
            if (task == 0) {
                if (handed >= 0) hand(handing);
                return;
            }
            std::optional<RigRows> read;
            if (!keep_) read = inputs_->read_block(y0, y1, options_.threads, result.read);
            const RigRows& input = keep_ ? kept_[size_t(b)].rows : *read;
            compositor.composite_rows(input.pointers(), y0, y1, out, stats);
        });
        handing = std::move(out);
        handing_end = y1;
        result.stats.add(stats);
        if (handed >= 0 && options_.progress) options_.progress(handed, H);
    }
    if (handing_end >= 0) {
        hand(handing);
        if (options_.progress) options_.progress(handing_end, H);
    }
}

// A subset's rows are gathered over blocks until each thread has two (every 32nd row of a frame
// is one row a block: alone, it would run on one thread).
void FrameSession::composite_row_subset(const Compositor& compositor, const RowSubset& rows,
                                        const Hand& hand, const CancelFlag* cancel,
                                        FrameResult& result) {
    const int H = compositor.camera().height;
    const int block = std::max(1, options_.block_rows);
    std::deque<RigRows> reads;
    std::vector<std::pair<const RigRows*, int>> subset;
    for (int y0 = 0, b = 0; y0 < H; y0 += block, ++b) {
        check_cancel(options_.cancel);
        check_cancel(cancel);
        const int y1 = std::min(H, y0 + block);
        if (!keep_) reads.push_back(inputs_->read_block(y0, y1, options_.threads, result.read));
        const RigRows& input = keep_ ? kept_[size_t(b)].rows : reads.back();
        for (int y = y0; y < y1; ++y)
            if (rows.has(y)) subset.emplace_back(&input, y);
        if (subset.size() < size_t(2 * options_.threads) && y1 < H) continue;
        CompositeStats stats;
        composite_subset(compositor, subset, options_.threads, hand, stats);
        subset.clear();
        reads.clear();
        result.stats.add(stats);
        if (options_.progress) options_.progress(y1, H);
    }
}

FloatingWidths FrameSession::floating_window(const Compositor& compositor, FrameResult& result,
                                             const CancelFlag* cancel) {
    const FloatingWindowSetting& setting = shot_->output.floating_window;
    switch (setting.mode) {
        case FloatingWindowSetting::Mode::None:
            return {};
        case FloatingWindowSetting::Mode::Width:
            return {setting.px, setting.px};
        case FloatingWindowSetting::Mode::Auto:
            break;
    }
    FrameResult measured = new_result();
    composite(compositor, {}, {}, cancel, measured);
    FloatingWidths w = measured.qc->fix_widths();
    const int half = compositor.camera().width / 2;
    for (int* edge : {&w.left_px, &w.right_px})
        if (*edge > half) {
            result.warnings.push_back("output.floating_window: the measured width " +
                                      std::to_string(*edge) + " px is over half the image; " +
                                      std::to_string(half) + " px masked");
            *edge = half;
        }
    return w;
}

FrameImages FrameSession::images(const std::vector<BlendSettings>& blends, const RowSubset& rows,
                                 const CancelFlag* cancel) {
    FrameImages images;
    images.result = timed([&](FrameResult& result) {
        const Compositor c = compositor(blends, false, result);
        const FrameChannels ch = channels(c, result);
        const Camera& camera = c.camera();
        const Bounds display{0, 0, camera.width, camera.height};
        for (FlatImage& eye : images.eyes) eye = make_flat_image(display, display, ch.flat);
        const BlockSink copy = [&](const EyeBlock& out) {
            for (size_t e = 0; e < 2; ++e) copy_rows(out[e].flat, images.eyes[e]);
        };
        const FloatingWidths window = floating_window(c, result, cancel);
        composite(c, rows, {copy}, cancel, result, window);
    });
    return images;
}

FrameResult FrameSession::write(const std::vector<BlockSink>& sinks) {
    return timed([&](FrameResult& result) {
        // Plan outputs: none may be another or one of the frame's inputs (parse_shot checked the
        // patterns at one frame; this is the frame itself).
        const OutputPlan plan = plan_outputs(*shot_, frame_);
        result.written = plan.files();
        const ShotFiles files = shot_files(*shot_, frame_);
        check_distinct_files(files.outputs, files.inputs);
        const Compositor c = compositor(shot_->blends, shot_->output.deep, result);
        const FrameChannels ch = channels(c, result);
        // The previews' transform: the run's, else the shot's own output.ocio.
        const DisplayTransform display =
            options_.display ? *options_.display : DisplayTransform::open(shot_->output.ocio);
        if (!shot_->output.preview.empty()) result.display = display.description();
        const FloatingWidths window = floating_window(c, result);
        FrameOutputs outputs(plan, *shot_, ch, {&inputs_->header(0), &inputs_->header(1)}, display,
                             options_.threads, window);
        std::vector<BlockSink> all{
            [&](const EyeBlock& out) { outputs.write_block(out, options_.threads); }};
        all.insert(all.end(), sinks.begin(), sinks.end());
        composite(c, {}, all, nullptr, result, window);
        outputs.finish(result.qc->header_numbers());
    });
}

FrameResult FrameSession::measure_qc() {
    return timed([&](FrameResult& result) {
        // write()'s compositor (deep output too), so that the figures are those it stamps.
        const Compositor c = compositor(shot_->blends, shot_->output.deep, result);
        const FloatingWidths window = floating_window(c, result);
        composite(c, {}, {}, nullptr, result, window);
    });
}

}  // namespace multirig
