// Previews of a stereo pair, for people to look at (DESIGN.md 3.5): `<prefix>.sbs.png`, side by
// side (left | right, 2W x H), and `<prefix>.anaglyph.png`, red/cyan (red from the left eye,
// green and blue from the right, W x H). 8-bit sRGB, clamped, without alpha: premultiplied
// colour over black is the colour itself (png_writer.h). Each eye's R, G, B are used; a missing
// G or B is R (as write_png does), so a one-channel image previews grey.
//
// Both files are written under temporary names and renamed by finish(); destroyed without
// finish(), nothing is left behind. Not thread-safe (one writer per pair of files).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "multirig/deep/flat_image.h"

namespace multirig {

class PngWriter;

class StereoPreviewWriter {
public:
    /// Both previews of a W x H pair; the prefix's folder is made as needed.
    StereoPreviewWriter(const std::string& prefix, int width, int height);
    ~StereoPreviewWriter();

    static std::string sbs_path(const std::string& prefix) { return prefix + ".sbs.png"; }
    static std::string anaglyph_path(const std::string& prefix) { return prefix + ".anaglyph.png"; }

    /// The next rows, top to bottom: the data windows of both eyes, which must be the same
    /// rows and `width` columns wide.
    void write_rows(const FlatImage& left, const FlatImage& right);
    /// Completes both files under their temporary names; finish() closes (if needed), renames.
    void close();
    void finish();

private:
    int width_;
    std::unique_ptr<PngWriter> sbs_, anaglyph_;
    std::vector<float> row_[3];  // R, G, B of the side-by-side row
};

/// Both previews of a whole stereo pair (the data windows, which must be equal).
void write_stereo_previews(const std::string& prefix, const FlatImage& left,
                           const FlatImage& right);

}  // namespace multirig
