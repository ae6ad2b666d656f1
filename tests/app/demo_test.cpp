// `multirig demo`: writes every file its README.txt lists, `multirig composite DIR/shot.json`
// reproduces the demo's main composite pixel for pixel (oracle: OpenEXR's own reader), a rerun
// with nothing changed skips every stage, and the stats hold the errors against the truth.
#include <OpenEXR/ImfArray.h>
#include <OpenEXR/ImfRgbaFile.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "multirig/io/png_reader.h"
#include "support/frame_sequence.h"
#include "support/test_support.h"

namespace multirig {
namespace {
namespace fs = std::filesystem;
using test::run_cli;
using test::TempDir;

struct Pixels {
    int w = 0, h = 0;
    std::vector<Imf::Rgba> px;
};

Pixels read_rgba(const fs::path& path) {
    Imf::RgbaInputFile f(path.c_str());
    const Imath::Box2i dw = f.dataWindow();
    Pixels p;
    p.w = dw.max.x - dw.min.x + 1;
    p.h = dw.max.y - dw.min.y + 1;
    p.px.resize(size_t(p.w) * size_t(p.h));
    f.setFrameBuffer(p.px.data() - dw.min.x - dw.min.y * p.w, 1, size_t(p.w));
    f.readPixels(dw.min.y, dw.max.y);
    return p;
}

std::vector<std::string> readme_files(const fs::path& readme) {
    std::ifstream f(readme);
    std::vector<std::string> files;
    const std::regex line("^  ([^ :]+): .+$");
    std::smatch m;
    for (std::string l; std::getline(f, l);)
        if (std::regex_match(l, m, line)) files.push_back(m[1]);
    return files;
}

// holes.crop.png: three panels between bars (the paper's taking and the defaults on unclipped
// renders, the defaults on clipped renders), the window stats.json names, each pixel scaled up;
// the panels differ, and each has fewer pixels of low alpha than the one before it in the
// left-eye EXRs it was made from (at 128x54: the holes inside and behind the blend).
void check_holes_crop(const fs::path& dir, const nlohmann::json& crop) {
    ASSERT_TRUE(crop.is_object()) << crop;
    const int x0 = crop["x0"], y0 = crop["y0"], x1 = crop["x1"], y1 = crop["y1"];
    const int s = crop["scale"];
    ASSERT_EQ(s, 4);
    ASSERT_GT(x1 - x0, 0);
    ASSERT_GT(y1 - y0, 0);
    ASSERT_EQ(crop["panels"], nlohmann::json::array({"before", "unclipped", "bezier"}));
    const Rgba8Image png = read_png((dir / "holes.crop.png").string());
    const int panel = (x1 - x0) * s;
    ASSERT_EQ(png.width, 3 * panel + 2 * s);  // the panels and two bars of s columns
    ASSERT_EQ(png.height, (y1 - y0) * s);
    size_t differ = 0;
    for (int y = 0; y < png.height; ++y)
        for (int x = 0; x < panel; ++x)
            differ +=
                !std::equal(png.pixel(x, y), png.pixel(x, y) + 3, png.pixel(x + panel + s, y));
    EXPECT_GT(differ, 0u);
    size_t low[3] = {0, 0, 0};
    const char* files[3] = {"before.left.exr", "unclipped.left.exr", "left.exr"};
    for (int k = 0; k < 3; ++k) {
        const Pixels p = read_rgba(dir / files[k]);
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) low[k] += float(p.px[size_t(y * p.w + x)].a) < 0.9f;
    }
    std::cout << "holes crop [" << x0 << ", " << x1 << ") x [" << y0 << ", " << y1
              << "): pixels with alpha < 0.9: paper's taking " << low[0]
              << ", defaults unclipped " << low[1] << ", defaults clipped " << low[2] << "\n";
    EXPECT_LT(low[1], low[0]);
    EXPECT_LT(low[2], low[1]);
}

// The compositor's warning of unclipped renders (design.md 2): it fires on the variants
// composited from renders-unclipped/ with its count, and never on those from the clipped renders.
void check_unclipped_warning(const nlohmann::json& stats) {
    for (const auto& v : stats["variants"]) {
        const uint64_t lost = v["composite"]["rays_lost_behind_blend"].at(0).get<uint64_t>();
        const bool unclipped = v["name"] == "unclipped" || v["name"] == "before";
        if (!unclipped) {
            EXPECT_EQ(lost, 0u) << v["name"];
            EXPECT_TRUE(v["warnings"].empty()) << v["name"] << v["warnings"];
            continue;
        }
        EXPECT_GT(lost, 0u) << v["name"];
        ASSERT_EQ(v["warnings"].size(), 1u) << v["name"];
        const std::string w = v["warnings"][0];
        std::cout << v["name"].get<std::string>() << ": " << w << "\n";
        EXPECT_EQ(w.rfind("rig bg: ", 0), 0u) << w;
        EXPECT_NE(w.find(" rays ("), std::string::npos) << w;
        EXPECT_NE(w.find("lose what lies behind the blend: its renders are not clipped at near 20 "
                         "(design.md 2)"),
                  std::string::npos)
            << w;
    }
}

TEST(Demo, WritesWhatItsReadmeListsAndTheShotReproducesIt) {
    TempDir tmp;
    const fs::path dir = tmp / "demo";
    auto r = run_cli("demo -o '" + dir.string() + "' --size 128x54 --spp 2 --threads 2", 120);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("bezier"), std::string::npos) << r.out;

    const auto files = readme_files(dir / "README.txt");
    // 4 clipped and 4 unclipped renders, 7 variants x 5 files, the holes crop, 4 truth files,
    // stats, analyze x2, stamps, README.
    EXPECT_EQ(files.size(), 8u + 35u + 1u + 4u + 5u);
    for (const auto& f : files) EXPECT_TRUE(fs::is_regular_file(dir / f)) << f;
    for (const char* f :
         {"shot.json", "shot-hard.json", "shot-linear.json", "shot-paper.json", "shot-before.json",
          "before.left.exr", "holes.crop.png", "left.exr", "right.exr", "truth.left.exr",
          "analyze.svg", "renders/fg.left.exr", "renders/bg.right.exr", "shot-unclipped.json",
          "unclipped.left.exr", "renders-unclipped/bg.left.exr", "shot-nowindow.json",
          "nowindow.left.exr"})
        EXPECT_NE(std::find(files.begin(), files.end(), f), files.end()) << f;

    // Stats: every variant has an error against the truth, mix better than paper.
    std::ifstream sf(dir / "stats.json");
    const auto stats = nlohmann::json::parse(sf);
    ASSERT_EQ(stats["variants"].size(), 7u);
    std::map<std::string, double> err;
    for (const auto& v : stats["variants"])
        err[v["name"]] = v["error_vs_truth"]["left"]["mean_abs_rgba"].get<double>();
    EXPECT_GT(err["paper"], err["bezier"]);
    EXPECT_GT(err["bezier"], 0.0);

    // The "before" shot is the main one with the paper's taking (design.md 3.6), nothing else.
    {
        std::ifstream a(dir / "shot.json"), b(dir / "shot-before.json");
        auto main_blend = nlohmann::json::parse(a)["blends"][0];
        const auto before_blend = nlohmann::json::parse(b)["blends"][0];
        EXPECT_FALSE(main_blend.contains("resample"));  // the main shot keeps its text
        main_blend["resample"] = "nearest";
        main_blend["visibility"] = false;
        EXPECT_EQ(before_blend, main_blend);
    }
    check_holes_crop(dir, stats["holes_crop"]);
    check_unclipped_warning(stats);

    // README.txt states the stereo QC verdicts under tv that `multirig qc` gives: the main shot
    // within the limits (its floating window masks the side edges), the same shot without the
    // window outside them, by window violations at both side edges alone.
    const std::string readme = test::file_bytes(dir / "README.txt");
    const std::string main_verdict =
        "Stereo QC of shot.json (docs/qc.md, `multirig qc shot.json`) under tv: -1 % .. +2 % "
        "(excursions -2.5 % .. +4 %): WITHIN the limits;";
    EXPECT_NE(readme.find(main_verdict), std::string::npos) << readme;
    const std::string nowindow_verdict =
        "Stereo QC of shot-nowindow.json (docs/qc.md, `multirig qc shot-nowindow.json`) under tv: "
        "-1 % .. +2 % (excursions -2.5 % .. +4 %): OUTSIDE the limits;";
    EXPECT_NE(readme.find(nowindow_verdict), std::string::npos) << readme;
    EXPECT_NE(readme.find("window violations left (a floating window of "), std::string::npos)
        << readme;
    EXPECT_NE(readme.find("right (a floating window of "), std::string::npos) << readme;
    {
        std::ifstream a(dir / "shot.json"), b(dir / "shot-nowindow.json");
        auto main_shot = nlohmann::json::parse(a);
        auto nowindow = nlohmann::json::parse(b);
        EXPECT_EQ(main_shot["output"]["floating_window"], "auto");
        EXPECT_EQ(main_shot["rigs"], nowindow["rigs"]);
        EXPECT_EQ(main_shot["blends"], nowindow["blends"]);
        EXPECT_FALSE(nowindow["output"].contains("floating_window"));
    }
    r = run_cli("qc '" + (dir / "shot.json").string() + "' --threads 2 --json", 120);
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    r = run_cli("qc '" + (dir / "shot-nowindow.json").string() + "' --threads 2 --json", 120);
    EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
    {
        // Outside by its window alone: its budget is the main shot's (tv's), its side edges not.
        const auto j = nlohmann::json::parse(r.out);
        const auto& q = j.at("frames").at(0).at("qc");
        EXPECT_TRUE(q["budget_ok"].get<bool>()) << q;
        EXPECT_FALSE(q["window_ok"].get<bool>()) << q;
    }

    // The shot reruns from anywhere and gives the same pixels.
    fs::copy_file(dir / "left.exr", tmp / "left.orig.exr");
    fs::copy_file(dir / "right.exr", tmp / "right.orig.exr");
    fs::remove(dir / "left.exr");
    fs::remove(dir / "right.exr");
    r = run_cli("composite '" + (dir / "shot.json").string() + "' --threads 1", 120);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const char* eye : {"left", "right"}) {
        const Pixels a = read_rgba(tmp / (std::string(eye) + ".orig.exr"));
        const Pixels b = read_rgba(dir / (std::string(eye) + ".exr"));
        ASSERT_EQ(a.w, 128);
        ASSERT_EQ(a.h, 54);
        ASSERT_EQ(a.w, b.w);
        ASSERT_EQ(a.h, b.h);
        size_t diff = 0, lit = 0;
        for (size_t k = 0; k < a.px.size(); ++k) {
            diff += float(a.px[k].r) != float(b.px[k].r) || float(a.px[k].g) != float(b.px[k].g) ||
                    float(a.px[k].b) != float(b.px[k].b) || float(a.px[k].a) != float(b.px[k].a);
            lit += float(a.px[k].a) > 0;
        }
        EXPECT_EQ(diff, 0u) << eye;
        EXPECT_GT(lit, a.px.size() / 2) << eye;  // the image is not empty
    }

    // `multirig render --curved` on the demo's shot gives the demo's truth (same spp and seed).
    r = run_cli("render --curved '" + (dir / "shot.json").string() +
                    "' --scene castle --spp 2 -o '" + (tmp / "curved").string() + "'",
                120);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const char* eye : {"left", "right"}) {
        const Pixels a = read_rgba(dir / ("truth." + std::string(eye) + ".exr"));
        const Pixels b = read_rgba(tmp / "curved" / ("truth." + std::string(eye) + ".exr"));
        ASSERT_EQ(a.px.size(), b.px.size());
        size_t diff = 0;
        for (size_t k = 0; k < a.px.size(); ++k)
            diff += float(a.px[k].r) != float(b.px[k].r) || float(a.px[k].a) != float(b.px[k].a);
        EXPECT_EQ(diff, 0u) << eye;
    }
    r = run_cli("render --curved '" + (dir / "shot.json").string() +
                    "' --scene castle --size 10x10 -o '" + (tmp / "curved2").string() + "'",
                30);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("--curved"), std::string::npos) << r.err;

    // A rerun with nothing changed skips every stage (and says so).
    r = run_cli("demo -o '" + dir.string() + "' --size 128x54 --spp 2 --threads 2", 120);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.err.find("renders: unchanged, skipped"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("truth: unchanged, skipped"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("rendering"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("compositing"), std::string::npos) << r.err;
    EXPECT_EQ(test::file_bytes(dir / "README.txt"), readme);  // the verdict from the stamps
    // Another spp is another render: not skipped.
    r = run_cli("demo -o '" + dir.string() + "' --size 128x54 --spp 1 --threads 2", 120);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.err.find("rendering renders/fg.left.exr"), std::string::npos) << r.err;
}

// demo --frames: the castle move composited frame by frame, its previews, the QC depth chart with
// one point per frame, and each frame measured against its curved-ray truth (truth.txt, the
// figures the command prints). The error bound is the still demo's at this size: a keyed frame
// is composited as well as a still one.
TEST(Demo, FramesCompositesTheCastleMoveAndMeasuresEachFrame) {
    test::TempDir tmp;
    const fs::path dir = tmp / "d";
    auto r = run_cli("demo -o '" + dir.string() + "' --frames 1-3 --size 128x54 --spp 2 --threads 2",
                     120);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const fs::path move = dir / "move";
    for (int f = 1; f <= 3; ++f)
        for (const char* kind : {".sbs.png", ".anaglyph.png"})
            EXPECT_TRUE(fs::exists(move / "out" / ("move.000" + std::to_string(f) + kind))) << f;
    const std::string chart = test::file_bytes(move / "qc-depth.svg");
    EXPECT_EQ(test::count_of(chart, "class='qc-frame'"), 3u);
    EXPECT_NE(test::file_bytes(move / "frames.svg").find("class='blend-start'"), std::string::npos);
    std::istringstream truth(test::file_bytes(move / "truth.txt"));
    std::string header, line;
    std::getline(truth, header);
    int rows = 0;
    while (std::getline(truth, line)) {
        int frame;
        double dolly, start, end, left, right;
        ASSERT_EQ(std::sscanf(line.c_str(), "%d %lf [%lf, %lf) %lf %lf", &frame, &dolly, &start,
                              &end, &left, &right),
                  6)
            << line;
        EXPECT_EQ(frame, ++rows);
        EXPECT_LT(left, 0.01) << line;
        EXPECT_LT(right, 0.01) << line;
        EXPECT_NE(r.out.find(line), std::string::npos) << "printed as written";
    }
    EXPECT_EQ(rows, 3);
    EXPECT_NE(r.out.find("every frame within the tv limits"), std::string::npos) << r.out;
}

TEST(Demo, BadSizeIsAClearError) {
    TempDir tmp;
    auto r = run_cli("demo -o '" + (tmp / "d").string() + "' --size 12x", 30);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("--size"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace multirig
