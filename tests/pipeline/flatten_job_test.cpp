// The flatten job (flatten_job.h) against the library's whole-image path: reading every input
// whole, merge_passes (tidy) and flatten give the same pixels as the streamed job, whatever the
// block height. Bad options fail before anything is written.
#include "multirig/pipeline/flatten_job.h"

#include <Imath/half.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "multirig/base/error.h"
#include "multirig/deep/deep_merge.h"
#include "multirig/io/exr_reader.h"
#include "multirig/io/exr_writer.h"
#include "multirig/io/flat_exr_reader.h"
#include "support/synthetic_deep.h"
#include "support/test_support.h"

namespace multirig {
namespace {

std::string data(const char* name) {
    return (test::data_dir() / "openexr-images" / "LowResLeftView" / name).string();
}

// The whole-image oracle: read, merge as passes (tidy), flatten over the union data window.
FlatImage whole_image_flatten(const std::vector<std::string>& inputs) {
    std::vector<DeepRows> rows;
    for (const auto& p : inputs) rows.push_back(read_deep_exr(p));
    std::vector<const DeepRows*> ptrs;
    for (const auto& r : rows) ptrs.push_back(&r);
    const DeepRows merged = merge_passes(ptrs);
    return flatten(merged, merged.region);
}

TEST(FlattenJob, StreamedBlocksEqualTheWholeImageMergeAndFlatten) {
    test::TempDir tmp;
    const std::vector<std::string> inputs = {data("Balls.exr"), data("Trunks.exr")};
    const FlatImage want = whole_image_flatten(inputs);
    for (int block_rows : {64, 7}) {
        FlattenJobOptions o;
        o.block_rows = block_rows;
        o.threads = 2;
        const std::string out = (tmp / ("flat" + std::to_string(block_rows) + ".exr")).string();
        const FlattenJobResult r = run_flatten_job(inputs, out, o);
        ASSERT_EQ(r.reports.size(), 1u);     // one view
        ASSERT_EQ(r.reports[0].size(), 2u);  // per input
        EXPECT_EQ(r.stats.pixels, want.data_window.area());
        const FlatImage got = read_flat_exr(out);
        ASSERT_EQ(got.data_window, want.data_window);
        for (const auto& wc : want.channels) {
            const int c = got.find(wc.spec.name);
            ASSERT_GE(c, 0) << wc.spec.name;
            // The job writes colour and A as half (the inputs' type), Z as float.
            size_t differ = 0;
            for (size_t i = 0; i < wc.values.size(); ++i) {
                const float v =
                    wc.spec.type == SampleType::Half ? float(half(wc.values[i])) : wc.values[i];
                differ += got.channels[size_t(c)].values[i] != v;
            }
            EXPECT_EQ(differ, 0u) << wc.spec.name << " block_rows " << block_rows;
        }
    }
}

TEST(FlattenJob, BadOptionsFailBeforeWriting) {
    test::TempDir tmp;
    FlattenJobOptions o;
    const std::vector<std::string> balls = {data("Balls.exr")};
    auto where = [&](const std::string& out, const FlattenJobOptions& opt) {
        try {
            run_flatten_job(balls, out, opt);
        } catch (const Error& e) {
            return e.where();
        }
        return std::string("(no error)");
    };
    EXPECT_EQ(where((tmp / "x.tif").string(), o), "-o");
    o.view = "all";  // Balls.exr has one view
    EXPECT_EQ(where((tmp / "x.exr").string(), o), balls[0]);
    o.view = "";
    o.block_rows = 0;
    EXPECT_EQ(where((tmp / "x.exr").string(), o), "--block-rows");
    o.block_rows = 64;
    o.max_memory = 1024;
    EXPECT_EQ(where((tmp / "x.png").string(), o), balls[0]);
    EXPECT_TRUE(test::list_dir(tmp.path()).empty());
}

// The flat blocks obey --max-memory: a small cap gives blocks of fewer rows (the same pixels), a
// cap below one row refuses the image before anything is written. A sparse image (one sample per
// row) so that the flat rows, not the reads, meet the cap.
TEST(FlattenJob, FlatBlocksObeyMaxMemory) {
    test::TempDir tmp;
    constexpr int W = 300, H = 20;
    const DeepRows rows = test::make_deep_rows(
        {0, 0, W, H}, {"R", "G", "B"}, false, [](int x, int y, std::vector<test::SyntheticSample>& s) {
            if (x == (7 * y) % W) s.push_back({float(1 + y), 0, 0.5f, {0.1f, 0.2f, float(y)}});
        });
    const std::vector<std::string> in = {(tmp / "sparse.exr").string()};
    write_deep_exr(in[0], rows, {0, 0, W, H});
    FlattenJobOptions o;
    o.threads = 1;
    run_flatten_job(in, (tmp / "all.exr").string(), o);
    const FlatImage all = read_flat_exr((tmp / "all.exr").string());
    const size_t row = size_t(W) * all.channels.size() * sizeof(float);
    o.max_memory = 3 * row;  // blocks of 3 rows instead of 64
    run_flatten_job(in, (tmp / "small.exr").string(), o);
    const FlatImage small = read_flat_exr((tmp / "small.exr").string());
    for (size_t c = 0; c < all.channels.size(); ++c)
        EXPECT_EQ(small.channels[c].values, all.channels[c].values) << all.channels[c].spec.name;
    o.max_memory = row - 1;
    try {
        run_flatten_job(in, (tmp / "none.exr").string(), o);
        ADD_FAILURE() << "no error";
    } catch (const Error& e) {
        EXPECT_EQ(e.where(), in[0]);
        EXPECT_NE(e.problem().find("a row of the flat output needs"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(std::filesystem::exists(tmp / "none.exr"));
}

TEST(FlattenJob, CancelLeavesNoFile) {
    test::TempDir tmp;
    CancelFlag stop{2};  // set before the first block (SIGINT's number)
    FlattenJobOptions o;
    o.cancel = &stop;
    EXPECT_THROW(run_flatten_job({data("Balls.exr")}, (tmp / "x.exr").string(), o), Cancelled);
    EXPECT_TRUE(test::list_dir(tmp.path()).empty());
}

}  // namespace
}  // namespace multirig
