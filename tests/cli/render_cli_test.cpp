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

#include <algorithm>
#include <fstream>
#include <limits>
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
            // bg, clipped at z 20, holds neither the sky (none has samples) nor the ground in
            // front of 20: a third of the pixels have no sample.
            EXPECT_GT(total, 128u * 54u / (std::string(rig) == "fg" ? 2 : 3)) << path;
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
            // The planes of the scene's own shot, blend [20, 60): fg [0, 60), bg [20, inf).
            EXPECT_EQ(number_attr(h, "multirig:near"), fg ? 0.0 : 20.0);
            EXPECT_EQ(number_attr(h, "multirig:far"),
                      fg ? 60.0 : std::numeric_limits<double>::infinity());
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
        // Clipping planes: 0 <= near < far, finite (1e999 is beyond a double: refused as JSON).
        const auto planes = [&](const char* file, const char* keys) {
            std::ofstream(dir / file) << std::string(R"({"camera": {"width": 64, "height": 32,
                "focal_px": 50}, "rigs": [{"name": "a", "interaxial": 1, "convergence": 10, )") +
                                             keys + "}]}";
        };
        planes("far.rigs.json", R"("near": 30, "far": 20)");
        planes("negative.rigs.json", R"("near": -1)");
        planes("infinite.rigs.json", R"("near": 1e999)");
        planes("string.rigs.json", R"("far": "inf")");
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
        {"render --scene castle --rigs " + q(dir / "far.rigs.json") + o,
         (dir / "far.rigs.json").string() +
             ": rigs[0].far: must be greater than near (30), got 20"},
        {"render --scene castle --rigs " + q(dir / "negative.rigs.json") + o,
         (dir / "negative.rigs.json").string() + ": rigs[0].near: must be >= 0, got -1"},
        {"render --scene castle --rigs " + q(dir / "infinite.rigs.json") + o,
         (dir / "infinite.rigs.json").string() + ": invalid JSON"},
        {"render --scene castle --rigs " + q(dir / "string.rigs.json") + o,
         (dir / "string.rigs.json").string() + ": rigs[0].far: must be a number"},
        {"render --scene castle --curved " + q(dir / "good.rigs.json") + " --no-clip" + o,
         "--no-clip: the truth (--curved) is never clipped"},
        {"render --scene fog --frames 1-2" + o,
         "--frames: applies to --shot, or to a built-in scene with a camera move (castle)"},
        {"render --scene castle --frames 1-2 --rigs " + q(dir / "good.rigs.json") + o,
         "--rigs: the camera move's shot gives the rigs of every frame"},
        {"render --scene castle --frames 1-2 --no-clip" + o,
         "--no-clip: does not apply to the camera move (each frame is clipped by its blend)"},
        {"render --scene castle --frames 2-1" + o, "--frames"},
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

// A two-rig shot at 64x27 whose renders do not exist yet: `{rig}` and `{eye}` in `pattern`.
void write_shot(const std::filesystem::path& file, const std::string& pattern) {
    auto name = [&](const char* rig, const char* eye) {
        std::string n = pattern;
        n.replace(n.find("{rig}"), 5, rig);
        if (n.find("{eye}") != std::string::npos) n.replace(n.find("{eye}"), 5, eye);
        return n;
    };
    nlohmann::json j = {
        {"camera", {{"width", 64}, {"height", 27}, {"focal_px", 56.25}}},
        {"rigs",
         {{{"name", "fg"}, {"interaxial", 0.2}, {"convergence", 10},
           {"left", name("fg", "left")}, {"right", name("fg", "right")}},
          {{"name", "bg"}, {"interaxial", 1.0}, {"convergence", 30},
           {"left", name("bg", "left")}, {"right", name("bg", "right")}}}},
        {"blends", {{{"start", 20}, {"end", 60}}}},
        {"output", {{"left", "out/left.####.exr"}, {"right", "out/right.####.exr"}}}};
    std::ofstream(file) << j.dump(2);
}

// The smallest and largest Z of a deep file's samples.
std::pair<float, float> z_range(const std::string& path) {
    const DeepRows rows = read_deep_exr(path);
    const auto& z = rows.channels[size_t(rows.find("Z"))].values;
    if (z.empty()) return {0.f, 0.f};
    return {*std::min_element(z.begin(), z.end()), *std::max_element(z.begin(), z.end())};
}

// `render --shot`: the shot's inputs, frame patterns expanded, each rig inside the planes of the
// shot's blends (fg [0, 60), bg [20, inf)); the composite of them does not warn. The same shot on
// whole-scene renders (`render --rigs`, no planes) warns once per frame, with the plane to clip at.
TEST(RenderCli, ShotRendersItsInputsClippedByItsBlendsAndTheCompositeDoesNotWarn) {
    TempDir dir;
    write_shot(dir / "shot.json", "r/{rig}.{eye}.####.exr");
    auto r = run_cli("render --scene castle --shot " + q(dir / "shot.json") + " --frames 1-2");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(test::list_dir(dir / "r").size(), 8u);
    for (const char* rig : {"fg", "bg"})
        for (const char* eye : {"left", "right"}) {
            const std::string stem = (dir / "r" / (std::string(rig) + "." + eye)).string();
            const std::string f1 = stem + ".0001.exr", f2 = stem + ".0002.exr";
            EXPECT_EQ(read_bytes(f1), read_bytes(f2));  // a still scene
            const bool fg = std::string(rig) == "fg";
            Imf::MultiPartInputFile mp(f1.c_str());
            EXPECT_EQ(number_attr(mp.header(0), "multirig:near"), fg ? 0.0 : 20.0);
            EXPECT_EQ(number_attr(mp.header(0), "multirig:far"),
                      fg ? 60.0 : std::numeric_limits<double>::infinity());
            const auto [zmin, zmax] = z_range(f1);
            if (fg) EXPECT_LT(zmax, 60.f) << f1;
            else EXPECT_GE(zmin, 20.f) << f1;
        }
    r = run_cli("composite " + q(dir / "shot.json") + " --frames 1-2 --threads 2");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err.find("lose what lies behind the blend"), std::string::npos) << r.err;

    // Unclipped renders of the same rigs under the same names: one warning per frame.
    std::ofstream(dir / "rigs.json") << R"({"camera": {"width": 64, "height": 27,
        "focal_px": 56.25}, "rigs": [{"name": "fg", "interaxial": 0.2, "convergence": 10},
        {"name": "bg", "interaxial": 1.0, "convergence": 30}]})";
    r = run_cli("render --scene castle --rigs " + q(dir / "rigs.json") + " -o " + q(dir / "u"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto [zmin, zmax] = z_range((dir / "u" / "bg.left.exr").string());
    EXPECT_LT(zmin, 20.f);  // bg's whole scene: the tree and the sack
    write_shot(dir / "unclipped.json", "u/{rig}.{eye}.exr");
    r = run_cli("composite " + q(dir / "unclipped.json") + " --frames 1 --threads 2 --stats " +
                q(dir / "stats.json"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    // (Every warning of the CLI reads "multirig: warning: ...".)
    const std::regex warning("multirig: warning: rig bg: [0-9,]+ rays \\([0-9.]+%\\) lose what "
                             "lies behind the blend: its renders are not clipped at near 20 "
                             "\\(design.md 2\\)");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(r.err, m, warning)) << r.err;
    std::ifstream sf(dir / "stats.json");
    const auto stats = nlohmann::json::parse(sf);
    ASSERT_EQ(stats.size(), 1u);
    const uint64_t lost = stats[0]["rays_lost_behind_blend"].at(0).get<uint64_t>();
    EXPECT_GT(lost, 0u);
    // The warning gives the same count, grouped by thousands.
    std::string count = m[0].str().substr(std::string("multirig: warning: rig bg: ").size());
    count = count.substr(0, count.find(' '));
    count.erase(std::remove(count.begin(), count.end(), ','), count.end());
    EXPECT_EQ(count, std::to_string(lost));
}

// A rigs file's "near" and "far" clip its rigs (design.md 2), and --no-clip renders the whole
// scene: bg at [20, inf) holds no sample in front of 20, fg at [0, 60) none at 60 or behind,
// and both record their planes; without them a render has no multirig:near.
TEST(RenderCli, RigsFilePlanesClipAndNoClipRendersTheWholeScene) {
    TempDir dir;
    std::ofstream(dir / "rigs.json") << R"({"camera": {"width": 64, "height": 27,
        "focal_px": 56.25}, "rigs": [{"name": "fg", "interaxial": 0.2, "convergence": 10,
        "far": 60}, {"name": "bg", "interaxial": 1.0, "convergence": 30, "near": 20}]})";
    auto r = run_cli("render --scene castle --rigs " + q(dir / "rigs.json") + " -o " +
                     q(dir / "c"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = run_cli("render --scene castle --rigs " + q(dir / "rigs.json") + " --no-clip -o " +
                q(dir / "u"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_GE(z_range((dir / "c" / "bg.left.exr").string()).first, 20.f);
    EXPECT_LT(z_range((dir / "c" / "fg.right.exr").string()).second, 60.f);
    EXPECT_LT(z_range((dir / "u" / "bg.left.exr").string()).first, 20.f);
    EXPECT_GE(z_range((dir / "u" / "fg.right.exr").string()).second, 60.f);
    Imf::MultiPartInputFile clipped((dir / "c" / "bg.left.exr").string().c_str());
    EXPECT_EQ(number_attr(clipped.header(0), "multirig:near"), 20.0);
    Imf::MultiPartInputFile whole((dir / "u" / "bg.left.exr").string().c_str());
    EXPECT_EQ(whole.header(0).findTypedAttribute<Imf::DoubleAttribute>("multirig:near"), nullptr);
}

// `--shot` takes the camera, rigs and planes from the shot: --rigs, --size, --no-clip, -o and
// --multiview do not apply; a frame pattern needs --frames. One line, exit 2, nothing written.
TEST(RenderCli, BadShotRenderArgumentsExitTwoAndWriteNothing) {
    TempDir dir;
    write_shot(dir / "shot.json", "r/{rig}.{eye}.####.exr");
    write_shot(dir / "fixed.json", "f/{rig}.{eye}.exr");
    write_shot(dir / "same.json", "s/{rig}.exr");
    std::ofstream(dir / "rigs.json") << R"({"camera": {"width": 64, "height": 27,
        "focal_px": 56.25}, "rigs": [{"name": "fg", "interaxial": 0.2, "convergence": 10}]})";
    const std::string shot = " --shot " + q(dir / "shot.json") + " --frames 1";
    struct Case {
        std::string args, message;
    };
    const std::vector<Case> cases = {
        {shot + " --rigs " + q(dir / "rigs.json"),
         "--shot: the camera and rigs come from the shot"},
        {shot + " --size 32x13", "--shot: the camera and rigs come from the shot"},
        {shot + " --no-clip", "--no-clip: --shot renders each rig inside the planes"},
        {shot + " -o " + q(dir / "o"), "-o: --shot writes the file names the shot gives"},
        {" --shot " + q(dir / "shot.json"),
         (dir / "shot.json").string() + ": file names hold a frame pattern: give --frames"},
        {" --shot " + q(dir / "fixed.json") + " --frames 1-2",
         (dir / "f" / "fg.left.exr").string() + ": named twice"},
        {" --shot " + q(dir / "same.json") + " --frames 1",
         (dir / "s" / "fg.exr").string() + ": named twice"},
    };
    for (const auto& c : cases) {
        auto r = run_cli("render --scene castle" + c.args);
        EXPECT_EQ(r.exit_code, 2) << c.args;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_EQ(r.err.rfind("multirig: " + c.message, 0), 0u) << r.err;
        for (const char* sub : {"r", "f", "s", "o"})
            EXPECT_FALSE(std::filesystem::exists(dir / sub)) << c.args;
    }
}

}  // namespace
}  // namespace multirig
