// The stereo previews: side by side and anaglyph, block by block, against the same pictures
// assembled by hand and written by write_png (the plain PNG writer), byte for byte.
#include "multirig/pipeline/stereo_preview.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "multirig/base/error.h"
#include "multirig/io/png_writer.h"
#include "support/test_support.h"

namespace multirig {
namespace {

constexpr int W = 5, H = 4;

std::string bytes_of(const std::filesystem::path& p) {
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), {}};
}

// A W x H eye with premultiplied colour varying per pixel and eye; `names` its channels.
FlatImage eye_image(int eye, const std::vector<const char*>& names, Bounds rows = {0, 0, W, H}) {
    std::vector<ChannelSpec> specs;
    for (const char* n : names) specs.push_back({n, SampleType::Float});
    FlatImage img = make_flat_image({0, 0, W, H}, rows, specs);
    for (int y = rows.y0; y < rows.y1; ++y)
        for (int x = 0; x < W; ++x)
            for (size_t c = 0; c < names.size(); ++c)
                img.at(int(c), x, y) =
                    0.05f * float(x + 1) + 0.2f * float(y) * float(c + 1) + 0.3f * float(eye);
    return img;
}

// The rows [y0, y1) of a whole image, as the frame job hands them over.
FlatImage rows_of(const FlatImage& img, int y0, int y1) {
    FlatImage out = make_flat_image(img.display_window, {0, y0, W, y1}, {});
    for (const auto& ch : img.channels) {
        FlatChannel c{ch.spec, {}};
        c.values.assign(ch.values.begin() + y0 * W, ch.values.begin() + y1 * W);
        out.channels.push_back(c);
    }
    return out;
}

// The previews by their definition: sbs = left | right; anaglyph = (R of left, G and B of right);
// a missing G or B is R.
void write_by_hand(const std::string& prefix, const FlatImage& l, const FlatImage& r) {
    FlatImage sbs = make_flat_image(
        {0, 0, 2 * W, H}, {0, 0, 2 * W, H},
        {{"R", SampleType::Float}, {"G", SampleType::Float}, {"B", SampleType::Float}});
    FlatImage ana = make_flat_image(
        {0, 0, W, H}, {0, 0, W, H},
        {{"R", SampleType::Float}, {"G", SampleType::Float}, {"B", SampleType::Float}});
    const FlatImage* eyes[2] = {&l, &r};
    for (int e = 0; e < 2; ++e)
        for (int c = 0; c < 3; ++c) {
            int src = eyes[e]->find(c == 0 ? "R" : c == 1 ? "G" : "B");
            if (src < 0) src = eyes[e]->find("R");
            for (int y = 0; y < H; ++y)
                for (int x = 0; x < W; ++x) {
                    sbs.at(c, e * W + x, y) = eyes[e]->at(src, x, y);
                    if ((c == 0) == (e == 0)) ana.at(c, x, y) = eyes[e]->at(src, x, y);
                }
        }
    write_png(prefix + ".sbs.png", sbs, false);
    write_png(prefix + ".anaglyph.png", ana, false);
}

TEST(StereoPreview, BlocksGiveThePicturesOfTheDefinition) {
    test::TempDir dir;
    for (const auto& names :
         {std::vector<const char*>{"A", "B", "G", "R"}, std::vector<const char*>{"R"}}) {
        const FlatImage l = eye_image(0, names), r = eye_image(1, names);
        const std::string got = (dir.path() / "sub/got").string();
        StereoPreviewWriter w(got, W, H);  // makes the folder
        w.write_rows(rows_of(l, 0, 1), rows_of(r, 0, 1));
        w.write_rows(rows_of(l, 1, H), rows_of(r, 1, H));
        w.finish();
        const std::string want = (dir.path() / "want").string();
        write_by_hand(want, l, r);
        for (const char* kind : {".sbs.png", ".anaglyph.png"})
            EXPECT_EQ(bytes_of(got + kind), bytes_of(want + kind)) << kind << " " << names.size();
        const std::string whole = (dir.path() / "whole").string();
        write_stereo_previews(whole, l, r);
        for (const char* kind : {".sbs.png", ".anaglyph.png"})
            EXPECT_EQ(bytes_of(whole + kind), bytes_of(want + kind)) << kind;
    }
}

TEST(StereoPreview, MismatchedRowsAreRefusedAndNothingIsLeft) {
    test::TempDir dir;
    const FlatImage l = eye_image(0, {"R"}), r = eye_image(1, {"R"});
    {
        StereoPreviewWriter w((dir.path() / "p").string(), W, H);
        EXPECT_THROW(w.write_rows(rows_of(l, 0, 1), rows_of(r, 1, 2)), Error);
    }
    EXPECT_TRUE(test::list_dir(dir.path()).empty());
}

}  // namespace
}  // namespace multirig
