#include "multirig/pipeline/stereo_preview.h"

#include "multirig/base/error.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/io/png_writer.h"

namespace multirig {

StereoPreviewWriter::StereoPreviewWriter(const std::string& prefix, int width, int height,
                                         const DisplayTransform& display, int threads)
    : width_(width), threads_(threads), display_(display) {
    sbs_ = std::make_unique<PngWriter>(sbs_path(prefix), 2 * width, height, false, display);
    anaglyph_ = std::make_unique<PngWriter>(anaglyph_path(prefix), width, height, false, display);
}

StereoPreviewWriter::~StereoPreviewWriter() = default;

namespace {
// Row y of an eye as interleaved linear RGB (a missing G or B is R) into `out`.
void eye_row(const FlatImage& img, int y, int width, float* out) {
    const int r = img.find("R"), g = img.find("G"), b = img.find("B");
    const int x0 = img.data_window.x0;
    for (int x = 0; x < width; ++x) {
        const float rv = r < 0 ? 0.0f : img.at(r, x0 + x, y);
        out[3 * x] = rv;
        out[3 * x + 1] = g < 0 ? rv : img.at(g, x0 + x, y);
        out[3 * x + 2] = b < 0 ? rv : img.at(b, x0 + x, y);
    }
}
}  // namespace

void stereo_display_row(const FlatImage& left, const FlatImage& right, int y, int width,
                        const DisplayTransform& display, float* linear, unsigned char* sbs,
                        unsigned char* anaglyph) {
    eye_row(left, y, width, linear);
    eye_row(right, y, width, linear + 3 * width);
    // Codes, not display floats: each value is quantised on its own, so the anaglyph's copies
    // of them are the codes its floats would have had (and quantising here runs on the block's
    // threads, not on the writer's one).
    display.encode_8bit(linear, size_t(2 * width), sbs);
    if (!anaglyph) return;
    // Red from the left eye as shown, green and blue from the right eye as shown.
    for (int x = 0; x < width; ++x) {
        anaglyph[3 * x] = sbs[3 * x];
        anaglyph[3 * x + 1] = sbs[3 * (width + x) + 1];
        anaglyph[3 * x + 2] = sbs[3 * (width + x) + 2];
    }
}

void StereoPreviewWriter::write_rows(const FlatImage& left, const FlatImage& right) {
    const Bounds& d = left.data_window;
    if (right.data_window != d || d.width() != width_)
        throw Error("stereo preview", "eyes' rows " + d.to_string() + " and " +
                                          right.data_window.to_string() + " do not match");
    const size_t sbs_row = size_t(6 * width_), anaglyph_row = size_t(3 * width_);
    linear_.resize(size_t(d.height()) * sbs_row);
    sbs_rows_.resize(size_t(d.height()) * sbs_row);
    anaglyph_rows_.resize(size_t(d.height()) * anaglyph_row);
    parallel_rows(d.y0, d.y1, threads_, [&](int y) {
        const size_t r = size_t(y - d.y0);
        stereo_display_row(left, right, y, width_, display_, linear_.data() + r * sbs_row,
                           sbs_rows_.data() + r * sbs_row,
                           anaglyph_rows_.data() + r * anaglyph_row);
    });
    for (int y = 0; y < d.height(); ++y) {
        sbs_->write_8bit_row(sbs_rows_.data() + size_t(y) * sbs_row);
        anaglyph_->write_8bit_row(anaglyph_rows_.data() + size_t(y) * anaglyph_row);
    }
}

void StereoPreviewWriter::close() {
    sbs_->close();
    anaglyph_->close();
}

void StereoPreviewWriter::finish() {
    sbs_->finish();
    anaglyph_->finish();
}

void write_stereo_previews(const std::string& prefix, const FlatImage& left, const FlatImage& right,
                           const DisplayTransform& display) {
    StereoPreviewWriter w(prefix, left.data_window.width(), left.data_window.height(), display);
    w.write_rows(left, right);
    w.finish();
}

}  // namespace multirig
