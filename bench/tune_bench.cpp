// The tune server's own split without a browser (docs/benchmarks.md, "tune"): one TuneSession
// on SHOT, then per row step the composite of a changed `start` and each view of it, in ms.
//
//   build/bench/tune_bench [--benchmark_...] SHOT.json|RENDERS [threads]
//
// RENDERS: a folder of `multirig render` output; the demo's shot for it (rigs fg and bg, blend
// [20, 60)) is written there as tune_bench.shot.json, as bench/tune_latency.py writes it.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <tuple>

#include "multirig/app/tune/tune_session.h"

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
        std::fprintf(stderr, "usage: tune_bench [--benchmark_...] SHOT.json|RENDERS [threads]\n");
        return 2;
    }
    multirig::FrameJobOptions o;
    o.threads = argc > 2 ? std::stoi(argv[2]) : 2;
    std::string shot = argv[1];
    if (std::filesystem::is_directory(shot)) {
        const std::string dir = std::filesystem::absolute(shot).string();
        nlohmann::json rigs = nlohmann::json::array();
        for (const auto& [name, b, zc] : {std::tuple{"fg", 0.2, 10.0}, {"bg", 1.0, 30.0}})
            rigs.push_back({{"name", name},
                            {"interaxial", b},
                            {"convergence", zc},
                            {"left", dir + "/" + name + ".left.exr"},
                            {"right", dir + "/" + name + ".right.exr"}});
        shot = dir + "/tune_bench.shot.json";
        std::ofstream(shot) << nlohmann::json{{"rigs", rigs},
                                              {"blends", {{{"start", 20.0}, {"end", 60.0}}}},
                                              {"output", {{"left", "tune_bench.left.exr"}}}}
                                   .dump(2);
    }
    session = std::make_unique<multirig::TuneSession>(shot, 0, o);
    benchmark::RunSpecifiedBenchmarks();
    session.reset();
    return 0;
}
