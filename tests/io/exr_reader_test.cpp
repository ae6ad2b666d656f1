// DeepExrReader against OpenEXR's own API and oiiotool's figures, on the shipped Weta files and on
// files the tests write with OpenEXR directly.
#include "multirig/io/exr_reader.h"

#include <gtest/gtest.h>

#include <OpenEXR/ImfDeepScanLineInputFile.h>

#include <cmath>
#include <limits>

#include "exr_test_files.h"
#include "multirig/base/error.h"
#include "multirig/deep/deep_merge.h"
#include "multirig/deep/flat_image.h"
#include "multirig/io/flat_exr_reader.h"
#include "support/test_support.h"

namespace multirig {
namespace {

std::string weta(const std::string& name) {
    return (test::data_dir() / "openexr-images" / "LowResLeftView" / name).string();
}

// Sum of the count table as OpenEXR's Imf::DeepScanLineInputFile reads it.
uint64_t openexr_total_samples(const std::string& path) {
    Imf::DeepScanLineInputFile in(path.c_str());
    const Imath::Box2i dw = in.header().dataWindow();
    const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    std::vector<uint32_t> counts(size_t(w) * size_t(h));
    Imf::DeepFrameBuffer fb;
    char* base = reinterpret_cast<char*>(reinterpret_cast<uintptr_t>(counts.data()) -
                                         (intptr_t(dw.min.x) + intptr_t(dw.min.y) * w) * 4);
    fb.insertSampleCountSlice(Imf::Slice(Imf::UINT, base, 4, 4 * size_t(w)));
    in.setFrameBuffer(fb);
    in.readPixelSampleCounts(dw.min.y, dw.max.y);
    uint64_t total = 0;
    for (auto c : counts) total += c;
    return total;
}

TEST(DeepExrReader, WetaTotalsMatchOiiotoolAndOpenEXR) {
    // Figures from `oiiotool --stats` (shared/data/README.md).
    const std::pair<const char*, uint64_t> files[] = {
        {"Balls.exr", 162877}, {"Leaves.exr", 291861}, {"Trunks.exr", 49152}};
    for (const auto& [name, expected] : files) {
        DeepExrReader r(weta(name));
        ReadReport rep;
        DeepRows rows = r.read_all(&rep);
        EXPECT_EQ(rows.total_samples(), expected) << name;
        EXPECT_EQ(rows.total_samples(), openexr_total_samples(weta(name))) << name;
        EXPECT_EQ(r.sample_count(r.data_window()), expected) << name;
        EXPECT_EQ(r.display_window(), (Bounds{0, 0, 1024, 576})) << name;
        EXPECT_EQ(rep.nan_z_dropped + rep.alpha_clamped + rep.zback_fixed, 0u) << name;
        EXPECT_TRUE(rows.sorted);
    }
}

TEST(DeepExrReader, WetaValuesEqualOpenEXRDirectRead) {
    const std::string path = weta("Balls.exr");
    test::OracleImage oracle = test::read_oracle(path, 0);
    DeepExrReader r(path);
    EXPECT_EQ(r.data_window(), to_bounds(oracle.data));
    EXPECT_EQ(r.data_window(), (Bounds{131, 170, 895, 576}));  // exrheader: (131 170) - (894 575)
    ReadReport rep;
    DeepRows rows = r.read_all(&rep);
    // Balls is stored sorted (checked here against the oracle's own order), so no pixel moves
    // and every value equals OpenEXR's in file order.
    const auto first = oracle.first();
    const int z = oracle.channel("Z");
    uint64_t oracle_unsorted = 0;
    for (size_t p = 0; p < oracle.counts.size(); ++p)
        for (uint64_t s = first[p] + 1; s < first[p + 1]; ++s)
            if (oracle.values[size_t(z)][s] < oracle.values[size_t(z)][s - 1]) {
                ++oracle_unsorted;
                break;
            }
    EXPECT_EQ(rep.pixels_sorted, oracle_unsorted);
    ASSERT_EQ(oracle_unsorted, 0u);
    test::expect_rows_match_oracle(rows, oracle);
    // Channel types as in the file: R, G, B, A half, Z float.
    for (const auto& c : r.channels())
        EXPECT_EQ(c.type, c.name == "Z" ? SampleType::Float : SampleType::Half) << c.name;
}

TEST(DeepExrReader, RegionEqualsSamePixelsOfWholeRead) {
    DeepExrReader r(weta("Leaves.exr"));
    DeepRows all = r.read_all();
    const Bounds region{300, 200, 650, 260};
    DeepRows part = r.read(region);
    ASSERT_EQ(part.region, region);
    EXPECT_EQ(part.total_samples(), r.sample_count(region));
    uint64_t total = 0;
    for (int y = region.y0; y < region.y1; ++y)
        for (int x = region.x0; x < region.x1; ++x) {
            ASSERT_EQ(part.sample_count(x, y), all.sample_count(x, y)) << x << "," << y;
            uint64_t a = all.first_sample(x, y), b = part.first_sample(x, y);
            for (uint32_t k = 0; k < part.sample_count(x, y); ++k)
                for (size_t c = 0; c < all.channels.size(); ++c)
                    ASSERT_EQ(part.channels[c].values[b + k], all.channels[c].values[a + k]);
            total += part.sample_count(x, y);
        }
    EXPECT_GT(total, 1000u);  // the region is not empty, so the comparison means something
}

TEST(DeepExrReader, RegionOutsideDataWindowIsEmpty) {
    DeepExrReader r(weta("Balls.exr"));  // data window [131, 895) x [170, 576)
    DeepRows all = r.read_all();
    const Bounds region{500, 500, 1000, 600};  // sticks out right and below
    DeepRows part = r.read(region);
    uint64_t inside = 0;
    for (int y = region.y0; y < region.y1; ++y)
        for (int x = region.x0; x < region.x1; ++x) {
            if (x >= 895 || y >= 576) {
                EXPECT_EQ(part.sample_count(x, y), 0u) << x << "," << y;
            } else {
                ASSERT_EQ(part.sample_count(x, y), all.sample_count(x, y));
                inside += part.sample_count(x, y);
            }
        }
    EXPECT_GT(inside, 0u);
    // Wholly outside: right shape, no samples.
    DeepRows none = r.read({0, 0, 50, 10});
    EXPECT_EQ(none.offsets.size(), 501u);
    EXPECT_EQ(none.total_samples(), 0u);
    EXPECT_EQ(r.sample_count({0, 0, 50, 10}), 0u);
}

// A 4x2 image whose pixels are written with reversed depth order where marked.
TEST(DeepExrReader, SortsUnsortedPixelsAndCountsThem) {
    test::TempDir dir;
    const std::string path = (dir / "unsorted.exr").string();
    test::OraclePart part;
    part.image = test::random_oracle(Imath::Box2i({0, 0}, {15, 7}), Imath::Box2i({0, 0}, {15, 7}),
                                     {{"A", Imf::HALF}, {"R", Imf::HALF}, {"Z", Imf::FLOAT}}, 4, 7);
    // Reverse every third pixel with >= 2 samples: those must come back sorted and be counted.
    auto& img = part.image;
    const auto first = img.first();
    const test::OracleImage sorted = img;
    uint64_t reversed = 0;
    for (size_t p = 0; p < img.counts.size(); ++p) {
        if (img.counts[p] < 2 || p % 3) continue;
        for (auto& v : img.values) std::reverse(v.begin() + long(first[p]), v.begin() + long(first[p + 1]));
        ++reversed;
    }
    ASSERT_GT(reversed, 5u);
    test::write_oracle(path, part);
    ReadReport rep;
    DeepRows rows = DeepExrReader(path).read_all(&rep);
    EXPECT_EQ(rep.pixels_sorted, reversed);
    EXPECT_TRUE(rows.sorted);
    test::expect_rows_match_oracle(rows, sorted);
}

TEST(DeepExrReader, SanitisingRulesAppliedAndCounted) {
    test::TempDir dir;
    const std::string path = (dir / "bad_values.exr").string();
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    test::OraclePart part;
    auto& img = part.image;
    img.display = img.data = Imath::Box2i({0, 0}, {3, 0});
    img.channels = {{"A", Imf::FLOAT}, {"R", Imf::FLOAT}, {"Z", Imf::FLOAT}, {"ZBack", Imf::FLOAT}};
    // pixel 0: NaN Z, then a good sample; pixel 1: +inf Z only; pixel 2: A = -0.5 and A = 2 (R 1);
    // pixel 3: ZBack 4 < Z 5, then ZBack NaN.
    img.counts = {2, 1, 2, 2};
    //                 p0 ------  p1   p2 -------  p3 ------
    img.values = {/*A*/ {0.5f, 0.5f, 0.5f, -0.5f, 2.0f, 0.5f, 0.5f},
                  /*R*/ {0.1f, 0.2f, 0.3f, 0.4f, 1.0f, 0.25f, 0.25f},
                  /*Z*/ {nan, 3.0f, inf, 1.0f, 2.0f, 5.0f, 6.0f},
                  /*ZB*/ {nan, 3.5f, inf, 1.0f, 2.0f, 4.0f, nan}};
    test::write_oracle(path, part);
    ReadReport rep;
    DeepRows rows = DeepExrReader(path).read_all(&rep);
    EXPECT_EQ(rep.nan_z_dropped, 2u);
    EXPECT_EQ(rep.alpha_clamped, 2u);
    EXPECT_EQ(rep.zback_fixed, 2u);
    EXPECT_EQ(rep.samples_read, 7u);
    ASSERT_EQ(rows.total_samples(), 5u);
    const int a = rows.alpha_channel(), r = rows.find("R"), z = rows.z_channel(), zb = rows.zback_channel();
    EXPECT_EQ(rows.sample_count(0, 0), 1u);
    EXPECT_EQ(rows.channels[size_t(z)].values[0], 3.0f);
    EXPECT_EQ(rows.sample_count(1, 0), 0u);
    uint64_t s = rows.first_sample(2, 0);
    EXPECT_EQ(rows.channels[size_t(a)].values[s], 0.0f);       // -0.5 -> 0, colour kept
    EXPECT_EQ(rows.channels[size_t(r)].values[s], 0.4f);
    EXPECT_EQ(rows.channels[size_t(a)].values[s + 1], 1.0f);   // 2 -> 1, colour / 2
    EXPECT_EQ(rows.channels[size_t(r)].values[s + 1], 0.5f);
    s = rows.first_sample(3, 0);
    EXPECT_EQ(rows.channels[size_t(zb)].values[s], 5.0f);      // ZBack 4 < Z 5 -> point sample
    EXPECT_EQ(rows.channels[size_t(zb)].values[s + 1], 6.0f);  // NaN ZBack -> Z
    EXPECT_FALSE(rep.to_string().empty());
}

TEST(DeepExrReader, MemoryCapIsCheckedBeforeReading) {
    ReadOptions opt;
    opt.max_memory = 256 * 1024;  // one row fits (about 100 KiB); the whole image does not
    DeepExrReader r(weta("Leaves.exr"), opt);
    EXPECT_NO_THROW(r.read({0, 300, 1024, 301}));
    try {
        r.read(r.data_window());
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("--max-memory cap of 256.0 KiB"), std::string::npos) << e.what();
        EXPECT_EQ(e.where(), weta("Leaves.exr"));
    }
}

TEST(DeepExrReader, ViewsAndPartsChoose) {
    DeepExrReader r(weta("Balls.exr"));  // one part "rgba.left" with view "left"
    EXPECT_EQ(r.views(), std::vector<std::string>{"left"});
    EXPECT_EQ(r.view(), "left");
    ReadOptions left;
    left.view = "left";
    EXPECT_NO_THROW(DeepExrReader(weta("Balls.exr"), left));
    ReadOptions right;
    right.view = "right";
    EXPECT_THROW(DeepExrReader(weta("Balls.exr"), right), Error);
    ReadOptions named;
    named.part = "rgba.left";
    EXPECT_NO_THROW(DeepExrReader(weta("Balls.exr"), named));
    named.part = "nope";
    EXPECT_THROW(DeepExrReader(weta("Balls.exr"), named), Error);
    EXPECT_TRUE(DeepExrReader::is_deep(weta("Balls.exr")));
    EXPECT_FALSE(DeepExrReader::is_deep(weta("composited.exr")));
    EXPECT_FALSE(DeepExrReader::is_deep(weta("missing.exr")));
}

// Render passes in one file, as production renderers write them: Balls as part "beauty" and
// Leaves as part "volumes" of one multi-part file (view left, written with OpenEXR's API). The
// reader merges them as passes: exactly merge_passes of the two shipped files, and `flatten` of
// the one file equals `flatten` of the two.
TEST(DeepExrReader, PassesInOneFileAreMerged) {
    test::TempDir dir;
    const std::string path = (dir / "passes.exr").string();
    std::vector<test::OraclePart> parts(2);
    parts[0].image = test::read_oracle(weta("Balls.exr"));
    parts[0].name = "beauty";
    parts[1].image = test::read_oracle(weta("Leaves.exr"));
    parts[1].name = "volumes";
    for (auto& p : parts) p.view = "left";
    test::write_oracle_parts(path, parts);

    const DeepRows balls = read_deep_exr(weta("Balls.exr")), leaves = read_deep_exr(weta("Leaves.exr"));
    const DeepRows* both[] = {&balls, &leaves};
    ReadOptions left;
    left.view = "left";
    DeepExrReader r(path, left);
    EXPECT_EQ(r.part_indices(), (std::vector<int>{0, 1}));
    EXPECT_EQ(r.views(), std::vector<std::string>{"left"});
    ReadReport rep;
    const DeepRows merged = r.read_all(&rep);
    test::expect_same_rows(merged, merge_passes(both, 1));
    EXPECT_EQ(rep.samples_read, 162877u + 291861u);
    EXPECT_EQ(r.sample_count(r.data_window()), 162877u + 291861u);
    EXPECT_TRUE(r.warnings().empty());

    const std::string one = (dir / "one.exr").string(), two = (dir / "two.exr").string();
    ASSERT_EQ(test::run_cli("flatten '" + path + "' -o '" + one + "'").exit_code, 0);
    ASSERT_EQ(test::run_cli("flatten '" + weta("Balls.exr") + "' '" + weta("Leaves.exr") + "' -o '" + two + "'")
                  .exit_code, 0);
    const FlatImage a = read_flat_exr(one), b = read_flat_exr(two);
    ASSERT_EQ(a.data_window, b.data_window);
    ASSERT_EQ(a.channels.size(), b.channels.size());
    for (size_t c = 0; c < a.channels.size(); ++c) EXPECT_EQ(a.channels[c].values, b.channels[c].values);
}

}  // namespace
}  // namespace multirig
