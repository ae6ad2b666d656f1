// Previews of a stereo pair, for people to look at (design.md 3.5): `<prefix>.sbs.png`, side by
// side (left | right, 2W x H), and `<prefix>.anaglyph.png`, red/cyan (red from the left eye,
// green and blue from the right, W x H). Each eye goes through the display transform
// (io/display_transform.h: multirig's sRGB curve unless an OpenColorIO config is given) and the
// anaglyph mixes the display-referred eyes, as a viewer sees them; 8-bit, clamped, without
// alpha: premultiplied colour over black is the colour itself (png_writer.h). Each eye's R, G, B
// are used; a missing G or B is R (as write_png does), so a one-channel image previews grey.
// A block's rows are transformed in parallel (`threads`, threads.h).
//
// Both files are written under temporary names and renamed by finish(); destroyed without
// finish(), nothing is left behind. Not thread-safe (one writer per pair of files).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "multirig/deep/flat_image.h"
#include "multirig/io/display_transform.h"

namespace multirig {

class PngWriter;

class StereoPreviewWriter {
public:
    /// Both previews of a W x H pair; the prefix's folder is made as needed.
    StereoPreviewWriter(const std::string& prefix, int width, int height,
                        const DisplayTransform& display = DisplayTransform(), int threads = 1);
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
    int width_, threads_;
    DisplayTransform display_;
    std::unique_ptr<PngWriter> sbs_, anaglyph_;
    std::vector<float> linear_;  // a block's linear RGB, left | right per row, interleaved
    std::vector<unsigned char> sbs_rows_, anaglyph_rows_;  // a block's 8-bit codes, interleaved
};

/// Row y of a stereo pair as the previews show it (the one rule of both files): `sbs` gets
/// 2 * width RGB triples as 8-bit display codes (left | right, each through `display`,
/// DisplayTransform::encode_8bit), `anaglyph` (may be null) width triples: red of the left eye
/// as shown, green and blue of the right as shown. `linear` is room for 6 * width floats (the
/// row's linear colour; overwritten). Both eyes' data windows hold row y and `width` columns
/// from their x0.
void stereo_display_row(const FlatImage& left, const FlatImage& right, int y, int width,
                        const DisplayTransform& display, float* linear, unsigned char* sbs,
                        unsigned char* anaglyph);

/// Both previews of a whole stereo pair (the data windows, which must be equal).
void write_stereo_previews(const std::string& prefix, const FlatImage& left,
                           const FlatImage& right,
                           const DisplayTransform& display = DisplayTransform());

}  // namespace multirig
