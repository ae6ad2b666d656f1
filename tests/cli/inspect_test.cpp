// `multirig inspect` against oiiotool's figures and files with known content.
#include "multirig/io/exr_inspect.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "exr_test_files.h"
#include "multirig/base/error.h"
#include "multirig/deep/deep_rows.h"
#include "multirig/io/exr_writer.h"
#include "support/test_support.h"

namespace multirig {
namespace {

std::string weta(const std::string& name) {
    return (test::data_dir() / "openexr-images" / "LowResLeftView" / name).string();
}

nlohmann::json inspect_json(const std::string& path) {
    test::RunResult r = test::run_cli("inspect --json '" + path + "'", 30);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out);
}

TEST(Inspect, JsonTotalsEqualOiiotoolFigures) {
    // shared/data/README.md, measured with `oiiotool --stats`: samples and depth range.
    struct Case { const char* file; uint64_t samples; double zmin, zmax; };
    for (const Case& c : {Case{"Balls.exr", 162877, 127.9, 738.1}, Case{"Leaves.exr", 291861, 72.5, 954.4},
                          Case{"Trunks.exr", 49152, 94.3, 991.6}}) {
        nlohmann::json j = inspect_json(weta(c.file));
        ASSERT_EQ(j["parts"].size(), 1u);
        const auto& p = j["parts"][0];
        EXPECT_TRUE(p["deep"].get<bool>());
        EXPECT_EQ(p["type"], "deepscanline");
        const auto& d = p["deep_stats"];
        EXPECT_EQ(d["total_samples"].get<uint64_t>(), c.samples) << c.file;
        EXPECT_EQ(d["point_samples"].get<uint64_t>(), c.samples) << c.file;  // no ZBack: all points
        EXPECT_EQ(d["volume_samples"].get<uint64_t>(), 0u);
        EXPECT_EQ(d["max_samples_per_pixel"].get<uint32_t>(), 2u);  // README: up to 2 per pixel
        // The README rounds to 0.1.
        EXPECT_NEAR(d["depth_range"][0].get<double>(), c.zmin, 0.05) << c.file;
        EXPECT_NEAR(d["depth_range"][1].get<double>(), c.zmax, 0.05) << c.file;
        uint64_t hist_pixels = 0, hist_samples = 0;
        for (auto it = d["samples_per_pixel_histogram"].begin(); it != d["samples_per_pixel_histogram"].end(); ++it) {
            hist_pixels += it.value().get<uint64_t>();
            hist_samples += std::stoull(it.key()) * it.value().get<uint64_t>();
        }
        const auto& dw = p["data_window"];
        EXPECT_EQ(hist_pixels, dw["width"].get<uint64_t>() * dw["height"].get<uint64_t>());
        EXPECT_EQ(hist_samples, c.samples);
    }
    nlohmann::json balls = inspect_json(weta("Balls.exr"));
    EXPECT_NEAR(balls["parts"][0]["deep_stats"]["mean_samples_per_pixel"].get<double>(), 0.53, 0.005);
    EXPECT_EQ(balls["views"], nlohmann::json::array({"left"}));
}

TEST(Inspect, TotalsEqualOiiotoolStatsRunNow) {
    if (!test::have_program("oiiotool")) GTEST_SKIP() << "oiiotool not on PATH";
    for (const char* f : {"Balls.exr", "Leaves.exr", "Trunks.exr"}) {
        test::RunResult r = test::run_shell("oiiotool --stats '" + weta(f) + "'", 30);
        ASSERT_EQ(r.exit_code, 0) << r.err;
        // oiiotool 2.x prints "    Total deep samples in all pixels: 162877".
        // (Plain string search, not <regex>: GCC 12 warns inside std::regex under the sanitizers.)
        auto number_after = [&](const std::string& label) -> uint64_t {
            auto at = r.out.find(label);
            EXPECT_NE(at, std::string::npos) << label << " not in: " << r.out;
            return at == std::string::npos ? 0 : std::stoull(r.out.substr(at + label.size()));
        };
        uint64_t oiio = number_after("Total deep samples in all pixels: ");
        Inspection ins = inspect_exr(weta(f));
        ASSERT_TRUE(ins.parts[0].deep_stats);
        EXPECT_EQ(ins.parts[0].deep_stats->total_samples, oiio) << f;
        EXPECT_EQ(ins.parts[0].deep_stats->max_per_pixel, number_after("Max deep samples in any pixel : "));
    }
}

TEST(Inspect, TextMentionsChannelsAndWindows) {
    test::RunResult r = test::run_cli("inspect '" + weta("Balls.exr") + "'", 30);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    // exrheader: dataWindow (131 170) - (894 575), displayWindow (0 0) - (1023 575).
    EXPECT_NE(r.out.find("channels (5): A half, B half, G half, R half, Z float"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("data window:    (131 170) - (894 575), 764 x 406"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("display window: (0 0) - (1023 575), 1024 x 576"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("deep scanline, zips compression"), std::string::npos);
    EXPECT_NE(r.out.find("162877 total"), std::string::npos);
    EXPECT_NE(r.out.find("owner (string): Copyright 2012 Weta Digital Ltd"), std::string::npos);

    r = test::run_cli("inspect '" + weta("composited.exr") + "'", 30);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("flat scanline"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("data window:    (1 1) - (1022 574)"), std::string::npos) << r.out;  // README
    EXPECT_EQ(r.out.find("deep samples"), std::string::npos);
}

// Found by fuzz/reader_fuzzer.cpp: a string attribute that is not UTF-8 made `inspect --json`
// throw nlohmann's type_error.316 from dump(). Such bytes become U+FFFD.
TEST(Inspect, JsonOfAttributesThatAreNotUtf8) {
    test::TempDir dir;
    const std::string path = (dir / "latin1.exr").string();
    DeepRowsBuilder b({0, 0, 1, 1}, {{"A", SampleType::Half}, {"Z", SampleType::Float}});
    b.end_pixel();
    ExrAttributes attributes;
    attributes.strings["comment"] = "caf\xe9 \xff";  // Latin-1, not UTF-8
    write_deep_exr(path, std::move(b).finish(), {0, 0, 1, 1}, attributes);

    const nlohmann::json j = to_json(inspect_exr(path));
    EXPECT_NO_THROW(j.dump());
    bool found = false;
    for (const auto& a : j["parts"][0]["attributes"])
        if (a["name"] == "comment") {
            found = true;
            EXPECT_EQ(a["value"], "caf\ufffd \ufffd");
        }
    EXPECT_TRUE(found);
    EXPECT_EQ(inspect_json(path)["parts"].size(), 1u);  // and through the CLI
}

TEST(Inspect, ReportsUnsortedVolumeAndTiledParts) {
    test::TempDir dir;
    const std::string path = (dir / "mixed.exr").string();
    std::vector<test::OraclePart> parts(2);
    parts[0].name = "messy";
    parts[0].view = "left";
    parts[0].image = test::random_oracle(Imath::Box2i({0, 0}, {31, 19}), Imath::Box2i({2, 3}, {29, 18}),
                                         {{"A", Imf::HALF}, {"Z", Imf::FLOAT}, {"ZBack", Imf::FLOAT}}, 4, 9);
    parts[1].name = "tiles";
    parts[1].view = "right";
    parts[1].tiled = true;
    parts[1].tile_size = 8;
    parts[1].image = test::random_oracle(Imath::Box2i({0, 0}, {31, 19}), Imath::Box2i({0, 0}, {31, 19}),
                                         {{"A", Imf::HALF}, {"Z", Imf::FLOAT}}, 3, 10);
    // Reverse the samples of every pixel with >= 2 samples of part 0; count what we expect.
    auto& img = parts[0].image;
    const auto first = img.first();
    uint64_t reversed = 0, volume = 0, total = first.back();
    const int z = img.channel("Z"), zb = img.channel("ZBack");
    for (uint64_t s = 0; s < total; ++s) volume += img.values[size_t(zb)][s] > img.values[size_t(z)][s];
    for (size_t p = 0; p < img.counts.size(); ++p) {
        if (img.counts[p] < 2) continue;
        for (auto& v : img.values) std::reverse(v.begin() + long(first[p]), v.begin() + long(first[p + 1]));
        ++reversed;
    }
    ASSERT_GT(volume, 0u);
    test::write_oracle_parts(path, parts);
    Inspection ins = inspect_exr(path);
    ASSERT_EQ(ins.parts.size(), 2u);
    EXPECT_EQ(ins.views, (std::vector<std::string>{"left", "right"}));
    const DeepStatistics& a = *ins.parts[0].deep_stats;
    EXPECT_EQ(a.total_samples, total);
    EXPECT_EQ(a.unsorted_pixels, reversed);
    EXPECT_EQ(a.volume_samples, volume);
    EXPECT_EQ(a.point_samples, total - volume);
    EXPECT_TRUE(ins.parts[1].tiled);
    EXPECT_EQ(ins.parts[1].type, "deeptile");
    EXPECT_EQ(ins.parts[1].deep_stats->total_samples, parts[1].image.first().back());
    EXPECT_EQ(ins.parts[1].deep_stats->unsorted_pixels, 0u);
    nlohmann::json j = to_json(ins);
    EXPECT_EQ(j["parts"][1]["view"], "right");
    EXPECT_NE(to_text(ins).find("pixels not sorted by depth: " + std::to_string(reversed)), std::string::npos);
}

// --depth-range Z0,Z1 counts the point samples with Z in [Z0, Z1) and the volume samples that
// overlap it (Z < Z1, ZBack > Z0), counted here from the written arrays; per pixel over the data
// window. Ranges whose ends fall on sample depths (Z is a whole or half number) test both ends.
TEST(Inspect, DepthRangeCountsSamplesInTheRange) {
    test::TempDir dir;
    const std::string path = (dir / "range.exr").string();
    std::vector<test::OraclePart> parts(1);
    parts[0].image = test::random_oracle(Imath::Box2i({0, 0}, {23, 15}), Imath::Box2i({0, 0}, {23, 15}),
                                         {{"A", Imf::HALF}, {"Z", Imf::FLOAT}, {"ZBack", Imf::FLOAT}}, 6, 11);
    test::write_oracle_parts(path, parts);
    const auto& img = parts[0].image;
    const int z = img.channel("Z"), zb = img.channel("ZBack");
    for (auto [lo, hi] : {std::pair{20.0, 60.0}, std::pair{33.5, 34.0}, std::pair{-1.0, 1e9}}) {
        uint64_t points = 0, volumes = 0;
        for (size_t k = 0; k < img.values[size_t(z)].size(); ++k) {
            const double a = img.values[size_t(z)][k], b = img.values[size_t(zb)][k];
            if (b > a)
                volumes += a < hi && b > lo;
            else
                points += a >= lo && a < hi;
        }
        const Inspection ins = inspect_exr(path, size_t(1) << 30, std::array{lo, hi});
        const DepthRangeCounts& r = *ins.parts[0].deep_stats->in_range;
        EXPECT_EQ(r.point_samples, points) << lo << " " << hi;
        EXPECT_EQ(r.volume_samples, volumes) << lo << " " << hi;
        if (lo < 0) {  // everything
            EXPECT_EQ(r.point_samples, ins.parts[0].deep_stats->point_samples);
            EXPECT_EQ(r.volume_samples, ins.parts[0].deep_stats->volume_samples);
        }
    }
    EXPECT_FALSE(inspect_exr(path).parts[0].deep_stats->in_range.has_value());
    // The command: JSON per pixel, text line, and a bad range refused.
    test::RunResult r = test::run_cli("inspect --json --depth-range 20,60 '" + path + "'", 30);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out)["parts"][0]["deep_stats"]["in_depth_range"];
    EXPECT_EQ(j["range"], nlohmann::json::array({20.0, 60.0}));
    EXPECT_DOUBLE_EQ(j["volume_samples_per_pixel"].get<double>(),
                     double(j["volume_samples"].get<uint64_t>()) / (24 * 16));
    r = test::run_cli("inspect --depth-range 20,60 '" + path + "'", 30);
    EXPECT_NE(r.out.find("in depths [20, 60): point samples"), std::string::npos) << r.out;
    r = test::run_cli("inspect --depth-range 60,20 '" + path + "'", 30);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("multirig: --depth-range: must be Z0,Z1 with Z0 < Z1"), std::string::npos)
        << r.err;
    EXPECT_EQ(parse_depth_range("20,60"), (std::array{20.0, 60.0}));
    for (const char* bad : {"20", "20,", "20;60", "20,60,70", "a,b", "inf,60", "20,20"})
        EXPECT_THROW(parse_depth_range(bad), Error) << bad;
}

TEST(Inspect, ParseByteSize) {
    EXPECT_EQ(parse_byte_size("4G"), size_t(4) << 30);
    EXPECT_EQ(parse_byte_size("512M"), size_t(512) << 20);
    EXPECT_EQ(parse_byte_size("1K"), 1024u);
    EXPECT_EQ(parse_byte_size("1.5GiB"), size_t(3) << 29);
    EXPECT_EQ(parse_byte_size("1000"), 1000u);
    EXPECT_THROW(parse_byte_size("4X"), Error);
    EXPECT_THROW(parse_byte_size(""), Error);
    EXPECT_THROW(parse_byte_size("-3G"), Error);
}

}  // namespace
}  // namespace multirig
