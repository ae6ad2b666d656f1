// check_exr_headers: attribute sizes larger than the file are refused before OpenEXR's C++
// library allocates them; valid files pass untouched.
#include "multirig/io/exr_header_check.h"

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "multirig/base/error.h"
#include "multirig/io/exr_inspect.h"
#include "multirig/io/exr_reader.h"
#include "multirig/io/flat_exr_reader.h"
#include "support/test_support.h"

namespace multirig {
namespace {

std::string corpus(const std::string& name) {
    return std::string(MULTIRIG_SOURCE_DIR) + "/fuzz/corpus/reader/" + name;
}

std::string error_of(const std::function<void()>& fn) {
    try {
        fn();
    } catch (const Error& e) {
        return e.what();
    }
    return "(no error)";
}

// A single-part header whose one attribute, of an unknown type, declares 1.6e9 bytes.
std::string write_opaque_claim(const test::TempDir& dir, const std::string& name) {
    std::string bytes("\x76\x2f\x31\x01\x02\x00\x00\x00", 8);  // magic, version 2, single part
    bytes += name + '\0' + "myType" + '\0';
    bytes += std::string("\x00\x63\x68\x61", 4);  // size 0x61686300, little-endian
    bytes += "rest of the file";
    const std::string path = (dir / "claim.exr").string();
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
}

TEST(ExrHeaderCheck, AttributeLargerThanTheFileIsRefusedByEveryReader) {
    test::TempDir dir;
    const std::string path = write_opaque_claim(dir, "big\x1b[2J");
    const std::string message = error_of([&] { check_exr_headers(path); });
    EXPECT_EQ(message.rfind(path + ": cannot read the header: ", 0), 0u) << message;
    EXPECT_NE(message.find("big\\x1b[2J"), std::string::npos) << message;  // escaped
    EXPECT_EQ(message.find('\x1b'), std::string::npos) << message;
    EXPECT_NE(message.find("1634231040"), std::string::npos) << message;
    EXPECT_EQ(error_of([&] { DeepExrReader reader(path); }), message);
    EXPECT_EQ(error_of([&] { inspect_exr(path); }), message);
    EXPECT_EQ(error_of([&] { read_flat_exr(path, ""); }), message);
    EXPECT_FALSE(DeepExrReader::is_deep(path));
}

// Files fuzz/reader_fuzzer.cpp found: OpenEXR's C++ library asked for 1.6-2.0 GB, one file took
// 116 s under ASan. Now refused on the header, before OpenEXR reads further ("cannot read the
// header"). The time bound is only against that hang, generous for a slow or loaded machine:
// a refusal takes milliseconds. (The allocations did not show in RSS, their pages were never
// touched; the fuzzer's -malloc_limit_mb caught them.)
TEST(ExrHeaderCheck, FuzzerFindingsAreRefusedQuickly) {
    for (const std::string name :
         {"found_opaque_attribute_size.exr", "found_opaque_attribute_size_empty_type.exr",
          "found_fixed_size_attribute_misread.exr", "found_v2f_declared_256_bytes.exr"}) {
        const auto start = std::chrono::steady_clock::now();
        const std::string message = error_of([&] { inspect_exr(corpus(name)); });
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        EXPECT_EQ(message.rfind(corpus(name) + ": cannot read the header: ", 0), 0u) << message;
        EXPECT_LT(seconds, 30.0) << name;
    }
}

// Found by the reader fuzzer on the core-API reader: a chunk whose stored cumulative sample-count
// table decreases (OpenEXR 3.1's core hands back a negative count) overran the samples.
TEST(ExrHeaderCheck, DecreasingSampleCountTableIsRefused) {
    const std::string path = corpus("found_decreasing_count_table.exr");
    const std::string message = error_of([&] { inspect_exr(path); });
    EXPECT_EQ(message, path + ": rows 1-1: the sample-count table decreases (damaged file)");
    EXPECT_EQ(error_of([&] { read_deep_exr(path); }), message);
}

TEST(ExrHeaderCheck, ValidFilesPass) {
    std::vector<std::string> files;
    for (const char* name : {"Balls.exr", "composited.exr"})
        files.push_back(
            (test::data_dir() / "openexr-images" / "LowResLeftView" / name).string());
    for (const char* name : {"views_multipart.exr", "parts_scanline_tiled.exr", "tiled_rle.exr",
                             "multiview_single_part.exr", "flat.exr"})
        files.push_back(corpus(name));
    for (const auto& f : files) EXPECT_NO_THROW(check_exr_headers(f)) << f;
}

}  // namespace
}  // namespace multirig
