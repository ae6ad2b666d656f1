// Flatten against independent oracles on real files (Weta's LowResLeftView passes):
// OpenEXR's own Imf::CompositeDeepScanLine and `oiiotool --flatten`.
//
// Tolerances:
// - library (float) vs CompositeDeepScanLine (float): both composite the same half inputs in
//   float; they differ only by summation order, by our early exit at A >= 1 - 1e-6 (theirs at
//   A >= 1), and by our merging of coincident samples. Asserted: |d| <= 1e-5.
// - files written as half (our CLI, oiiotool) vs either: each side is rounded once to half,
//   relative error <= 2^-11 ~ 4.9e-4 each. Asserted: |d| <= 1e-3 + 1e-3 * |v|.
// The measured maxima are printed (and recorded as test properties) for docs/benchmarks.md.
#include <ImfChannelList.h>
#include <ImfCompositeDeepScanLine.h>
#include <ImfDeepScanLineInputFile.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfInputPart.h>
#include <ImfMultiPartInputFile.h>
#include <ImfStringAttribute.h>
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "multirig/deep/deep_merge.h"
#include "multirig/deep/deep_sample_rules.h"
#include "multirig/io/exr_reader.h"
#include "multirig/io/exr_writer.h"
#include "multirig/deep/flatten.h"
#include "support/test_support.h"

namespace multirig {
namespace {

const char* kRGBA[] = {"R", "G", "B", "A"};

/// A flat RGBA image as float over its data window.
struct Flat {
    Bounds window;
    std::map<std::string, std::vector<float>> ch;
    float at(const std::string& c, int x, int y) const {
        if (!window.contains(x, y)) return 0.0f;
        return ch.at(c)[size_t(y - window.y0) * size_t(window.width()) + size_t(x - window.x0)];
    }
};

Bounds to_bounds(const Imath::Box2i& b) { return {b.min.x, b.min.y, b.max.x + 1, b.max.y + 1}; }

Flat composite_deep_scanline(const std::vector<std::string>& paths) {
    std::vector<std::unique_ptr<Imf::DeepScanLineInputFile>> files;
    Imf::CompositeDeepScanLine comp;
    for (const auto& p : paths) {
        files.push_back(std::make_unique<Imf::DeepScanLineInputFile>(p.c_str()));
        comp.addSource(files.back().get());
    }
    Flat f;
    f.window = to_bounds(comp.dataWindow());
    const Imath::Box2i dw = comp.dataWindow();
    const size_t w = size_t(f.window.width());
    Imf::FrameBuffer fb;
    for (const char* c : kRGBA) {
        auto& v = f.ch[c];
        v.assign(f.window.area(), 0.0f);
        char* base = reinterpret_cast<char*>(v.data()) -
                     (ptrdiff_t(dw.min.x) + ptrdiff_t(dw.min.y) * ptrdiff_t(w)) * ptrdiff_t(sizeof(float));
        fb.insert(c, Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * w));
    }
    comp.setFrameBuffer(fb);
    comp.readPixels(dw.min.y, dw.max.y);
    return f;
}

Flat read_flat(const std::string& path) {
    Imf::InputFile in(path.c_str());
    Flat f;
    const Imath::Box2i dw = in.header().dataWindow();
    f.window = to_bounds(dw);
    const size_t w = size_t(f.window.width());
    Imf::FrameBuffer fb;
    for (const char* c : kRGBA) {
        auto& v = f.ch[c];
        v.assign(f.window.area(), 0.0f);
        char* base = reinterpret_cast<char*>(v.data()) -
                     (ptrdiff_t(dw.min.x) + ptrdiff_t(dw.min.y) * ptrdiff_t(w)) * ptrdiff_t(sizeof(float));
        fb.insert(c, Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * w));
    }
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    return f;
}

Flat from_library(const FlatImage& img) {
    Flat f;
    f.window = img.data_window;
    for (const char* c : kRGBA) f.ch[c] = img.channels[size_t(img.find(c))].values;
    return f;
}

struct Diff {
    std::map<std::string, double> max_abs;
    uint64_t over_tolerance = 0;
};

/// Pixels to leave out of a comparison (absolute coordinates).
struct Mask {
    Bounds window;
    std::vector<char> skip;
    bool operator()(int x, int y) const {
        return window.contains(x, y) &&
               skip[size_t(y - window.y0) * size_t(window.width()) + size_t(x - window.x0)];
    }
};

/// Compares over the union of both windows (outside a window: 0). tol(v) = abs + rel * |v|.
Diff compare(const Flat& a, const Flat& b, double abs_tol, double rel_tol,
             const Mask* mask = nullptr, const char* const* channels = kRGBA, int nch = 4) {
    Diff d;
    Bounds u = a.window.unite(b.window);
    for (int ci = 0; ci < nch; ++ci) {
        const char* c = channels[ci];
        double m = 0;
        for (int y = u.y0; y < u.y1; ++y)
            for (int x = u.x0; x < u.x1; ++x) {
                if (mask && (*mask)(x, y)) continue;
                double va = a.at(c, x, y), vb = b.at(c, x, y);
                double e = std::abs(va - vb);
                m = std::max(m, e);
                if (!(e <= abs_tol + rel_tol * std::abs(vb))) ++d.over_tolerance;
            }
        d.max_abs[c] = m;
    }
    return d;
}

void report(const std::string& what, const Diff& d) {
    std::ostringstream s;
    s << "max |diff| " << what << ":";
    for (const auto& [c, m] : d.max_abs) s << " " << c << "=" << m;
    std::cout << s.str() << "\n";
    ::testing::Test::RecordProperty(what, s.str());
}

std::string data(const std::string& name) {
    return (test::data_dir() / "openexr-images/LowResLeftView" / name).string();
}

std::string quoted(const std::vector<std::string>& paths) {
    std::string s;
    for (const auto& p : paths) s += " '" + p + "'";
    return s;
}

class FlattenOracle : public ::testing::TestWithParam<std::vector<std::string>> {};

TEST_P(FlattenOracle, MatchesCompositeDeepScanLineAndOiiotool) {
    std::vector<std::string> paths;
    std::string label;
    for (const auto& n : GetParam()) {
        paths.push_back(data(n));
        label += (label.empty() ? "" : "+") + n;
    }
    // OpenEXR 3.1's CompositeDeepScanLine cannot read sources whose data windows differ ("Tried
    // to read scan line sample counts outside the image file's data window"), so for several
    // passes each is rewritten (samples unchanged, half stays half) over the union window.
    test::TempDir tmp;
    std::vector<std::string> oracle_inputs = paths;
    if (paths.size() > 1) {
        Bounds u;
        for (const auto& p : paths) u = u.unite(DeepExrReader(p).data_window());
        for (size_t k = 0; k < paths.size(); ++k) {
            DeepExrReader in(paths[k]);
            oracle_inputs[k] = (tmp / ("padded" + std::to_string(k) + ".exr")).string();
            write_deep_exr(oracle_inputs[k], in.read(u), in.display_window());
        }
    }
    const Flat oracle = composite_deep_scanline(oracle_inputs);

    // Library: read, merge as passes, flatten.
    std::vector<DeepRows> rows;
    for (const auto& p : paths) rows.push_back(read_deep_exr(p));
    std::vector<const DeepRows*> ptrs;
    for (const auto& r : rows) ptrs.push_back(&r);
    DeepRows merged = merge_passes(ptrs);
    FlattenStats stats;
    FlatImage ours = flatten(merged, merged.region, &stats);
    EXPECT_EQ(ours.data_window, oracle.window);
    // Pixels with coincident samples (two points at the same Z): the OpenEXR document merges
    // them when making the pixel tidy (flatten = tidy + over); CompositeDeepScanLine composites
    // them one over the other. Colour differs there by design; alpha agrees (both give
    // 1 - (1-a1)(1-a2)). Found independently: sort the concatenation, look for equal Z.
    DeepRows cat = concatenate_passes(ptrs);
    sort_samples(cat);
    Mask coincident{cat.region, std::vector<char>(cat.region.area(), 0)};
    uint64_t n_coincident = 0;
    const auto& z = cat.channels[size_t(cat.z_channel())].values;
    for (size_t p = 0; p < cat.region.area(); ++p)
        for (uint64_t s = cat.offsets[p] + 1; s < cat.offsets[p + 1]; ++s)
            if (z[s] == z[s - 1]) coincident.skip[p] = 1;
    for (char c : coincident.skip) n_coincident += uint64_t(c);
    std::cout << label << ": " << n_coincident << " pixels with coincident samples\n";
    Diff d = compare(from_library(ours), oracle, 1e-5, 0.0, &coincident);
    report(label + " library vs CompositeDeepScanLine (pixels without coincident samples)", d);
    EXPECT_EQ(d.over_tolerance, 0u);
    const char* alpha_only[] = {"A"};
    d = compare(from_library(ours), oracle, 1e-5, 0.0, nullptr, alpha_only, 1);
    report(label + " library vs CompositeDeepScanLine, A over all pixels", d);
    EXPECT_EQ(d.over_tolerance, 0u);
    std::cout << label << ": " << stats.pixels << " pixels, " << stats.samples_read
              << " samples composited, " << stats.early_exits << " early exits\n";
    EXPECT_GT(stats.samples_read, 10000u);  // the files are not empty: the test can fail

    // CLI: the same through `multirig flatten` (half output).
    const std::string out = (tmp / "ours.exr").string();
    auto r = test::run_cli("flatten" + quoted(paths) + " -o '" + out + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const auto& name : test::list_dir(tmp.path()))  // no temporary left behind
        EXPECT_TRUE(name == "ours.exr" || name.rfind("padded", 0) == 0) << name;
    const Flat cli = read_flat(out);
    d = compare(cli, oracle, 1e-3, 1e-3, &coincident);
    report(label + " multirig flatten (half) vs CompositeDeepScanLine", d);
    EXPECT_EQ(d.over_tolerance, 0u);
    {
        Imf::InputFile in(out.c_str());
        auto* v = in.header().findTypedAttribute<Imf::StringAttribute>("multirig:version");
        ASSERT_NE(v, nullptr);
        EXPECT_EQ(v->value(), MULTIRIG_VERSION);
        EXPECT_EQ(in.header().channels().findChannel("R")->type, Imf::HALF);  // input's type
        EXPECT_EQ(in.header().channels().findChannel("Z")->type, Imf::FLOAT);
    }

    if (!test::have_program("oiiotool")) {
        std::cout << "oiiotool not found: oiiotool comparison skipped\n";
        return;
    }
    // oiiotool: --deepmerge merges the top two images of its stack.
    std::string cmd = "oiiotool '" + paths[0] + "'";
    for (size_t k = 1; k < paths.size(); ++k) cmd += " '" + paths[k] + "' --deepmerge";
    const std::string oiio_out = (tmp / "oiio.exr").string();
    cmd += " --flatten -d half -o '" + oiio_out + "'";
    auto o = test::run_shell(cmd);
    ASSERT_EQ(o.exit_code, 0) << cmd << "\n" << o.err;
    const Flat oiio = read_flat(oiio_out);
    d = compare(cli, oiio, 1e-3, 1e-3, &coincident);
    report(label + " multirig flatten vs oiiotool --flatten", d);
    EXPECT_EQ(d.over_tolerance, 0u);
}

INSTANTIATE_TEST_SUITE_P(
    Weta, FlattenOracle,
    ::testing::Values(std::vector<std::string>{"Balls.exr"}, std::vector<std::string>{"Leaves.exr"},
                      std::vector<std::string>{"Trunks.exr"},
                      std::vector<std::string>{"Balls.exr", "Leaves.exr", "Trunks.exr"}),
    [](const auto& info) {
        std::string n;
        for (const auto& s : info.param) n += s.substr(0, s.size() - 4);
        return n;
    });

TEST(FlattenOracle, ThreePassesAgainstShippedComposite) {
    // composited.exr includes a fourth pass (Ground) that is not shipped, so no equality is
    // asserted: the figure only shows how much the missing pass contributes.
    std::vector<DeepRows> rows;
    for (const char* n : {"Balls.exr", "Leaves.exr", "Trunks.exr"}) rows.push_back(read_deep_exr(data(n)));
    std::vector<const DeepRows*> ptrs;
    for (const auto& r : rows) ptrs.push_back(&r);
    DeepRows merged = merge_passes(ptrs);
    Flat ours = from_library(flatten(merged, merged.region));
    Flat shipped = read_flat(data("composited.exr"));
    Diff d = compare(ours, shipped, 0, 0);
    report("Balls+Leaves+Trunks vs composited.exr (4 passes, not asserted)", d);
    double sum = 0;
    for (int y = shipped.window.y0; y < shipped.window.y1; ++y)
        for (int x = shipped.window.x0; x < shipped.window.x1; ++x)
            sum += std::abs(ours.at("A", x, y) - shipped.at("A", x, y));
    std::cout << "mean |A diff| vs composited.exr: " << sum / double(shipped.window.area()) << "\n";
}

TEST(FlattenCli, BadInputsFailCleanly) {
    test::TempDir tmp;
    const std::string out = (tmp / "x.exr").string();
    for (const auto& bad : test::list_dir(test::data_dir() / "damaged")) {
        auto r = test::run_cli("flatten '" + (test::data_dir() / "damaged" / bad).string() +
                               "' -o '" + out + "'");
        EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.err;
        EXPECT_EQ(r.err.rfind("multirig: ", 0), 0u) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
    auto r = test::run_cli("flatten '" + data("Balls.exr") + "' -o '" + (tmp / "x.tif").string() + "'");
    EXPECT_EQ(r.exit_code, 2);
    // The Weta passes are single-part with view "left": right is not there, all needs both.
    r = test::run_cli("flatten '" + data("Balls.exr") + "' --view right -o '" + out + "'");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("right"), std::string::npos) << r.err;
    r = test::run_cli("flatten '" + data("Balls.exr") + "' --view all -o '" + out + "'");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    r = test::run_cli("flatten '" + data("composited.exr") + "' -o '" + out + "'");
    EXPECT_EQ(r.exit_code, 2) << r.err;  // flat, not deep
    EXPECT_NE(r.err.find("composited.exr"), std::string::npos) << r.err;
    EXPECT_TRUE(test::list_dir(tmp.path()).empty());
}

TEST(FlattenCli, MultiViewInputGivesMultiViewOutput) {
    // A two-view deep file (left = Balls, right = Leaves, written as parts with `view`):
    // flattening it to .exr gives parts left and right equal to flattening each file alone.
    test::TempDir tmp;
    const DeepRows balls = read_deep_exr(data("Balls.exr")), leaves = read_deep_exr(data("Leaves.exr"));
    const std::string mv = (tmp / "mv.exr").string();
    write_deep_exr_views(mv, balls, leaves, Bounds{0, 0, 1024, 576});
    const std::string out = (tmp / "flat.exr").string();
    auto r = test::run_cli("flatten '" + mv + "' -o '" + out + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    Imf::MultiPartInputFile in(out.c_str());
    ASSERT_EQ(in.parts(), 2);
    std::map<std::string, Flat> views;
    for (int part = 0; part < 2; ++part) {
        const Imf::Header& h = in.header(part);
        ASSERT_TRUE(h.hasView());
        Imf::InputPart ip(in, part);
        Flat f;
        const Imath::Box2i dw = h.dataWindow();
        f.window = to_bounds(dw);
        const size_t w = size_t(f.window.width());
        Imf::FrameBuffer fb;
        for (const char* c : kRGBA) {
            auto& v = f.ch[c];
            v.assign(f.window.area(), 0.0f);
            char* base = reinterpret_cast<char*>(v.data()) -
                         (ptrdiff_t(dw.min.x) + ptrdiff_t(dw.min.y) * ptrdiff_t(w)) * ptrdiff_t(sizeof(float));
            fb.insert(c, Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * w));
        }
        ip.setFrameBuffer(fb);
        ip.readPixels(dw.min.y, dw.max.y);
        views[h.view()] = std::move(f);
    }
    ASSERT_EQ(views.count("left"), 1u);
    ASSERT_EQ(views.count("right"), 1u);
    for (auto [view, file] : {std::pair{"left", "Balls.exr"}, std::pair{"right", "Leaves.exr"}}) {
        auto one = test::run_cli("flatten '" + data(file) + "' -o '" + (tmp / "one.exr").string() + "'");
        ASSERT_EQ(one.exit_code, 0) << one.err;
        Diff d = compare(views[view], read_flat((tmp / "one.exr").string()), 0, 0);
        EXPECT_EQ(d.over_tolerance, 0u) << view;  // the same half values
    }
    // --view right of the same input: one view, a plain flat file equal to Leaves alone.
    r = test::run_cli("flatten '" + mv + "' --view right -o '" + (tmp / "r.exr").string() + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(compare(read_flat((tmp / "r.exr").string()), views["right"], 0, 0).over_tolerance, 0u);
}

TEST(FlattenCli, PngPreviewAndSmallBlocksAgree) {
    test::TempDir tmp;
    // Row blocks of 7 rows must give exactly the same pixels as blocks of 64.
    auto a = test::run_cli("flatten '" + data("Leaves.exr") + "' -o '" + (tmp / "a.exr").string() +
                           "' --block-rows 7 --threads 2");
    auto b = test::run_cli("flatten '" + data("Leaves.exr") + "' -o '" + (tmp / "b.exr").string() +
                           "' --threads 1");
    ASSERT_EQ(a.exit_code, 0) << a.err;
    ASSERT_EQ(b.exit_code, 0) << b.err;
    Flat fa = read_flat((tmp / "a.exr").string()), fb = read_flat((tmp / "b.exr").string());
    EXPECT_EQ(fa.window, fb.window);
    for (const char* c : kRGBA) EXPECT_EQ(fa.ch[c], fb.ch[c]) << c;
    auto p = test::run_cli("flatten '" + data("Leaves.exr") + "' -o '" + (tmp / "p.png").string() + "'");
    ASSERT_EQ(p.exit_code, 0) << p.err;
    EXPECT_GT(std::filesystem::file_size(tmp / "p.png"), 1000u);
}

}  // namespace
}  // namespace multirig
