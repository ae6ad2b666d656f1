// The cost of a frame's previews at 2048x858 (side by side and anaglyph, both written as PNG):
// multirig's sRGB curve against an OpenColorIO display transform of the test config
// (tests/data/ocio: an exponent view, and a channel mix with a 1D LUT), 1 and 2 threads, in the
// same binary. The eyes are a smooth colour ramp (the PNG's deflate costs what it costs on a
// render); the processors are made once, outside the timing, as a run makes them.
//
//   build/bench/preview_bench [--benchmark_min_time=1]
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "multirig/base/parallel_rows.h"
#include "multirig/deep/flat_image.h"
#include "multirig/io/display_transform.h"
#include "multirig/pipeline/stereo_preview.h"

namespace {
namespace fs = std::filesystem;
using namespace multirig;

constexpr int kWidth = 2048, kHeight = 858;

// A block of rows [y0, y1) of a smooth colour ramp, shifted per eye.
FlatImage ramp(float shift, int y0, int y1) {
    const Bounds frame{0, 0, kWidth, kHeight};
    FlatImage img = make_flat_image(
        frame, {0, y0, kWidth, y1},
        {{"R", SampleType::Half}, {"G", SampleType::Half}, {"B", SampleType::Half}});
    for (int y = y0; y < y1; ++y)
        for (int x = 0; x < kWidth; ++x)
            for (int c = 0; c < 3; ++c)
                img.at(c, x, y) = float(x + shift) / kWidth * (1.0f + 0.5f * c) * y / kHeight;
    return img;
}

DisplayTransform transform(const std::string& view) {
    if (view.empty()) return DisplayTransform();
    DisplaySettings s;
    s.config = (fs::path(MULTIRIG_TEST_DATA) / "ocio" / "config.ocio").string();
    s.display = view == "lut" ? "projector" : "monitor";
    s.view = view;
    return DisplayTransform::open(s);
}

void previews(benchmark::State& state, const std::string& view) {
    // In blocks of 32 rows, as a frame writes them.
    std::vector<std::pair<FlatImage, FlatImage>> blocks;
    for (int y0 = 0; y0 < kHeight; y0 += 32)
        blocks.emplace_back(ramp(0, y0, std::min(kHeight, y0 + 32)),
                            ramp(7, y0, std::min(kHeight, y0 + 32)));
    const DisplayTransform display = transform(view);
    const int threads = int(state.range(0));
    const fs::path dir = fs::temp_directory_path() / "multirig-preview-bench";
    fs::create_directories(dir);
    for (auto _ : state) {
        in_thread_arena(threads, [&] {
            StereoPreviewWriter w((dir / "p").string(), kWidth, kHeight, display, threads);
            for (const auto& [left, right] : blocks) w.write_rows(left, right);
            w.finish();
        });
    }
    state.SetLabel(display.description());
    fs::remove_all(dir);
}

// The transform alone, over both eyes of a frame (2 x 2048 x 858 RGB), row by row.
void transform_only(benchmark::State& state, const std::string& view) {
    const FlatImage eye = ramp(0, 0, kHeight);
    std::vector<float> rows(size_t(2 * 3) * kWidth * kHeight);
    const DisplayTransform display = transform(view);
    for (auto _ : state) {
        for (size_t i = 0; i < rows.size(); ++i)
            rows[i] = eye.channels[i % 3].values[(i / 3) % (size_t(kWidth) * kHeight)];
        for (int y = 0; y < 2 * kHeight; ++y)
            display.apply(rows.data() + size_t(3) * kWidth * y, kWidth);
        benchmark::DoNotOptimize(rows.data());
    }
    state.SetLabel(display.description());
}

BENCHMARK_CAPTURE(transform_only, srgb, std::string())->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(transform_only, ocio_gamma22, std::string("gamma22"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(transform_only, ocio_lut, std::string("lut"))->Unit(benchmark::kMillisecond);

BENCHMARK_CAPTURE(previews, srgb, std::string())->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(previews, ocio_gamma22, std::string("gamma22"))
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(previews, ocio_lut, std::string("lut"))
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
