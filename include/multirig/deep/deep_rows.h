// DeepRows: a block of rows of a deep image, held as structure of arrays.
//
// Contract:
// - `region` is half-open, in absolute pixel coordinates of the image (display-window space, the
//   same coordinates as the EXR data window). Pixels of the region that the file does not hold
//   (outside its data window) are present with zero samples.
// - Pixel p = (y - region.y0) * region.width() + (x - region.x0) owns samples
//   [offsets[p], offsets[p + 1]); offsets has region.area() + 1 entries, offsets[0] == 0.
// - Every channel holds one value per sample. Half channels are widened to float on read and
//   remember their file type (so that writers can narrow them again); unsigned-int channels
//   (ids) keep uint32 values in `ids`.
// - Colour channels (every float/half channel other than Z, ZBack and A) are premultiplied by A.
// - Z is required for compositing, ZBack is optional (absent: point samples, ZBack == Z), A is
//   required for compositing.
// - Sample order inside a pixel is what the producer made; `sorted` says whether every pixel is
//   known to be sorted by (Z, ZBack).
// Not thread-safe for writing; concurrent reads are fine.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "multirig/base/bounds.h"

namespace multirig {

/// The type a channel has in a file. In memory, Half and Float are float; Uint is uint32.
enum class SampleType { Uint, Half, Float };

const char* to_string(SampleType t);

struct ChannelSpec {
    std::string name;
    SampleType type = SampleType::Float;
    bool operator==(const ChannelSpec&) const = default;
};

struct DeepChannel {
    ChannelSpec spec;
    std::vector<float> values;  ///< one per sample when spec.type != Uint
    std::vector<uint32_t> ids;  ///< one per sample when spec.type == Uint

    bool is_uint() const { return spec.type == SampleType::Uint; }
    /// Value of sample i as float (ids converted), for code that treats channels alike.
    float as_float(size_t i) const { return is_uint() ? float(ids[i]) : values[i]; }
};

struct DeepRows {
    Bounds region;
    std::vector<DeepChannel> channels;
    std::vector<uint64_t> offsets{0};
    bool sorted = false;

    /// Channel index by exact name, or -1.
    int find(std::string_view name) const;
    int z_channel() const { return find("Z"); }
    int zback_channel() const { return find("ZBack"); }
    int alpha_channel() const { return find("A"); }
    /// Float/half channels other than Z, ZBack, A: the premultiplied colour channels (incl. AOVs).
    std::vector<int> colour_channels() const;
    std::vector<ChannelSpec> specs() const;

    size_t pixel_index(int x, int y) const {
        return size_t(y - region.y0) * size_t(region.width()) + size_t(x - region.x0);
    }
    uint64_t first_sample(int x, int y) const { return offsets[pixel_index(x, y)]; }
    uint32_t sample_count(int x, int y) const {
        size_t p = pixel_index(x, y);
        return uint32_t(offsets[p + 1] - offsets[p]);
    }
    uint64_t total_samples() const { return offsets.back(); }
};

/// Builds a DeepRows pixel by pixel, in raster order (rows top to bottom, columns left to right).
///
///   DeepRowsBuilder b(region, specs);
///   for each pixel: for each sample { size_t s = b.add_sample(); b.set(c, s, v); ... } b.end_pixel();
///   DeepRows rows = std::move(b).finish();
class DeepRowsBuilder {
public:
    DeepRowsBuilder(Bounds region, std::vector<ChannelSpec> channels);

    /// Appends a sample to the current pixel with every channel 0; returns its sample index.
    size_t add_sample();
    void set(int channel, size_t sample, float value);
    void set_id(int channel, size_t sample, uint32_t value);
    /// Closes the current pixel (it may have no samples).
    void end_pixel();
    /// Requires every pixel of the region to be closed.
    DeepRows finish() &&;

private:
    DeepRows rows_;
};

}  // namespace multirig
