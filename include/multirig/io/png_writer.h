// 8-bit PNG previews (libpng, streaming rows top to bottom).
//
// Input is linear, premultiplied colour (as in EXR), shown through a display transform
// (display_transform.h: multirig's sRGB curve unless a config is given), then clamped to [0, 1]
// and rounded to 8 bits; the transform's description is the PNG's "multirig:display" text.
// With keep_alpha the PNG is RGBA with un-premultiplied colour (c / a, 0 where a == 0), as PNG
// defines, transformed after the division; without it, RGB composited over black (which for
// premultiplied colour is the colour itself).
// Written to an OutputFile and renamed in finish(); destroyed without finish(): nothing left.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "multirig/deep/flat_image.h"
#include "multirig/io/display_transform.h"

namespace multirig {

/// Linear -> sRGB transfer, clamped to [0, 1] (NaN -> 0): the transform without a config.
float srgb_encode(float linear);
/// 8-bit code of srgb_encode(linear), rounded to nearest.
unsigned char srgb_encode_8bit(float linear);
/// The 8-bit code of a display-referred value: clamped to [0, 1] (NaN -> 0), rounded to nearest.
unsigned char quantise_8bit(float display);

/// srgb_encode_8bit from a table: the same code for every float, in a table lookup and a compare
/// (a live page encodes millions of values a frame; std::pow per value would be its bottleneck).
/// Made once (srgb_table()); thread-safe to read.
class Srgb8Table {
  public:
    Srgb8Table();
    unsigned char operator()(float linear) const;

  private:
    static constexpr int kShift = 15;    // float bits >> kShift: 1/256 of an octave per entry
    std::vector<unsigned char> bucket_;  // the code at each entry's smallest float
    float first_[257];                   // first_[c]: the smallest float whose code is c
};
const Srgb8Table& srgb_table();

class PngWriter {
public:
    PngWriter(const std::string& path, int width, int height, bool keep_alpha,
              const DisplayTransform& display = DisplayTransform());
    ~PngWriter();
    /// One row of `width` linear pixels; a may be null (opaque).
    void write_row(const float* r, const float* g, const float* b, const float* a);
    /// One row of `width` display-referred RGB triples (the writer's transform already applied:
    /// quantised as they are); a may be null (opaque).
    void write_display_row(const float* rgb, const float* a);
    /// One row of `width` RGB triples already as 8-bit display codes (DisplayTransform::
    /// encode_8bit); only for a writer without alpha.
    void write_8bit_row(const unsigned char* rgb);
    /// Completes the file under its temporary name; finish() closes (if needed) and renames.
    void close();
    void finish();

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// A PNG in memory of 8-bit pixels already display-referred and quantised: `pixels` holds
/// `height` rows of `width` pixels of `channels` bytes (3: RGB, 4: RGBA, straight alpha), top to
/// bottom. `level` is zlib's (0-9: 1 is fast, what a live page wants); no filter, no text chunk.
/// Error("PNG", ...) for a bad size or a libpng failure.
std::string encode_png(const unsigned char* pixels, int width, int height, int channels, int level);

/// Writes the data window of `image` (channels R, G, B, A; missing G/B = R, missing A = 1).
void write_png(const std::string& path, const FlatImage& image, bool keep_alpha,
               const DisplayTransform& display = DisplayTransform());

}  // namespace multirig
