// The decompress stage of the deep reader: OpenEXR 3.1's own (zlib) against exr_zip.h's
// (libdeflate), on every chunk of real deep files, one thread, in the same binary. Both stages run
// in the same core-API pipeline (read, decompress, count table); the decoded bytes are compared
// once before timing. Prints "ratio libdeflate / zlib" per file at the end.
//
//   build/bench/inflate_bench [FILE.exr ...] [--benchmark_min_time=1]
// (default files: the shipped Weta passes Balls, Leaves, Trunks)
#include <OpenEXR/openexr.h>
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "multirig/io/exr_zip.h"

namespace {

struct File {
    exr_context_t ctx = nullptr;
    std::vector<exr_chunk_info_t> chunks;
};

File open_file(const std::string& path) {
    File f;
    if (exr_start_read(&f.ctx, path.c_str(), nullptr) != EXR_ERR_SUCCESS)
        throw std::runtime_error("cannot open " + path);
    exr_storage_t storage;
    exr_get_storage(f.ctx, 0, &storage);
    exr_attr_box2i_t dw;
    exr_get_data_window(f.ctx, 0, &dw);
    if (storage == EXR_STORAGE_DEEP_SCANLINE) {
        for (int y = dw.min.y; y <= dw.max.y; ++y) {
            exr_chunk_info_t ci;
            if (exr_read_scanline_chunk_info(f.ctx, 0, y, &ci) == EXR_ERR_SUCCESS)
                f.chunks.push_back(ci);
        }
    } else if (storage == EXR_STORAGE_DEEP_TILED) {
        int32_t tw, th, lw, lh;
        exr_get_tile_sizes(f.ctx, 0, 0, 0, &tw, &th);
        exr_get_level_sizes(f.ctx, 0, 0, 0, &lw, &lh);
        for (int ty = 0; ty * th < lh; ++ty)
            for (int tx = 0; tx * tw < lw; ++tx) {
                exr_chunk_info_t ci;
                if (exr_read_tile_chunk_info(f.ctx, 0, tx, ty, 0, 0, &ci) == EXR_ERR_SUCCESS)
                    f.chunks.push_back(ci);
            }
    } else {
        throw std::runtime_error(path + " is not deep");
    }
    return f;
}

// Decodes every chunk; returns a checksum of the decoded samples and count tables (or fills
// `bytes` with them for the comparison).
uint64_t decode_all(const File& f, bool libdeflate, std::vector<uint8_t>* bytes = nullptr) {
    uint64_t sum = 0;
    exr_decode_pipeline_t d = EXR_DECODE_PIPELINE_INITIALIZER;
    for (size_t i = 0; i < f.chunks.size(); ++i) {
        const exr_chunk_info_t& ci = f.chunks[i];
        if (i == 0) {
            exr_decoding_initialize(f.ctx, 0, &ci, &d);
            d.decode_flags = EXR_DECODE_SAMPLE_COUNTS_AS_INDIVIDUAL;
            exr_decoding_choose_default_routines(f.ctx, 0, &d);
            d.unpack_and_convert_fn = nullptr;
            // The library has no stage for uncompressed deep chunks (exr_zip.h): use ours there.
            if (libdeflate || !d.decompress_fn)
                d.decompress_fn = &multirig::exr_zip_decompress_stage;
        } else {
            exr_decoding_update(f.ctx, 0, &ci, &d);
        }
        if (exr_decoding_run(f.ctx, 0, &d) != EXR_ERR_SUCCESS)
            throw std::runtime_error("decoding failed");
        const auto* raw = static_cast<const uint8_t*>(d.unpacked_buffer);
        sum += ci.unpacked_size ? raw[ci.unpacked_size / 2] : 0;
        if (bytes) {
            bytes->insert(bytes->end(), raw, raw + ci.unpacked_size);
            const auto* table = reinterpret_cast<const uint8_t*>(d.sample_count_table);
            bytes->insert(bytes->end(), table, table + size_t(ci.width) * size_t(ci.height) * 4);
        }
    }
    exr_decoding_destroy(f.ctx, &d);
    return sum;
}

std::map<std::string, double> g_seconds;

void BM_Decode(benchmark::State& state, const File* f, bool libdeflate, const std::string& name) {
    const auto t0 = std::chrono::steady_clock::now();
    int64_t n = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(decode_all(*f, libdeflate));
        ++n;
    }
    g_seconds[name] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / double(n);
}

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    std::vector<std::string> paths(argv + 1, argv + argc);
    if (paths.empty()) {
        const std::filesystem::path data =
            std::filesystem::path(MULTIRIG_TEST_DATA) / "openexr-images/LowResLeftView";
        for (const char* n : {"Balls.exr", "Leaves.exr", "Trunks.exr"})
            paths.push_back((data / n).string());
    }
    std::vector<File> files;
    files.reserve(paths.size());
    for (const auto& p : paths) {
        files.push_back(open_file(p));
        std::vector<uint8_t> a, b;
        decode_all(files.back(), false, &a);
        decode_all(files.back(), true, &b);
        if (a != b) {
            std::cerr << p << ": the two stages decode differently\n";
            return 1;
        }
        const std::string name = std::filesystem::path(p).filename().string();
        benchmark::RegisterBenchmark(("zlib/" + name).c_str(), BM_Decode, &files.back(), false,
                                     "zlib/" + name)
            ->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark(("libdeflate/" + name).c_str(), BM_Decode, &files.back(), true,
                                     "libdeflate/" + name)
            ->Unit(benchmark::kMillisecond);
    }
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    for (const auto& p : paths) {
        const std::string name = std::filesystem::path(p).filename().string();
        std::cout << "ratio libdeflate / zlib, " << name << ": "
                  << g_seconds["libdeflate/" + name] / g_seconds["zlib/" + name] << "\n";
    }
    for (File& f : files) exr_finish(&f.ctx);
    return 0;
}
