// Headers that claim more than a file can hold (a data window of millions of pixels, billions of
// chunks, 2^40 samples) are refused before anything they claim is allocated: the CLI exits 2 with
// one line, in bounded time and memory. Each run is a child process measured with wait4() (the
// kernel's peak resident set of that one child, as getrusage(RUSAGE_CHILDREN) would give).
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <iterator>

#include <OpenEXR/openexr.h>

#include "exr_test_files.h"
#include "multirig/base/error.h"
#include "multirig/io/exr_reader.h"
#include "support/child_run.h"
#include "support/test_support.h"

namespace multirig {
namespace {

using test::ChildRun;
using test::run_measured;

// Bounds for a refusal: generous, the machine is shared (a refusal takes milliseconds).
constexpr int kTimeout = 20;
constexpr double kMaxSeconds = 10.0;
constexpr double kMaxMiB = test::kRefusalMaxMiB;

void expect_refused(const std::vector<std::string>& args, const std::string& path) {
    std::string text;
    for (const auto& a : args) text += a + " ";
    SCOPED_TRACE(text);
    const ChildRun r = run_measured(args, kTimeout);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line: " << r.err;
    EXPECT_EQ(r.err.rfind("multirig: " + path + ": ", 0), 0u) << r.err;
    EXPECT_LT(r.seconds, kMaxSeconds);
    EXPECT_LT(r.peak_mib, kMaxMiB) << r.err;
}

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spill(const std::string& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

// A small valid deep file (4x1 pixels, ZIPS) written with OpenEXR's own API.
std::string small_deep_file(const test::TempDir& dir) {
    const std::string path = (dir / "small.exr").string();
    test::OraclePart part;
    const Imath::Box2i w({0, 0}, {3, 0});
    part.image = test::random_oracle(w, w, {{"A", Imf::HALF}, {"R", Imf::HALF}, {"Z", Imf::FLOAT}}, 3, 5);
    test::write_oracle(path, part);
    return path;
}

// Replaces the value of the header's box2i attribute `name` (min x, min y, max x, max y).
std::string with_box(std::string bytes, const std::string& name, int32_t x0, int32_t y0, int32_t x1, int32_t y1) {
    const std::string key = name + std::string("\0box2i\0", 7);
    const size_t at = bytes.find(key);
    EXPECT_NE(at, std::string::npos);
    const int32_t box[4] = {x0, y0, x1, y1};
    std::memcpy(&bytes[at + key.size() + 4], box, sizeof box);
    return bytes;
}

TEST(HostileHeader, HugeDataWindowIsRefusedBeforeAllocating) {
    test::TempDir dir;
    const std::string bytes = slurp(small_deep_file(dir));
    struct Case {
        const char* name;
        int32_t x1, y1;
    };
    // 8,166,272 pixels wide (openexr-images' Damaged case), 2^30 rows, both, and beyond 2^30.
    for (const Case& c : {Case{"wide", 8166271, 0}, Case{"tall", 3, (1 << 30) - 1},
                          Case{"huge", (1 << 30) - 1, (1 << 30) - 1}, Case{"absurd", 2147483646, 0}}) {
        const std::string path = (dir / (std::string(c.name) + ".exr")).string();
        spill(path, with_box(bytes, "dataWindow", 0, 0, c.x1, c.y1));
        expect_refused({"inspect", path}, path);
        expect_refused({"flatten", path, "-o", (dir / "out.exr").string()}, path);
        EXPECT_THROW(read_deep_exr(path), Error) << c.name;
    }
    EXPECT_FALSE(std::filesystem::exists(dir / "out.exr"));
}

TEST(HostileHeader, HugeSampleCountIsRefusedBeforeAllocating) {
    test::TempDir dir;
    const std::string small = small_deep_file(dir);
    std::string bytes = slurp(small);
    // The chunk's leader: y (4 bytes), packed count-table size, packed size, unpacked size (8 each),
    // then the count table and the samples. Claim 2^40 samples of 8 bytes.
    exr_context_t ctx = nullptr;
    ASSERT_EQ(exr_start_read(&ctx, small.c_str(), nullptr), EXR_ERR_SUCCESS);
    exr_chunk_info_t ci;
    ASSERT_EQ(exr_read_scanline_chunk_info(ctx, 0, 0, &ci), EXR_ERR_SUCCESS);
    exr_finish(&ctx);
    // 2^40 samples (OpenEXR's chunk reader refuses the leader itself) and 2^27 samples, 1 GiB,
    // which only the expansion bound of the stored bytes refutes.
    for (const auto& [samples, says] : {std::pair<uint64_t, std::string>{uint64_t(1) << 40, "damaged"},
                                        {uint64_t(1) << 27, "claims 1.00 GiB of samples from"}}) {
        const uint64_t claim = samples * 8;
        std::memcpy(&bytes[ci.sample_count_data_offset - 8], &claim, 8);
        const std::string path = (dir / ("samples" + std::to_string(samples) + ".exr")).string();
        spill(path, bytes);
        expect_refused({"inspect", path}, path);
        expect_refused({"flatten", path, "-o", (dir / "out.exr").string()}, path);
        try {
            read_deep_exr(path);
            ADD_FAILURE() << "no error";
        } catch (const Error& e) {
            EXPECT_NE(e.problem().find(says), std::string::npos) << e.what();
        }
    }
}

TEST(HostileHeader, EveryDamagedFileInBoundedMemory) {
    test::TempDir dir;
    for (const auto& e : std::filesystem::directory_iterator(test::data_dir() / "damaged")) {
        const std::string path = e.path().string();
        // None of them has Z and A, so flatten refuses every one (inspect may describe some).
        expect_refused({"flatten", path, "-o", (dir / "out.exr").string()}, path);
        const ChildRun r = run_measured({"inspect", "--json", path}, kTimeout);
        EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 2) << path << ": " << r.err;
        EXPECT_LT(r.peak_mib, kMaxMiB) << path;
        EXPECT_LT(r.seconds, kMaxSeconds) << path;
    }
}

}  // namespace
}  // namespace multirig
