// Read + merge + flatten of the three shipped Weta passes (Balls, Leaves, Trunks), side by side
// with OpenEXR's Imf::CompositeDeepScanLine on the same files, in the same binary.
//
// CompositeDeepScanLine (OpenEXR 3.1) cannot composite sources whose data windows differ, so the
// passes are first rewritten over their union data window (same samples, same half channels,
// ZIPS) into a temporary folder; both contenders read those files. multirig is also run on the
// original files. Prints "ratio multirig / CompositeDeepScanLine" at the end.
//
//   build/bench/flatten_bench [--benchmark_min_time=2] [--threads=N] [--keep-padded=DIR]
// (--keep-padded writes the padded passes to DIR and keeps them, for timing whole processes:
// `multirig flatten` against bench/cdsl_flatten_bench on the same files.)
#include <ImfCompositeDeepScanLine.h>
#include <ImfDeepScanLineInputFile.h>
#include <ImfFrameBuffer.h>
#include <ImfThreading.h>
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>

#include "multirig/app/benchmark_run.h"
#include "multirig/base/threads.h"
#include "multirig/deep/deep_merge.h"
#include "multirig/deep/flatten.h"
#include "multirig/io/exr_reader.h"
#include "multirig/io/exr_writer.h"

namespace {

using namespace multirig;
namespace fs = std::filesystem;

std::vector<std::string> g_original, g_padded;
std::map<std::string, double> g_seconds_per_iter;
int g_threads = 0;  // --threads=N, resolved in main

struct Timer {
    std::string name;
    std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
    int64_t n = 0;
    ~Timer() {
        double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (n > 0) g_seconds_per_iter[name] = s / double(n);
    }
};

ReadOptions read_options() {
    ReadOptions o;
    o.threads = g_threads;
    return o;
}

void run_multirig(benchmark::State& state, const std::vector<std::string>& paths,
                  const std::string& name) {
    Timer t{name};
    uint64_t samples = 0;
    for (auto _ : state) {
        std::vector<DeepRows> rows;
        for (const auto& p : paths) rows.push_back(read_deep_exr(p, read_options()));
        std::vector<const DeepRows*> ptrs;
        for (const auto& r : rows) ptrs.push_back(&r);
        FlattenStats st;
        // merge (concatenate) + flatten with per-pixel tidy == flatten(merge_passes(...))
        FlatImage img = flatten_passes(ptrs, Bounds{0, 0, 1024, 576}, &st, g_threads);
        benchmark::DoNotOptimize(img.channels[0].values.data());
        samples = st.samples_read;
        ++t.n;
    }
    state.counters["samples"] = double(samples);
}

void BM_MultirigPadded(benchmark::State& state) { run_multirig(state, g_padded, "multirig"); }
void BM_MultirigOriginal(benchmark::State& state) {
    run_multirig(state, g_original, "multirig_original");
}

// The two stages separately, to see where the time goes.
void BM_ReadOnly(benchmark::State& state) {
    for (auto _ : state)
        for (const auto& p : g_padded) {
            DeepRows r = read_deep_exr(p, read_options());
            benchmark::DoNotOptimize(r.offsets.data());
        }
}
void BM_MergeFlattenOnly(benchmark::State& state) {
    std::vector<DeepRows> rows;
    for (const auto& p : g_padded) rows.push_back(read_deep_exr(p));
    std::vector<const DeepRows*> ptrs;
    for (const auto& r : rows) ptrs.push_back(&r);
    for (auto _ : state) {
        FlatImage img = flatten_passes(ptrs, Bounds{0, 0, 1024, 576}, nullptr, g_threads);
        benchmark::DoNotOptimize(img.channels[0].values.data());
    }
}
void BM_MergeTidyFlatten(benchmark::State& state) {
    std::vector<DeepRows> rows;
    for (const auto& p : g_padded) rows.push_back(read_deep_exr(p));
    std::vector<const DeepRows*> ptrs;
    for (const auto& r : rows) ptrs.push_back(&r);
    for (auto _ : state) {
        DeepRows m = merge_passes(ptrs, g_threads);  // materialises the tidy deep image first
        FlatImage img = flatten(m, Bounds{0, 0, 1024, 576}, nullptr, g_threads);
        benchmark::DoNotOptimize(img.channels[0].values.data());
    }
}

void BM_CompositeDeepScanLine(benchmark::State& state) {
    Timer t{"CompositeDeepScanLine"};
    for (auto _ : state) {
        benchmark::DoNotOptimize(composite_deep_scanline(g_padded));
        ++t.n;
    }
}

}  // namespace

int main(int argc, char** argv) {
    int threads = 0;
    std::string keep;
    std::vector<char*> args;
    for (int i = 0; i < argc; ++i) {
        if (std::strncmp(argv[i], "--threads=", 10) == 0)
            threads = std::atoi(argv[i] + 10);
        else if (std::strncmp(argv[i], "--keep-padded=", 14) == 0)
            keep = argv[i] + 14;
        else
            args.push_back(argv[i]);
    }
    int n = int(args.size());
    benchmark::Initialize(&n, args.data());
    // This program is the application: it sizes OpenEXR's pool (CompositeDeepScanLine's decoding)
    // itself; multirig's reader takes the count per call.
    g_threads = resolve_threads(threads);
    Imf::setGlobalThreadCount(g_threads);

    const fs::path data = fs::path(MULTIRIG_TEST_DATA) / "openexr-images/LowResLeftView";
    const fs::path tmp = keep.empty() ? fs::temp_directory_path() /
                                            ("multirig-flatten-bench-" + std::to_string(getpid()))
                                      : fs::path(keep);
    fs::create_directories(tmp);
    Bounds u;
    for (const char* f : {"Balls.exr", "Leaves.exr", "Trunks.exr"}) {
        g_original.push_back((data / f).string());
        u = u.unite(DeepExrReader(g_original.back()).data_window());
    }
    for (size_t k = 0; k < g_original.size(); ++k) {
        DeepExrReader in(g_original[k]);
        g_padded.push_back((tmp / ("padded" + std::to_string(k) + ".exr")).string());
        write_deep_exr(g_padded.back(), in.read(u), in.display_window());
    }

    benchmark::RegisterBenchmark("read+merge+flatten/multirig", BM_MultirigPadded)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark("read+composite/CompositeDeepScanLine", BM_CompositeDeepScanLine)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark("read+merge+flatten/multirig_original_files", BM_MultirigOriginal)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark("stage/read_only/multirig", BM_ReadOnly)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark("stage/merge+flatten/multirig", BM_MergeFlattenOnly)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark("stage/merge_passes(tidy)+flatten/multirig", BM_MergeTidyFlatten)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();

    std::cout << "threads: " << g_threads << "\n";
    if (g_seconds_per_iter.count("multirig") && g_seconds_per_iter.count("CompositeDeepScanLine"))
        std::cout << "ratio multirig / CompositeDeepScanLine (same padded files): "
                  << g_seconds_per_iter["multirig"] / g_seconds_per_iter["CompositeDeepScanLine"]
                  << "\n";
    if (keep.empty()) fs::remove_all(tmp);
    return 0;
}
