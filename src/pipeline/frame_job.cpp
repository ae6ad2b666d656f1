#include "multirig/pipeline/frame_job.h"

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <string>

#include "multirig/base/error.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/base/threads.h"
#include "multirig/pipeline/compositor.h"
#include "multirig/pipeline/frame_inputs.h"
#include "multirig/pipeline/frame_outputs.h"
#include "multirig/pipeline/frame_stamp.h"

namespace multirig {

namespace {

using BlockSink = std::function<void(const std::array<Compositor::EyeRows, 2>&)>;
using FrameSteps = std::function<void(const FrameJobOptions&, FrameResult&)>;

// Open and validate: every input of the frame first, so that a missing or damaged file fails
// before any output exists.
FrameInputs open_inputs(const Shot& shot, int frame, const FrameJobOptions& options,
                        FrameResult& result) {
    FrameInputs inputs(shot, frame, options.max_memory, options.threads);
    for (const auto& w : inputs.warnings()) result.warnings.push_back(w);
    return inputs;
}

// Plan outputs: every output name of the frame; none may be another or one of the frame's
// inputs (parse_shot checked the patterns at one frame; this is the frame itself).
OutputPlan plan_frame_outputs(const Shot& shot, int frame, FrameResult& result) {
    OutputPlan plan = plan_outputs(shot, frame);
    result.written = plan.files();
    const ShotFiles files = shot_files(shot, frame);
    check_distinct_files(files.outputs, files.inputs);
    return plan;
}

// The compositor of the shot's rigs and blends (validated here: blend order, consistency).
Compositor make_compositor(const Shot& shot, const FrameJobOptions& options, bool deep_output,
                           FrameResult& result) {
    CompositorOptions co;
    co.engine = options.engine.value_or(shot.engine);
    co.engine_options = options.engine_options;
    co.allow_inconsistent = options.allow_inconsistent;
    co.deep_output = deep_output;
    co.parallax_channel = shot.output.parallax;
    co.threads = options.threads;
    Compositor compositor(shot_camera(shot), shot.rig_list(), shot.blends, co, shot.file + ":");
    for (const auto& w : compositor.warnings()) result.warnings.push_back(w);
    return compositor;
}

// The outputs' channels, from the inputs' channel lists (no samples needed).
FrameChannels output_channels(const Compositor& compositor, const FrameInputs& inputs,
                              FrameResult& result) {
    const RigRows lists = inputs.channel_lists();
    const auto shapes = lists.pointers();
    for (const auto& w : compositor.channel_warnings(shapes)) result.warnings.push_back(w);
    return {compositor.output_channels(shapes), compositor.deep_output_channels(shapes)};
}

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

// Stream blocks of rows: read and tidy -> composite (hits, weights and mixing, over) -> `write`
// -> free.
void composite_blocks(const Compositor& compositor, FrameInputs& inputs,
                      const FrameJobOptions& options, FrameResult& result, const BlockSink& write) {
    const int H = compositor.camera().height;
    const int block = std::max(1, options.block_rows);
    for (int y0 = 0; y0 < H; y0 += block) {
        check_cancel(options.cancel);
        const int y1 = std::min(H, y0 + block);
        const RigRows rows = inputs.read_block(y0, y1, options.threads, result.read);
        std::array<Compositor::EyeRows, 2> out;
        CompositeStats stats;
        compositor.composite_rows(rows.pointers(), y0, y1, out, stats);
        result.stats.add(stats);
        write(out);
        if (options.progress) options.progress(y1, H);
    }
    warn_lost_behind_blend(compositor, result);
}

// Runs a frame's steps in one arena of the resolved thread count: every parallel_rows of the
// frame reuses it.
FrameResult in_frame_arena(int frame, const FrameJobOptions& job, const FrameSteps& steps) {
    FrameJobOptions options = job;
    options.threads = resolve_threads(job.threads);
    FrameResult result;
    result.frame = frame;
    in_thread_arena(options.threads, [&] {
        const auto t0 = std::chrono::steady_clock::now();
        steps(options, result);
        result.seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    });
    result.stats.threads = options.threads;
    return result;
}

// The previews' transform: the run's, else the shot's own output.ocio.
DisplayTransform frame_display(const Shot& shot, const FrameJobOptions& options) {
    return options.display ? *options.display : DisplayTransform::open(shot.output.ocio);
}

// Copies a block's flat rows into the whole frame's image (same channels, full width).
void copy_rows(const FlatImage& block, FlatImage& frame) {
    const size_t offset = frame.index(block.data_window.x0, block.data_window.y0);
    for (size_t c = 0; c < block.channels.size(); ++c)
        std::copy(block.channels[c].values.begin(), block.channels[c].values.end(),
                  frame.channels[c].values.begin() + ptrdiff_t(offset));
}

}  // namespace

FrameResult run_frame(const Shot& shot, int frame, const FrameJobOptions& job) {
    // The stamp's key is taken before the frame runs: an input changed meanwhile makes it stale.
    const nlohmann::json stamp_key =
        job.stamp ? frame_stamp_key(shot, frame, job) : nlohmann::json();
    FrameResult r =
        in_frame_arena(frame, job, [&](const FrameJobOptions& options, FrameResult& result) {
            FrameInputs inputs = open_inputs(shot, frame, options, result);
            const OutputPlan plan = plan_frame_outputs(shot, frame, result);
            const Compositor compositor = make_compositor(shot, options, shot.output.deep, result);
            const FrameChannels channels = output_channels(compositor, inputs, result);
            const DisplayTransform display = frame_display(shot, options);
            if (!shot.output.preview.empty()) result.display = display.description();
            FrameOutputs outputs(plan, shot, channels, {&inputs.header(0), &inputs.header(1)},
                                 display, options.threads);
            composite_blocks(compositor, inputs, options, result,
                             [&](const auto& rows) { outputs.write_block(rows, options.threads); });
            outputs.finish();
        });
    // Finish: the stamp, after every output is in place.
    if (job.stamp) write_frame_stamp(shot, r, stamp_key);
    return r;
}

FrameImages composite_frame(const Shot& shot, int frame, const FrameJobOptions& job) {
    FrameImages images;
    images.result =
        in_frame_arena(frame, job, [&](const FrameJobOptions& options, FrameResult& result) {
            FrameInputs inputs = open_inputs(shot, frame, options, result);
            const Compositor compositor = make_compositor(shot, options, false, result);
            const FrameChannels channels = output_channels(compositor, inputs, result);
            const Bounds display{0, 0, shot_camera(shot).width, shot_camera(shot).height};
            for (FlatImage& eye : images.eyes)
                eye = make_flat_image(display, display, channels.flat);
            composite_blocks(compositor, inputs, options, result, [&](const auto& rows) {
                for (size_t e = 0; e < 2; ++e) copy_rows(rows[e].flat, images.eyes[e]);
            });
        });
    return images;
}

}  // namespace multirig
