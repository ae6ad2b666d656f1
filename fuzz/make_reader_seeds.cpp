// Writes the seeds of fuzz/corpus/reader: tiny deep files covering the reader's branches
// (scanline and tiled, every compression OpenEXR allows for deep data (none, RLE, ZIPS), multi-part
// views and single-part multiView, uint ids, samples the sanitising rules fix, a flat file that
// must be refused). Made with the project's writer and with OpenEXR's own API
// (tests/exr_test_files.h). Usage:
//   build-fuzz/fuzz/fuzz_make_reader_seeds fuzz/corpus/reader
#include <cmath>
#include <cstdio>
#include <string>

#include "exr_test_files.h"
#include "multirig/deep/deep_rows.h"
#include "multirig/deep/flat_image.h"
#include "multirig/io/exr_writer.h"

namespace {
using namespace multirig;

// 5x3 pixels with 0-3 samples each; some samples break the rules the reader fixes (NaN Z,
// alpha > 1, ZBack < Z, pixels out of order), so that those paths are in the corpus.
DeepRows project_rows(Bounds region) {
    DeepRowsBuilder b(region, {{"A", SampleType::Half},
                               {"B", SampleType::Half},
                               {"G", SampleType::Half},
                               {"R", SampleType::Half},
                               {"Z", SampleType::Float},
                               {"ZBack", SampleType::Float}});
    int n = 0;
    for (int y = region.y0; y < region.y1; ++y)
        for (int x = region.x0; x < region.x1; ++x, ++n) {
            for (int k = 0; k < n % 4; ++k) {
                size_t s = b.add_sample();
                float z = n == 7 ? NAN : float(10 + 3 * (n % 3 == 1 ? 2 - k : k));
                float a = n == 5 ? 1.5f : 0.25f + 0.25f * float(k);
                b.set(0, s, a);
                for (int c = 1; c < 4; ++c) b.set(c, s, a * 0.5f);
                b.set(4, s, z);
                b.set(5, s, n == 9 ? z - 1 : z + float(k));
            }
            b.end_pixel();
        }
    return std::move(b).finish();
}

test::OraclePart oracle_part(Imath::Box2i data, bool tiled, Imf::Compression compression,
                             std::vector<std::pair<std::string, Imf::PixelType>> channels,
                             unsigned seed) {
    test::OraclePart p;
    p.image = test::random_oracle(Imath::Box2i({0, 0}, {7, 5}), data, std::move(channels), 2, seed);
    p.tiled = tiled;
    p.tile_size = 4;
    p.compression = compression;
    return p;
}

void write_seeds(const std::string& dir) {
    const Bounds display{0, 0, 8, 6};
    write_deep_exr(dir + "/scanline_zips.exr", project_rows({1, 1, 6, 4}), display);
    write_deep_exr_views(dir + "/views_multipart.exr", project_rows({0, 0, 4, 2}),
                         project_rows({2, 3, 7, 5}), display, {}, true);

    using Ch = std::vector<std::pair<std::string, Imf::PixelType>>;
    const Ch zaid{{"A", Imf::HALF}, {"Z", Imf::FLOAT}, {"id", Imf::UINT}};
    test::write_oracle(dir + "/tiled_rle.exr", oracle_part(Imath::Box2i({0, 0}, {6, 4}), true,
                                                           Imf::RLE_COMPRESSION, zaid, 1));
    test::write_oracle(
        dir + "/scanline_none.exr",
        oracle_part(Imath::Box2i({-2, -1}, {3, 2}), false, Imf::NO_COMPRESSION, zaid, 2));
    test::write_oracle(dir + "/tiled_zips.exr", oracle_part(Imath::Box2i({0, 0}, {7, 5}), true,
                                                            Imf::ZIPS_COMPRESSION, zaid, 3));

    test::OraclePart mv = oracle_part(Imath::Box2i({1, 1}, {4, 3}), false, Imf::ZIPS_COMPRESSION,
                                      Ch{{"A", Imf::HALF},
                                         {"R", Imf::HALF},
                                         {"Z", Imf::FLOAT},
                                         {"right.A", Imf::HALF},
                                         {"right.R", Imf::HALF},
                                         {"right.Z", Imf::FLOAT}},
                                      4);
    mv.multi_view = {"left", "right"};
    test::write_oracle(dir + "/multiview_single_part.exr", mv);

    test::OraclePart fg =
        oracle_part(Imath::Box2i({0, 0}, {3, 3}), false, Imf::ZIPS_COMPRESSION,
                    Ch{{"A", Imf::HALF}, {"Z", Imf::FLOAT}, {"ZBack", Imf::FLOAT}}, 5);
    fg.name = "fg";
    fg.view = "left";
    test::OraclePart bg =
        oracle_part(Imath::Box2i({2, 1}, {7, 5}), true, Imf::NO_COMPRESSION, zaid, 6);
    bg.name = "bg";
    bg.view = "right";
    test::write_oracle_parts(dir + "/parts_scanline_tiled.exr", {fg, bg});

    FlatImage flat{display, {0, 0, 2, 2}, {{{"A", SampleType::Half}, {1, 0.5f, 0, 1}}}};
    write_flat_exr(dir + "/flat.exr", flat);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s CORPUS_FOLDER\n", argv[0]);
        return 2;
    }
    try {
        write_seeds(argv[1]);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    }
    return 0;
}
