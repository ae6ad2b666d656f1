// The cost of the stereo QC of one 2048x858 frame (stereo_qc.h): QcAccumulator::add over the
// frame's blocks of 32 rows, both eyes, and finish(); beside it the floating window's mask of a
// 40 px window. The visible parallax is a smooth ramp over -1.5 % .. +2.5 % of the width with a
// tenth of the pixels empty (the QC's per-pixel work does not depend on the values beyond that).
//
//   build/bench/qc_bench [--benchmark_min_time=1]
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <vector>

#include "multirig/pipeline/stereo_qc.h"

namespace {
using namespace multirig;

constexpr int kWidth = 2048, kHeight = 858, kBlock = 32;

std::vector<std::array<Compositor::EyeRows, 2>> frame_blocks() {
    std::vector<std::array<Compositor::EyeRows, 2>> blocks;
    for (int y0 = 0; y0 < kHeight; y0 += kBlock) {
        const int y1 = std::min(kHeight, y0 + kBlock);
        auto& b = blocks.emplace_back();
        for (int e = 0; e < 2; ++e) {
            Compositor::EyeRows& rows = b[size_t(e)];
            rows.flat = make_flat_image({0, 0, kWidth, kHeight}, {0, y0, kWidth, y1},
                                        {{"R", SampleType::Half},
                                         {"G", SampleType::Half},
                                         {"B", SampleType::Half},
                                         {"A", SampleType::Half},
                                         {"Z", SampleType::Float}});
            const size_t n = size_t(kWidth) * size_t(y1 - y0);
            rows.visible_parallax.resize(n);
            rows.visible_depth.resize(n);
            rows.visible_source.resize(n);
            for (size_t k = 0; k < n; ++k) {
                const int i = int(k % kWidth), y = y0 + int(k / kWidth);
                const bool empty = (i * 7 + y * 3) % 10 == 0;
                const float pct = -1.5f + 4.0f * float(y) / kHeight + 0.1f * std::sin(0.01f * i);
                rows.visible_parallax[k] = empty ? Compositor::kNotVisible : pct * kWidth / 100;
                rows.visible_depth[k] = 10.0f + y;
                rows.visible_source[k] = int16_t(y < kHeight / 2 ? 0 : 2);
            }
        }
    }
    return blocks;
}

const Compositor& compositor() {
    static const Compositor c = [] {
        Camera cam;
        cam.width = kWidth;
        cam.height = kHeight;
        cam.focal_px = 1800;
        cam.cx = kWidth / 2.0;
        cam.cy = kHeight / 2.0;
        BlendSettings blend;
        blend.start = 20;
        blend.end = 60;
        return Compositor(cam, {{"fg", 0.2, 36.0}, {"bg", 1.0, 60.0}}, {blend}, {});
    }();
    return c;
}

void QcOfAFrame(benchmark::State& state) {
    const auto blocks = frame_blocks();
    for (auto _ : state) {
        QcAccumulator qc(compositor(), QcLimits::tv());
        for (const auto& b : blocks) qc.add(b);
        benchmark::DoNotOptimize(qc.finish());
    }
    state.SetItemsProcessed(state.iterations() * 2 * kWidth * kHeight);
}
BENCHMARK(QcOfAFrame)->Unit(benchmark::kMillisecond);

void FloatingWindowOfAFrame(benchmark::State& state) {
    auto blocks = frame_blocks();
    for (auto _ : state)
        for (auto& b : blocks) apply_floating_window(b, {40, 40});
}
BENCHMARK(FloatingWindowOfAFrame)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
