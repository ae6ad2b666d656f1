// The tune server's own split without a browser (docs/benchmarks.md, "tune"): one TuneSession
// on SHOT, then per row step the composite of a changed `start` and each view of it, in ms.
//
//   build/bench/tune_bench --benchmark_filter=. SHOT.json [threads]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <memory>
#include <string>

#include "multirig/app/tune_session.h"

namespace {

std::unique_ptr<multirig::TuneSession> session;

void composite(benchmark::State& state) {
    std::vector<multirig::BlendSettings> blends = session->saved();
    const multirig::RowSubset rows{int(state.range(0)), 0};
    int k = 0;
    for (auto _ : state) {
        blends[0].start = 20 + 0.01 * (++k % 100);  // never the cached whole frame
        benchmark::DoNotOptimize(session->composite(blends, rows, nullptr));
    }
}
BENCHMARK(composite)->Arg(1)->Arg(4)->Arg(8)->Arg(16)->Unit(benchmark::kMillisecond)->UseRealTime();

void view(benchmark::State& state) {
    const auto v = multirig::TuneView(state.range(0));
    const multirig::RowSubset rows{int(state.range(1)), 0};
    const auto images = session->composite(session->saved(), rows, nullptr);
    const auto hard =
        session->composite(multirig::TuneSession::hard_cut(session->saved()), rows, nullptr);
    for (auto _ : state) benchmark::DoNotOptimize(session->view(v, *images, hard.get(), rows.step));
    state.SetLabel(multirig::to_string(v));
}
BENCHMARK(view)
    ->ArgsProduct({{0, 1, 2, 4, 5}, {1, 8}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (argc < 2) {
        std::fprintf(stderr, "usage: tune_bench [--benchmark_...] SHOT.json [threads]\n");
        return 2;
    }
    multirig::FrameJobOptions o;
    o.threads = argc > 2 ? std::stoi(argv[2]) : 2;
    session = std::make_unique<multirig::TuneSession>(argv[1], 0, o);
    benchmark::RunSpecifiedBenchmarks();
    session.reset();
    return 0;
}
