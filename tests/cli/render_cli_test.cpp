// `multirig render` end to end: real files, checked with OpenEXR's own API, `multirig inspect`
// and (when installed) oiiotool.
#include <OpenEXR/ImfAttribute.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepScanLineInputFile.h>
#include <OpenEXR/ImfDeepScanLineInputPart.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "multirig/io/exr_reader.h"
#include "support/test_support.h"

namespace multirig {
namespace {
using test::run_cli;
using test::TempDir;

std::string q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// Total samples of a deep scanline file (part `part`), from OpenEXR's sample count table.
uint64_t exr_total_samples(const std::string& path, int part = 0) {
    Imf::MultiPartInputFile mp(path.c_str());
    Imf::DeepScanLineInputPart in(mp, part);
    Imath::Box2i dw = in.header().dataWindow();
    int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    std::vector<unsigned int> counts(size_t(w) * size_t(h));
    Imf::DeepFrameBuffer fb;
    fb.insertSampleCountSlice(Imf::Slice(Imf::UINT,
                                         (char*)(counts.data() - dw.min.x - size_t(dw.min.y) * w),
                                         sizeof(unsigned), sizeof(unsigned) * size_t(w)));
    in.setFrameBuffer(fb);
    in.readPixelSampleCounts(dw.min.y, dw.max.y);
    uint64_t total = 0;
    for (unsigned c : counts) total += c;
    return total;
}

std::string read_bytes(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

double number_attr(const Imf::Header& h, const char* name) {
    const auto* a = h.findTypedAttribute<Imf::DoubleAttribute>(name);
    EXPECT_NE(a, nullptr) << name;
    return a ? a->value() : std::nan("");
}
std::string string_attr(const Imf::Header& h, const char* name) {
    const auto* a = h.findTypedAttribute<Imf::StringAttribute>(name);
    EXPECT_NE(a, nullptr) << name;
    return a ? a->value() : "";
}

TEST(RenderCli, CastleWritesFourDeepFilesWithConsistentTotals) {
    TempDir dir;
    auto out = dir / "castle";
    auto r = run_cli("render --scene castle --size 128x54 --threads 2 -o " + q(out));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    // Progress: one line per file.
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 4) << r.err;
    EXPECT_EQ(test::list_dir(out), (std::vector<std::string>{"bg.left.exr", "bg.right.exr",
                                                             "fg.left.exr", "fg.right.exr"}));
    bool oiio = test::have_program("oiiotool");
    for (const char* rig : {"fg", "bg"})
        for (const char* eye : {"left", "right"}) {
            std::string path = (out / (std::string(rig) + "." + eye + ".exr")).string();
            uint64_t total = exr_total_samples(path);
            EXPECT_GT(total, 128u * 54u / 2) << path;
            // multirig inspect (io helper) agrees with OpenEXR's count table.
            auto ins = run_cli("inspect --json " + q(path));
            ASSERT_EQ(ins.exit_code, 0) << ins.err;
            auto j = nlohmann::json::parse(ins.out);
            EXPECT_EQ(j["parts"][0]["deep_stats"]["total_samples"].get<uint64_t>(), total);
            EXPECT_EQ(j["parts"][0]["deep_stats"]["unsorted_pixels"].get<uint64_t>(), 0u);
            // And the io reader.
            EXPECT_EQ(read_deep_exr(path).total_samples(), total);
            if (oiio) {
                auto st = test::run_shell("oiiotool --stats " + q(path));
                ASSERT_EQ(st.exit_code, 0) << st.err;
                std::smatch m;
                ASSERT_TRUE(std::regex_search(
                    st.out, m, std::regex("Total deep samples in all pixels: (\\d+)")))
                    << st.out;
                EXPECT_EQ(std::stoull(m[1].str()), total) << path;
            }
            // Header: camera and rig values, scaled to 128 wide (f 1800 -> 112.5, HIT scaled too
            // so the convergence stays 10 / 30), tidy state, channels.
            Imf::MultiPartInputFile mp(path.c_str());
            const Imf::Header& h = mp.header(0);
            EXPECT_EQ(string_attr(h, "multirig:rig"), rig);
            EXPECT_EQ(string_attr(h, "multirig:eye"), eye);
            EXPECT_EQ(string_attr(h, "multirig:scene"), "castle");
            EXPECT_DOUBLE_EQ(number_attr(h, "multirig:focal_px"), 112.5);
            bool fg = std::string(rig) == "fg";
            EXPECT_DOUBLE_EQ(number_attr(h, "multirig:interaxial"), fg ? 0.2 : 1.0);
            EXPECT_NEAR(number_attr(h, "multirig:hit_px"), fg ? 112.5 * 0.2 / 10 : 112.5 / 30,
                        1e-12);
            EXPECT_NEAR(number_attr(h, "multirig:convergence"), fg ? 10 : 30, 1e-9);
            EXPECT_TRUE(Imf::hasDeepImageState(h));
            EXPECT_EQ(Imf::deepImageState(h), Imf::DIS_TIDY);
            EXPECT_NE(h.channels().findChannel("Z"), nullptr);
            EXPECT_EQ(h.channels().findChannel("ZBack"), nullptr);  // castle has no volumes
            EXPECT_EQ(h.channels().findChannel("A")->type, Imf::HALF);
        }
}

TEST(RenderCli, SameSeedSameBytesOtherSeedOtherBytes) {
    TempDir dir;
    for (const char* sub : {"a", "b"}) {
        auto r = run_cli("render --scene lines --size 96x40 --seed 3 --spp 4 -o " + q(dir / sub));
        ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    auto r = run_cli("render --scene lines --size 96x40 --seed 4 --spp 4 --threads 1 -o " +
                     q(dir / "c"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const char* f : {"fg.left.exr", "fg.right.exr", "bg.left.exr", "bg.right.exr"}) {
        auto cmp = test::run_shell("cmp " + q(dir / "a" / f) + " " + q(dir / "b" / f));
        EXPECT_EQ(cmp.exit_code, 0) << f << cmp.out;
        EXPECT_NE(read_bytes(dir / "a" / f), read_bytes(dir / "c" / f)) << f;
    }
}

TEST(RenderCli, MultiviewFogHasTwoViewPartsWithZBack) {
    TempDir dir;
    auto r = run_cli("render --scene fog --size 64x27 --multiview -o " + q(dir / "mv"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto single = run_cli("render --scene fog --size 64x27 -o " + q(dir / "sv"));
    ASSERT_EQ(single.exit_code, 0) << single.err;
    EXPECT_EQ(test::list_dir(dir / "mv"), (std::vector<std::string>{"bg.exr", "fg.exr"}));
    for (const char* rig : {"fg", "bg"}) {
        std::string path = (dir / "mv" / (std::string(rig) + ".exr")).string();
        Imf::MultiPartInputFile mp(path.c_str());
        ASSERT_EQ(mp.parts(), 2);
        for (int part = 0; part < 2; ++part) {
            const Imf::Header& h = mp.header(part);
            const char* eye = part == 0 ? "left" : "right";
            ASSERT_TRUE(h.hasView());
            EXPECT_EQ(h.view(), eye);
            EXPECT_NE(h.channels().findChannel("ZBack"), nullptr);
            // The view holds exactly what the single-view file of that eye holds (same seed).
            std::string sv = (dir / "sv" / (std::string(rig) + "." + eye + ".exr")).string();
            EXPECT_EQ(exr_total_samples(path, part), exr_total_samples(sv));
            ReadOptions o;
            o.view = eye;
            DeepRows a = read_deep_exr(path, o), b = read_deep_exr(sv);
            ASSERT_EQ(a.offsets, b.offsets);
            int zb = a.zback_channel();
            EXPECT_EQ(a.channels[size_t(zb)].values, b.channels[size_t(b.zback_channel())].values);
        }
    }
}

// Bad input: exit 2, one line naming the file and JSON path, nothing written (the output folder
// is not even created).
TEST(RenderCli, BadInputExitsTwoWithJsonPathAndLeavesNoOutput) {
    TempDir dir;
    {
        std::ofstream(dir / "bad.json") << R"({"objects": [
            {"type": "sphere", "center": [0, 0, 5], "radius": 1, "color": [1, 1, 1]},
            {"type": "sphere", "center": [0, 0, 5], "radius": -1, "color": [1, 1, 1]}]})";
        std::ofstream(dir / "good.json") << R"({"objects": [
            {"type": "sphere", "center": [0, 0, 5], "radius": 1, "color": [1, 1, 1]}]})";
        std::ofstream(dir / "bad.rigs.json") << R"({"camera": {"width": 64, "height": 32,
            "focal_px": 50}, "rigs": [{"name": "a", "interaxial": -1, "convergence": 10}]})";
        std::ofstream(dir / "slash.rigs.json") << R"({"camera": {"width": 64, "height": 32,
            "focal_px": 50}, "rigs": [{"name": "a/b", "interaxial": 1, "convergence": 10}]})";
        std::ofstream(dir / "nul.rigs.json") << R"({"camera": {"width": 64, "height": 32,
            "focal_px": 50}, "rigs": [{"name": "x\u0000y", "interaxial": 1, "convergence": 10}]})";
        std::ofstream(dir / "good.rigs.json") << R"({"camera": {"width": 64, "height": 32,
            "focal_px": 50}, "rigs": [{"name": "a", "interaxial": 1, "convergence": 10}]})";
    }
    struct Case {
        std::string args, message;
    };
    std::string o = " -o " + q(dir / "out");
    std::vector<Case> cases = {
        {"render --scene " + q(dir / "bad.json") + " --rigs " + q(dir / "good.rigs.json") + o,
         (dir / "bad.json").string() + ": objects[1].radius: must be > 0"},
        {"render --scene " + q(dir / "good.json") + " --rigs " + q(dir / "bad.rigs.json") + o,
         (dir / "bad.rigs.json").string() + ": rigs[0].interaxial: must be > 0"},
        {"render --scene castle --rigs " + q(dir / "slash.rigs.json") + o,
         (dir / "slash.rigs.json").string() +
             ": rigs[0].name: 'a/b' cannot be used in a file name"},
        {"render --scene castle --rigs " + q(dir / "nul.rigs.json") + o,
         (dir / "nul.rigs.json").string() +
             ": rigs[0].name: 'x\\x00y' holds a control character"},  // any rigs file's rule
        {"render --scene " + q(dir / "good.json") + o, "--rigs: required when --scene is a file"},
        {"render --scene " + q(dir / "missing.json") + o,
         (dir / "missing.json").string() + ": cannot open file"},
        {"render --scene castle --size 100by20" + o, "--size: must be WxH"},
        {"render --scene castle --size 0x20" + o, "--size: must be WxH"},
    };
    for (const auto& c : cases) {
        auto r = run_cli(c.args);
        EXPECT_EQ(r.exit_code, 2) << c.args;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_EQ(r.err.rfind("multirig: " + c.message, 0), 0u) << r.err;
        EXPECT_FALSE(std::filesystem::exists(dir / "out")) << c.args;
    }
    auto r = run_cli("render --scene castle --spp 0" + o);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

}  // namespace
}  // namespace multirig
