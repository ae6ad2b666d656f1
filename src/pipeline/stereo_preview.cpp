#include "multirig/pipeline/stereo_preview.h"

#include "multirig/base/error.h"
#include "multirig/io/png_writer.h"

namespace multirig {

StereoPreviewWriter::StereoPreviewWriter(const std::string& prefix, int width, int height)
    : width_(width) {
    sbs_ = std::make_unique<PngWriter>(sbs_path(prefix), 2 * width, height, false);
    anaglyph_ = std::make_unique<PngWriter>(anaglyph_path(prefix), width, height, false);
    for (auto& r : row_) r.assign(size_t(2 * width), 0.0f);
}

StereoPreviewWriter::~StereoPreviewWriter() = default;

void StereoPreviewWriter::write_rows(const FlatImage& left, const FlatImage& right) {
    const Bounds& d = left.data_window;
    if (right.data_window != d || d.width() != width_)
        throw Error("stereo preview", "eyes' rows " + d.to_string() + " and " +
                                          right.data_window.to_string() + " do not match");
    const FlatImage* eyes[2] = {&left, &right};
    for (int y = d.y0; y < d.y1; ++y) {
        for (int e = 0; e < 2; ++e) {
            const FlatImage& img = *eyes[e];
            const int r = img.find("R"), g = img.find("G"), b = img.find("B");
            for (int x = 0; x < width_; ++x) {
                const size_t o = size_t(e * width_ + x);
                const float rv = r < 0 ? 0.0f : img.at(r, d.x0 + x, y);
                row_[0][o] = rv;
                row_[1][o] = g < 0 ? rv : img.at(g, d.x0 + x, y);
                row_[2][o] = b < 0 ? rv : img.at(b, d.x0 + x, y);
            }
        }
        sbs_->write_row(row_[0].data(), row_[1].data(), row_[2].data(), nullptr);
        anaglyph_->write_row(row_[0].data(), row_[1].data() + width_, row_[2].data() + width_,
                             nullptr);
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

void write_stereo_previews(const std::string& prefix, const FlatImage& left,
                           const FlatImage& right) {
    StereoPreviewWriter w(prefix, left.data_window.width(), left.data_window.height());
    w.write_rows(left, right);
    w.finish();
}

}  // namespace multirig
