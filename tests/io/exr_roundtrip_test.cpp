// Writers and reader round trips, each side checked against OpenEXR's (or libpng's) own API.
#include <gtest/gtest.h>
#include <png.h>

#include <fstream>

#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <cmath>

#include "exr_test_files.h"
#include "multirig/base/error.h"
#include "multirig/deep/deep_merge.h"
#include "multirig/io/exr_reader.h"
#include "multirig/io/exr_writer.h"
#include "multirig/io/output_file.h"
#include "multirig/io/png_writer.h"
#include "support/test_support.h"

namespace multirig {
namespace {

using test::OracleImage;
using test::OraclePart;

DeepRows to_rows(const OracleImage& img) {
    std::vector<ChannelSpec> specs;
    for (const auto& [name, t] : img.channels)
        specs.push_back({name, t == Imf::UINT ? SampleType::Uint : t == Imf::HALF ? SampleType::Half : SampleType::Float});
    DeepRowsBuilder b(to_bounds(img.data), specs);
    const auto first = img.first();
    for (size_t p = 0; p < img.counts.size(); ++p) {
        for (uint64_t s = first[p]; s < first[p + 1]; ++s) {
            size_t k = b.add_sample();
            for (size_t c = 0; c < specs.size(); ++c)
                if (specs[c].type == SampleType::Uint) b.set_id(int(c), k, uint32_t(img.values[c][s]));
                else b.set(int(c), k, img.values[c][s]);
        }
        b.end_pixel();
    }
    return std::move(b).finish();
}

const std::vector<std::pair<std::string, Imf::PixelType>> kMixed = {
    {"A", Imf::HALF}, {"B", Imf::HALF}, {"G", Imf::HALF}, {"R", Imf::HALF},
    {"Z", Imf::FLOAT}, {"ZBack", Imf::FLOAT}, {"id", Imf::UINT}, {"spec.R", Imf::FLOAT}};

Imath::Box2i box(int x0, int y0, int x1, int y1) { return Imath::Box2i({x0, y0}, {x1, y1}); }

// Data window smaller and offset, larger than (extending outside) and equal to the display window.
const Imath::Box2i kDisplay = box(0, 0, 39, 29);
const Imath::Box2i kWindows[] = {box(5, 7, 30, 20), box(-6, -3, 45, 33), box(0, 0, 39, 29)};

TEST(ExrRoundTrip, DeepScanlineWriterMatchesOpenEXRReader) {
    test::TempDir dir;
    unsigned seed = 1;
    for (const auto& dw : kWindows) {
        OracleImage img = test::random_oracle(kDisplay, dw, kMixed, 3, seed++);
        DeepRows rows = to_rows(img);
        const std::string path = (dir / "deep.exr").string();
        ExrAttributes attr;
        attr.strings["multirig:version"] = "test";
        attr.numbers["multirig:interaxial"] = 0.25;
        write_deep_exr(path, rows, to_bounds(kDisplay), attr, /*tidy=*/true);
        // OpenEXR's own reader sees the same samples, windows and types.
        OracleImage back = test::read_oracle(path);
        EXPECT_EQ(back.display, kDisplay);
        EXPECT_EQ(back.data, dw);
        EXPECT_EQ(back.channels, img.channels);
        EXPECT_EQ(back.counts, img.counts);
        EXPECT_EQ(back.values, img.values);
        Imf::MultiPartInputFile f(path.c_str());
        const Imf::Header& h = f.header(0);
        EXPECT_EQ(h.compression(), Imf::ZIPS_COMPRESSION);
        EXPECT_EQ(h.type(), Imf::DEEPSCANLINE);
        ASSERT_NE(h.findTypedAttribute<Imf::StringAttribute>("multirig:version"), nullptr);
        EXPECT_EQ(h.findTypedAttribute<Imf::StringAttribute>("multirig:version")->value(), "test");
        ASSERT_NE(h.findTypedAttribute<Imf::DoubleAttribute>("multirig:interaxial"), nullptr);
        EXPECT_EQ(h.findTypedAttribute<Imf::DoubleAttribute>("multirig:interaxial")->value(), 0.25);
        EXPECT_EQ(Imf::deepImageState(h), Imf::DIS_TIDY);
        // And ours reads back identical, over a region wider than the data window.
        DeepExrReader r(path);
        EXPECT_TRUE(r.declared_sorted());
        DeepRows again = r.read({-10, -10, 50, 40});
        test::expect_rows_match_oracle(again, img);
        EXPECT_EQ(r.channels(), rows.specs());
    }
    EXPECT_EQ(test::list_dir(dir.path()), std::vector<std::string>{"deep.exr"});  // no temp files
}

TEST(ExrRoundTrip, DeepWriterStreamsRowBlocks) {
    test::TempDir dir;
    OracleImage img = test::random_oracle(kDisplay, kWindows[0], kMixed, 3, 11);
    DeepRows rows = to_rows(img);
    const std::string path = (dir / "blocks.exr").string();
    {
        DeepExrWriter w(path, to_bounds(kDisplay), rows.region, rows.specs());
        // Blocks of 5 rows, cut out of the whole image by reading our own file would be circular:
        // build them from the oracle instead.
        const Bounds dw = rows.region;
        for (int y = dw.y0; y < dw.y1; y += 5) {
            OracleImage part = img;
            int y1 = std::min(dw.y1, y + 5);
            part.data = box(dw.x0, y, dw.x1 - 1, y1 - 1);
            const auto first = img.first();
            size_t p0 = size_t(y - dw.y0) * size_t(dw.width()), p1 = size_t(y1 - dw.y0) * size_t(dw.width());
            part.counts.assign(img.counts.begin() + long(p0), img.counts.begin() + long(p1));
            for (size_t c = 0; c < img.values.size(); ++c)
                part.values[c].assign(img.values[c].begin() + long(first[p0]), img.values[c].begin() + long(first[p1]));
            w.write_rows(to_rows(part));
        }
        EXPECT_EQ(test::list_dir(dir.path()).size(), 1u);
        EXPECT_NE(test::list_dir(dir.path())[0], "blocks.exr");  // still the temporary name
        w.finish();
    }
    OracleImage back = test::read_oracle(path);
    EXPECT_EQ(back.counts, img.counts);
    EXPECT_EQ(back.values, img.values);
}

TEST(ExrRoundTrip, WriterWithoutFinishLeavesNothing) {
    test::TempDir dir;
    OracleImage img = test::random_oracle(kDisplay, kWindows[0], kMixed, 2, 3);
    DeepRows rows = to_rows(img);
    {
        DeepExrWriter w((dir / "never.exr").string(), to_bounds(kDisplay), rows.region, rows.specs());
        w.write_rows(rows);
    }
    {
        FlatExrWriter w((dir / "never_flat.exr").string(), to_bounds(kDisplay), rows.region, {{"R", SampleType::Half}});
    }
    EXPECT_TRUE(test::list_dir(dir.path()).empty());
    // A missing folder is made (every command alike); one that cannot be (under a file) is an
    // Error naming it, before anything is written.
    {
        OutputFile f(dir / "made" / "x.exr");
        EXPECT_TRUE(std::filesystem::is_directory(dir / "made"));
    }
    std::ofstream(dir / "a_file") << "x";
    EXPECT_THROW(DeepExrWriter((dir / "a_file" / "x.exr").string(), to_bounds(kDisplay),
                               rows.region, rows.specs()),
                 Error);
    try {
        OutputFile f(dir / "a_file" / "x.exr");
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(e.where().find("a_file"), std::string::npos) << e.what();
    }
    EXPECT_EQ(test::list_dir(dir.path()), (std::vector<std::string>{"a_file", "made"}));
    EXPECT_TRUE(test::list_dir(dir / "made").empty());
}

TEST(ExrRoundTrip, DeepTiledWrittenByOpenEXRReads) {
    test::TempDir dir;
    unsigned seed = 20;
    for (const auto& dw : kWindows) {
        OraclePart part;
        part.image = test::random_oracle(kDisplay, dw, kMixed, 3, seed++);
        part.tiled = true;
        part.tile_size = 8;  // windows are not multiples of 8: partial tiles at the edges
        const std::string path = (dir / "tiled.exr").string();
        test::write_oracle(path, part);  // Imf::DeepTiledOutputFile
        DeepExrReader r(path);
        EXPECT_TRUE(r.is_tiled());
        test::expect_rows_match_oracle(r.read_all(), part.image);
        // Regions that start and end inside tiles, and stick out of the data window.
        for (Bounds region : {Bounds{3, 9, 17, 14}, Bounds{-8, -8, 11, 5}, Bounds{20, 18, 60, 40}}) {
            DeepRows rows = r.read(region);
            test::expect_rows_match_oracle(rows, part.image);
            EXPECT_EQ(rows.total_samples(), r.sample_count(region));
        }
    }
}

// Every compression OpenEXR allows for deep data (none, RLE, ZIPS), scanline and tiled (edge tiles
// included: uncompressed ones carry a full-size count table), read back exactly as OpenEXR's own
// writer wrote them, whole and by blocks of rows that cut the tiles.
TEST(ExrRoundTrip, EveryDeepCompressionReads) {
    test::TempDir dir;
    unsigned seed = 60;
    for (Imf::Compression c : {Imf::NO_COMPRESSION, Imf::RLE_COMPRESSION, Imf::ZIPS_COMPRESSION})
        for (bool tiled : {false, true}) {
            SCOPED_TRACE(std::to_string(int(c)) + (tiled ? " tiled" : " scanline"));
            OraclePart part;
            part.compression = c;
            part.tiled = tiled;
            part.image = test::random_oracle(kDisplay, kWindows[1], kMixed, 4, seed++);
            const std::string path = (dir / "c.exr").string();
            test::write_oracle(path, part);
            DeepExrReader r(path);
            test::expect_rows_match_oracle(r.read_all(), part.image);
            for (int y0 = -3; y0 < 34; y0 += 7) {
                const Bounds rows{-6, y0, 46, y0 + 7};
                test::expect_rows_match_oracle(r.read(rows), part.image);
            }
        }
}

// A part chosen by name is read alone. Without a name every deep part of the view is a pass, so a
// deep part without Z makes the default reader fail, naming that part.
TEST(ExrRoundTrip, MultiPartChoosesDeepPartByName) {
    test::TempDir dir;
    const std::string path = (dir / "parts.exr").string();
    std::vector<OraclePart> parts(3);
    parts[0].name = "beauty";
    parts[0].image = test::random_oracle(kDisplay, kWindows[0], kMixed, 2, 31);
    parts[1].name = "fx";
    parts[1].tiled = true;
    parts[1].image = test::random_oracle(kDisplay, kWindows[1], kMixed, 2, 32);
    parts[2].name = "noz";
    parts[2].image = test::random_oracle(kDisplay, kWindows[2], {{"R", Imf::HALF}}, 2, 33);
    test::write_oracle_parts(path, parts);
    try {
        DeepExrReader all(path);
        ADD_FAILURE() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(e.problem().find("no Z channel of part 'noz'"), std::string::npos) << e.what();
    }
    ReadOptions beauty;
    beauty.part = "beauty";
    test::expect_rows_match_oracle(DeepExrReader(path, beauty).read_all(), parts[0].image);
    ReadOptions fx;
    fx.part = "fx";
    DeepExrReader named(path, fx);
    test::expect_rows_match_oracle(named.read_all(), parts[1].image);
    EXPECT_EQ(named.part_indices(), std::vector<int>{1});
    ReadOptions noz;
    noz.part = "noz";
    EXPECT_THROW(DeepExrReader(path, noz), Error);  // no Z, no A
    noz.require_z_alpha = false;
    test::expect_rows_match_oracle(DeepExrReader(path, noz).read_all(), parts[2].image);
}

// Deep parts of one view (a scanline `beauty`, a tiled `volumes` with fewer channels, different
// data windows) are passes: the reader returns exactly merge_passes of the parts' samples, over
// any region, and counts the parts' samples together.
TEST(ExrRoundTrip, MultiPartPassesAreMerged) {
    test::TempDir dir;
    const std::string path = (dir / "passes.exr").string();
    std::vector<OraclePart> parts(2);
    parts[0].name = "beauty";
    parts[0].image = test::random_oracle(kDisplay, kWindows[0], kMixed, 3, 51);
    parts[1].name = "volumes";
    parts[1].tiled = true;
    parts[1].tile_size = 8;
    parts[1].image = test::random_oracle(kDisplay, kWindows[1],
                                         {{"A", Imf::HALF}, {"R", Imf::HALF}, {"Z", Imf::FLOAT}, {"ZBack", Imf::FLOAT}},
                                         3, 52);
    test::write_oracle_parts(path, parts);
    const DeepRows beauty = to_rows(parts[0].image), volumes = to_rows(parts[1].image);
    const DeepRows* both[] = {&beauty, &volumes};
    const DeepRows expected = merge_passes(both, 1);

    DeepExrReader r(path);
    EXPECT_EQ(r.part_indices(), (std::vector<int>{0, 1}));
    EXPECT_EQ(r.data_window(), to_bounds(kWindows[1]));  // the union
    EXPECT_EQ(r.channels(), expected.specs());
    ReadReport rep;
    test::expect_same_rows(r.read_all(&rep), expected);
    const uint64_t stored = beauty.total_samples() + volumes.total_samples();
    EXPECT_EQ(rep.samples_read, stored);
    EXPECT_EQ(r.sample_count(r.data_window()), stored);
    // A region cutting both parts' tiles and rows: the same pixels as the whole read.
    const Bounds region{3, 4, 33, 19};
    const DeepRows part = r.read(region);
    for (int y = region.y0; y < region.y1; ++y)
        for (int x = region.x0; x < region.x1; ++x) {
            ASSERT_EQ(part.sample_count(x, y), expected.sample_count(x, y)) << x << "," << y;
            for (size_t c = 0; c < part.channels.size(); ++c)
                for (uint32_t k = 0; k < part.sample_count(x, y); ++k)
                    ASSERT_EQ(part.channels[c].as_float(part.first_sample(x, y) + k),
                              expected.channels[c].as_float(expected.first_sample(x, y) + k));
        }
}

TEST(ExrRoundTrip, MultiViewPartsBothDirections) {
    test::TempDir dir;
    OracleImage left = test::random_oracle(kDisplay, kWindows[0], kMixed, 3, 41);
    OracleImage right = test::random_oracle(kDisplay, kWindows[1], kMixed, 3, 42);
    // Ours -> OpenEXR's.
    const std::string ours = (dir / "views.exr").string();
    write_deep_exr_views(ours, to_rows(left), to_rows(right), to_bounds(kDisplay), {}, false);
    Imf::MultiPartInputFile f(ours.c_str());
    ASSERT_EQ(f.parts(), 2);
    EXPECT_EQ(f.header(0).view(), "left");
    EXPECT_EQ(f.header(1).view(), "right");
    EXPECT_EQ(f.header(0).name(), "left");
    OracleImage l = test::read_oracle(ours, 0), r = test::read_oracle(ours, 1);
    EXPECT_EQ(l.values, left.values);
    EXPECT_EQ(r.values, right.values);
    EXPECT_EQ(r.data, right.data);
    // Ours -> ours, by view.
    for (const char* v : {"left", "right"}) {
        ReadOptions o;
        o.view = v;
        DeepExrReader reader(ours, o);
        EXPECT_EQ(reader.views(), (std::vector<std::string>{"left", "right"}));
        test::expect_rows_match_oracle(reader.read({-10, -10, 50, 40}), v[0] == 'l' ? left : right);
    }
    // OpenEXR's (right part first, tiled) -> ours.
    const std::string theirs = (dir / "theirs.exr").string();
    std::vector<OraclePart> parts(2);
    parts[0] = {right, "rgba.right", "right", true, 16, {}, Imf::ZIPS_COMPRESSION};
    parts[1] = {left, "rgba.left", "left", false, 16, {}, Imf::ZIPS_COMPRESSION};
    test::write_oracle_parts(theirs, parts);
    ReadOptions o;
    o.view = "left";
    test::expect_rows_match_oracle(DeepExrReader(theirs, o).read_all(), left);
    o.view = "right";
    test::expect_rows_match_oracle(DeepExrReader(theirs, o).read_all(), right);
    o.view = "centre";
    EXPECT_THROW(DeepExrReader(theirs, o), Error);
}

TEST(ExrRoundTrip, SinglePartMultiViewAttribute) {
    // ImfMultiView.h convention: the default (first) view's channels unprefixed, others prefixed.
    test::TempDir dir;
    const std::string path = (dir / "multiview.exr").string();
    const std::vector<std::pair<std::string, Imf::PixelType>> both = {
        {"A", Imf::HALF}, {"R", Imf::HALF}, {"Z", Imf::FLOAT},
        {"right.A", Imf::HALF}, {"right.R", Imf::HALF}, {"right.Z", Imf::FLOAT}};
    OraclePart part;
    part.image = test::random_oracle(kDisplay, kWindows[0], both, 3, 51);
    part.multi_view = {"left", "right"};
    test::write_oracle(path, part);  // Imf::DeepScanLineOutputFile with the multiView attribute
    DeepExrReader def(path);
    EXPECT_EQ(def.view(), "left");
    EXPECT_EQ(def.views(), (std::vector<std::string>{"left", "right"}));
    const std::vector<ChannelSpec> plain = {{"A", SampleType::Half}, {"R", SampleType::Half}, {"Z", SampleType::Float}};
    EXPECT_EQ(def.channels(), plain);
    test::expect_rows_match_oracle(def.read_all(), part.image);
    ReadOptions o;
    o.view = "right";
    DeepExrReader right(path, o);
    EXPECT_EQ(right.channels(), plain);  // renamed: right.R -> R
    test::expect_rows_match_oracle(right.read_all(), part.image, [](const std::string& s) { return "right." + s; });
    o.view = "centre";
    EXPECT_THROW(DeepExrReader(path, o), Error);
}

TEST(ExrRoundTrip, MultiViewChannelNamedTwiceIsRefused) {
    // "Z" is the default view's Z and so is "left.Z": the reader cannot tell which the file means.
    test::TempDir dir;
    const std::string path = (dir / "twice.exr").string();
    OraclePart part;
    part.image = test::random_oracle(kDisplay, kWindows[0],
                                     {{"A", Imf::HALF}, {"Z", Imf::FLOAT}, {"left.Z", Imf::FLOAT},
                                      {"right.A", Imf::HALF}, {"right.Z", Imf::FLOAT}},
                                     3, 52);
    part.multi_view = {"left", "right"};
    test::write_oracle(path, part);
    try {
        DeepExrReader reader(path);
        FAIL() << "read both Z and left.Z as view left's Z";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("channels Z and left.Z are both channel Z of view 'left'"),
                  std::string::npos)
            << e.what();
    }
    ReadOptions o;
    o.view = "right";  // the other view's channels are not ambiguous
    EXPECT_EQ(DeepExrReader(path, o).channels(),
              (std::vector<ChannelSpec>{{"A", SampleType::Half}, {"Z", SampleType::Float}}));
}

FlatImage random_flat(Bounds display, Bounds data, unsigned seed) {
    FlatImage img = make_flat_image(display, data, {{"A", SampleType::Half}, {"B", SampleType::Half},
                                                    {"G", SampleType::Half}, {"R", SampleType::Half},
                                                    {"Z", SampleType::Float}});
    std::mt19937 rng(seed);
    for (auto& c : img.channels)
        for (auto& v : c.values) v = float(rng() % 10000) / 7919.0f;  // not exact in half
    return img;
}

// Reads one flat part with Imf::InputPart into float arrays over its data window.
std::map<std::string, std::vector<float>> read_flat_openexr(const std::string& path, int part, Imath::Box2i* dw_out) {
    Imf::MultiPartInputFile f(path.c_str());
    Imf::InputPart in(f, part);
    const Imath::Box2i dw = in.header().dataWindow();
    *dw_out = dw;
    const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    std::map<std::string, std::vector<float>> out;
    Imf::FrameBuffer fb;
    for (auto it = in.header().channels().begin(); it != in.header().channels().end(); ++it) {
        auto& v = out[it.name()];
        v.resize(size_t(w) * size_t(h));
        fb.insert(it.name(), Imf::Slice::Make(Imf::FLOAT, v.data(), dw));
    }
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    return out;
}

TEST(ExrRoundTrip, FlatExrReadByOpenEXR) {
    test::TempDir dir;
    const std::string path = (dir / "flat.exr").string();
    const Bounds display{0, 0, 40, 30}, data{-3, 4, 43, 25};
    FlatImage img = random_flat(display, data, 61);
    Imf::Header pass(to_box(display), to_box(data));
    pass.insert("owner", Imf::StringAttribute("Weta"));
    pass.insert("comments", Imf::StringAttribute("passed on"));
    ExrAttributes attr;
    attr.pass_on = &pass;
    attr.strings["multirig:version"] = "0.1.0";
    write_flat_exr(path, img, attr);
    Imath::Box2i dw;
    auto back = read_flat_openexr(path, 0, &dw);
    EXPECT_EQ(to_bounds(dw), data);
    for (const auto& c : img.channels) {
        ASSERT_TRUE(back.count(c.spec.name)) << c.spec.name;
        for (size_t i = 0; i < c.values.size(); ++i) {
            // Half channels hold the nearest half (exact comparison with Imath's rounding).
            float want = c.spec.type == SampleType::Half ? float(Imath::half(c.values[i])) : c.values[i];
            ASSERT_EQ(back[c.spec.name][i], want) << c.spec.name << " " << i;
        }
    }
    Imf::MultiPartInputFile f(path.c_str());
    EXPECT_EQ(f.header(0).compression(), Imf::ZIP_COMPRESSION);
    EXPECT_EQ(f.header(0).channels().findChannel("R")->type, Imf::HALF);
    EXPECT_EQ(f.header(0).channels().findChannel("Z")->type, Imf::FLOAT);
    EXPECT_EQ(f.header(0).findTypedAttribute<Imf::StringAttribute>("owner")->value(), "Weta");
    EXPECT_EQ(f.header(0).findTypedAttribute<Imf::StringAttribute>("comments")->value(), "passed on");
    EXPECT_EQ(f.header(0).findTypedAttribute<Imf::StringAttribute>("multirig:version")->value(), "0.1.0");
}

TEST(ExrRoundTrip, MultiViewFlatReadByOpenEXRAndOiiotool) {
    test::TempDir dir;
    const std::string path = (dir / "stereo.exr").string();
    const Bounds display{0, 0, 40, 30};
    FlatImage left = random_flat(display, display, 71), right = random_flat(display, display, 72);
    write_flat_exr_views(path, left, right);
    Imf::MultiPartInputFile f(path.c_str());
    ASSERT_EQ(f.parts(), 2);
    const FlatImage* eyes[] = {&left, &right};
    for (int p = 0; p < 2; ++p) {
        EXPECT_EQ(f.header(p).view(), p == 0 ? "left" : "right");
        EXPECT_EQ(f.header(p).name(), p == 0 ? "left" : "right");
        Imath::Box2i dw;
        auto back = read_flat_openexr(path, p, &dw);
        for (const auto& c : eyes[p]->channels)
            for (size_t i = 0; i < c.values.size(); i += 7)
                ASSERT_EQ(back[c.spec.name][i], c.spec.type == SampleType::Half ? float(Imath::half(c.values[i])) : c.values[i]);
    }
    if (test::have_program("oiiotool")) {
        // oiiotool lists both subimages with their views.
        auto res = test::run_shell("oiiotool --info -a -v '" + path + "'", 20);
        ASSERT_EQ(res.exit_code, 0) << res.err;
        EXPECT_NE(res.out.find("2 subimages"), std::string::npos) << res.out;
        EXPECT_NE(res.out.find("view: \"left\""), std::string::npos) << res.out;
        EXPECT_NE(res.out.find("view: \"right\""), std::string::npos) << res.out;
    }
}

// sRGB transfer written out here (IEC 61966-2-1), independent of png_writer.cpp.
int srgb_code(float linear) {
    double v = std::min(1.0, std::max(0.0, double(linear)));
    double e = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
    return int(std::lround(e * 255));
}

std::vector<unsigned char> read_png(const std::string& path, bool alpha, int* w, int* h) {
    png_image image{};
    image.version = PNG_IMAGE_VERSION;
    EXPECT_TRUE(png_image_begin_read_from_file(&image, path.c_str())) << image.message;
    EXPECT_EQ(bool(image.format & PNG_FORMAT_FLAG_ALPHA), alpha);
    image.format = alpha ? PNG_FORMAT_RGBA : PNG_FORMAT_RGB;
    std::vector<unsigned char> px(PNG_IMAGE_SIZE(image));
    EXPECT_TRUE(png_image_finish_read(&image, nullptr, px.data(), 0, nullptr)) << image.message;
    *w = int(image.width);
    *h = int(image.height);
    return px;
}

TEST(ExrRoundTrip, PngIsSrgbOfInput) {
    test::TempDir dir;
    const Bounds display{0, 0, 24, 10};
    FlatImage img = make_flat_image(display, display, {{"R", SampleType::Float}, {"G", SampleType::Float},
                                                       {"B", SampleType::Float}, {"A", SampleType::Float}});
    std::mt19937 rng(5);
    for (size_t i = 0; i < display.area(); ++i) {
        float a = float(rng() % 101) / 100.0f;
        img.channels[3].values[i] = a;
        for (int c = 0; c < 3; ++c) img.channels[size_t(c)].values[i] = a * float(rng() % 120) / 100.0f;  // some > 1 after un-premultiplying
    }
    for (bool alpha : {false, true}) {
        const std::string path = (dir / (alpha ? "rgba.png" : "rgb.png")).string();
        write_png(path, img, alpha);
        int w, h;
        auto px = read_png(path, alpha, &w, &h);
        ASSERT_EQ(w, 24);
        ASSERT_EQ(h, 10);
        const int n = alpha ? 4 : 3;
        for (size_t i = 0; i < display.area(); ++i) {
            float a = img.channels[3].values[i];
            for (int c = 0; c < 3; ++c) {
                float v = img.channels[size_t(c)].values[i];
                if (alpha) v = a > 0 ? v / a : 0;  // PNG alpha is straight, not premultiplied
                ASSERT_NEAR(px[i * size_t(n) + size_t(c)], srgb_code(v), 1) << i << " " << c;
            }
            if (alpha) {
                ASSERT_NEAR(px[i * 4 + 3], std::lround(a * 255), 1);
            }
        }
    }
    // A grey image: G and B repeat R, A = 1.
    FlatImage grey = make_flat_image(display, display, {{"R", SampleType::Float}});
    for (size_t i = 0; i < display.area(); ++i) grey.channels[0].values[i] = float(i) / float(display.area());
    write_png((dir / "grey.png").string(), grey, true);
    int w, h;
    auto px = read_png((dir / "grey.png").string(), true, &w, &h);
    for (size_t i = 0; i < display.area(); ++i) {
        int want = srgb_code(grey.channels[0].values[i]);
        ASSERT_NEAR(px[i * 4], want, 1);
        ASSERT_EQ(px[i * 4 + 1], px[i * 4]);
        ASSERT_EQ(px[i * 4 + 2], px[i * 4]);
        ASSERT_EQ(px[i * 4 + 3], 255);
    }
    EXPECT_NEAR(srgb_encode(0.5f), 1.055 * std::pow(0.5, 1 / 2.4) - 0.055, 1e-6);  // float pow
    EXPECT_NEAR(srgb_encode(0.002f), 12.92 * 0.002, 1e-7);
    EXPECT_EQ(srgb_encode(-1.0f), 0.0f);
    EXPECT_EQ(srgb_encode(7.0f), 1.0f);
    EXPECT_EQ(test::list_dir(dir.path()).size(), 3u);
}

}  // namespace
}  // namespace multirig
