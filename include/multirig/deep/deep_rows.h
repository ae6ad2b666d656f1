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
#include <memory>
#include <span>
#include <string>
#include <utility>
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

/// std::allocator, except that a value constructed without arguments is left uninitialised
/// (default-initialised), so that resize() does not zero what the caller then writes whole.
template <class T>
struct UninitialisedAllocator : std::allocator<T> {
    template <class U>
    struct rebind {
        using other = UninitialisedAllocator<U>;
    };
    UninitialisedAllocator() = default;
    template <class U>
    UninitialisedAllocator(const UninitialisedAllocator<U>&) noexcept {}
    template <class U>
    void construct(U* p) noexcept {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

/// A channel's sample values. resize() leaves new values uninitialised, so a caller that resizes
/// must write every new value, as the reader does (zeroing them first was 1.1% of a dense frame,
/// in the reader's serial part between its parallel passes); assign(n, 0.0f) still zeroes.
using SampleValues = std::vector<float, UninitialisedAllocator<float>>;

struct DeepChannel {
    ChannelSpec spec;
    SampleValues values;  ///< one per sample when spec.type != Uint
    std::vector<uint32_t> ids;  ///< one per sample when spec.type == Uint

    bool is_uint() const { return spec.type == SampleType::Uint; }
    /// Value of sample i as float (ids converted), for code that treats channels alike.
    float as_float(size_t i) const { return is_uint() ? float(ids[i]) : values[i]; }
};

/// The depth channels of a DeepRows, read by absolute sample index (offsets space): Z (planar
/// depth, design.md 2) and the optional ZBack. THE one place that fetches the depth pointers, for
/// engines, compositing and the sample rules alike. A view: valid while the rows' channel values
/// are neither reallocated nor destroyed. Reads are thread-safe.
struct SampleDepths {
    const float* z = nullptr;      ///< Z of every sample
    const float* zback = nullptr;  ///< ZBack of every sample; null when the rows have none

    float front(uint64_t k) const { return z[k]; }
    /// ZBack as stored (may be < Z in untidy input); Z when there is no ZBack channel.
    float back(uint64_t k) const { return zback ? zback[k] : z[k]; }
    /// A volume sample [Z, ZBack): ZBack > Z (design.md 3.4). Every other sample is a point.
    bool is_volume(uint64_t k) const { return zback && zback[k] > z[k]; }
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
    /// The depth view of channels `z` (>= 0, asserted) and `zback` (-1: none), for callers that
    /// looked the channels up once; depths() looks them up by name.
    SampleDepths depths(int z, int zback) const;
    SampleDepths depths() const { return depths(z_channel(), zback_channel()); }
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
