// Bad input ends in one clear line and exit code 2: never a crash, a hang or a partial output.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "exr_test_files.h"
#include "multirig/base/error.h"
#include "multirig/io/exr_reader.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace multirig {
namespace {

std::string quoted(const std::string& s) { return "'" + s + "'"; }

// Exit 2, exactly one line on stderr, "multirig: <path>: ...". 124 = timeout (30 s: a hang, on a
// machine however slow or loaded), 134 = abort, 139 = segfault are what must never happen.
void expect_clean_failure(const std::string& args, const std::string& path) {
    SCOPED_TRACE(args);
    test::RunResult r = test::run_cli(args, 30);
    EXPECT_NE(r.exit_code, 124) << "timed out";
    EXPECT_NE(r.exit_code, 134) << "aborted";
    EXPECT_NE(r.exit_code, 139) << "crashed";
    EXPECT_EQ(r.exit_code, 2) << r.err;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line: " << r.err;
    EXPECT_EQ(r.err.rfind("multirig: " + path + ": ", 0), 0u) << r.err;
}

std::vector<fs::path> damaged_files() {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(test::data_dir() / "damaged")) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    return files;
}

// OpenEXR 3.1.5 reads this fuzz case whole (every ripmap level, counts and samples, checked with
// Imf::DeepTiledInputFile by hand); its defect for us is that it has no Z and no A channel, so
// `inspect` describes it and `inspect --check` (deep-input requirements) refuses it.
const char* kReadableFuzzCase = "imf_test_deep_tile_file_fuzz_broken_exr";

TEST(DamagedInput, EveryShippedFileFailsCleanly) {
    auto files = damaged_files();
    ASSERT_GE(files.size(), 13u);
    test::TempDir out;
    for (const auto& f : files) {
        expect_clean_failure("inspect --check " + quoted(f.string()), f.string());
        if (f.filename() != kReadableFuzzCase)
            expect_clean_failure("inspect --json " + quoted(f.string()), f.string());
        // The library reader itself throws multirig::Error, never anything else.
        try {
            DeepExrReader r(f.string());
            r.read_all();
            ADD_FAILURE() << "no error for " << f;
        } catch (const Error& e) {
            EXPECT_EQ(e.where(), f.string());
        } catch (const std::exception& e) {
            ADD_FAILURE() << "not a multirig::Error: " << e.what();
        }
    }
    EXPECT_TRUE(test::list_dir(out.path()).empty());
}

TEST(DamagedInput, TruncatedBalls) {
    const fs::path balls = test::data_dir() / "openexr-images" / "LowResLeftView" / "Balls.exr";
    std::ifstream in(balls, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GT(bytes.size(), 100000u);
    test::TempDir dir;
    // In the header, in the offset table, in the middle of the pixels, 10 bytes short of the end.
    for (size_t size : {size_t(3), size_t(200), size_t(600), size_t(4000), bytes.size() / 2, bytes.size() - 10}) {
        const std::string path = (dir / ("cut" + std::to_string(size) + ".exr")).string();
        std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(size));
        expect_clean_failure("inspect " + quoted(path), path);
        EXPECT_THROW(DeepExrReader(path).read_all(), Error) << size;
    }
    EXPECT_EQ(test::list_dir(dir.path()).size(), 6u);  // only the inputs
}

TEST(DamagedInput, WrongKindOfFile) {
    test::TempDir dir;
    const std::string flat = (test::data_dir() / "openexr-images" / "LowResLeftView" / "composited.exr").string();
    expect_clean_failure("inspect --check " + quoted(flat), flat);
    EXPECT_THROW(DeepExrReader{flat}, Error);

    const std::string missing = (dir / "missing.exr").string();
    expect_clean_failure("inspect " + quoted(missing), missing);

    const std::string text = (dir / "notes.exr").string();
    std::ofstream(text) << "not an image\n";
    expect_clean_failure("inspect " + quoted(text), text);

    // Deep files without Z, without A (written with OpenEXR's API).
    for (const auto& [name, channels] :
         std::vector<std::pair<std::string, std::vector<std::pair<std::string, Imf::PixelType>>>>{
             {"noz.exr", {{"A", Imf::HALF}, {"R", Imf::HALF}}},
             {"noa.exr", {{"R", Imf::HALF}, {"Z", Imf::FLOAT}}}}) {
        test::OraclePart part;
        part.image = test::random_oracle(Imath::Box2i({0, 0}, {7, 7}), Imath::Box2i({0, 0}, {7, 7}), channels, 2, 1);
        const std::string path = (dir / name).string();
        test::write_oracle(path, part);
        expect_clean_failure("inspect --check " + quoted(path), path);
        try {
            DeepExrReader r(path);
            ADD_FAILURE();
        } catch (const Error& e) {
            EXPECT_NE(e.problem().find(name == "noz.exr" ? "no Z channel" : "no A channel"), std::string::npos) << e.what();
        }
        EXPECT_EQ(test::run_cli("inspect " + quoted(path), 5).exit_code, 0);  // fine to describe
    }
    const std::string balls = (test::data_dir() / "openexr-images" / "LowResLeftView" / "Balls.exr").string();
    expect_clean_failure("inspect --check --view right " + quoted(balls), balls);
}

TEST(DamagedInput, MemoryCapExceeded) {
    const std::string balls = (test::data_dir() / "openexr-images" / "LowResLeftView" / "Balls.exr").string();
    expect_clean_failure("inspect --max-memory 1K " + quoted(balls), balls);
    test::RunResult r = test::run_cli("inspect --max-memory 1K " + quoted(balls), 5);
    EXPECT_NE(r.err.find("more than the --max-memory cap of 1.00 KiB"), std::string::npos) << r.err;
    // A malformed size names the option.
    r = test::run_cli("inspect --max-memory 12Q " + quoted(balls), 5);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err.rfind("multirig: --max-memory: ", 0), 0u) << r.err;
}

}  // namespace
}  // namespace multirig
