// Flattening a deep image: front-to-back "over" of each pixel's tidy samples.
//
// For each pixel, in tidy order (deep_sample_rules.h; pixels that are not tidy are made tidy on
// the fly, so flatten(rows) == flatten(make_tidy(rows))):
//     C += (1 - A) * c_i,   A += (1 - A) * a_i,
// stopping as soon as A >= kOpaqueAlpha (an "early exit" when samples were left unread).
// Outputs: every colour channel (float/half other than Z, ZBack, A; premultiplied), A, and
// Z = the front depth of the first sample with non-zero alpha, or +infinity when there is none
// (the OpenEXR document allows infinity for "never reaches opacity"; 0 would be a real depth).
// Uint channels (ids) have no meaning once flattened and are dropped (FlattenStats::dropped_uint).
// Colour and A keep their file type (half/float); Z is written as float.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "multirig/base/bounds.h"
#include "multirig/deep/deep_rows.h"
#include "multirig/deep/flat_image.h"

namespace multirig {

/// The alpha at which compositing stops: the rest is invisible in half and float output.
inline constexpr float kOpaqueAlpha = 1.0f - 1e-6f;

/// The Z written where no sample has non-zero alpha.
inline constexpr float kEmptyDepth = std::numeric_limits<float>::infinity();

struct FlattenStats {
    uint64_t pixels = 0;        ///< pixels flattened
    uint64_t early_exits = 0;   ///< pixels that reached kOpaqueAlpha with samples left unread
    uint64_t samples_read = 0;  ///< tidy samples composited
    bool dropped_uint = false;  ///< the input had uint channels, not part of flat output
    FlattenStats& operator+=(const FlattenStats& o) {
        pixels += o.pixels;
        early_exits += o.early_exits;
        samples_read += o.samples_read;
        dropped_uint = dropped_uint || o.dropped_uint;
        return *this;
    }
};

/// "over" of one sample (alpha a, n colour values at c[0], c[stride], ...) behind the
/// accumulated pixel (A, C[0..n)). Returns true when the pixel is now opaque (stop).
/// One of the two "over" accumulators, on purpose: flatten is a deep image's own composite and
/// accumulates in float, as OpenEXR's CompositeDeepScanLine does, so that flatten_oracle_test
/// can hold it to that oracle's float result; the compositor's OverAccumulator (view_mix.h)
/// accumulates in double, because a cast ray sums many weighted blend contributions whose float
/// rounding would differ with their grouping (design.md 3.3's totals).
inline bool over_sample(float& A, float* C, size_t n, float a, const float* c, size_t stride = 1) {
    const float t = 1.0f - A;
    for (size_t k = 0; k < n; ++k) C[k] += t * c[k * stride];
    A += t * a;
    return A >= kOpaqueAlpha;
}

/// The flat channels flatten() produces for a deep block: colour channels in the block's order,
/// then A (its type), then Z (float). Requires Z and A (throws Error otherwise).
std::vector<ChannelSpec> flat_channel_specs(const DeepRows& rows);

/// Flattens a block into a new FlatImage whose data window is rows.region.
/// Parallel over rows; the result does not depend on the thread count (threads <= 0: the CPU allowance).
FlatImage flatten(const DeepRows& rows, Bounds display_window, FlattenStats* stats = nullptr,
                  int threads = 0);

/// Flattens several passes as if merged: equal to flatten(merge_passes(passes), ...) (the tidy
/// step happens per pixel on the fly, so no tidy deep image is built). Channel/region rules and
/// Errors are merge_passes's.
FlatImage flatten_passes(std::span<const DeepRows* const> passes, Bounds display_window,
                         FlattenStats* stats = nullptr, int threads = 0);

/// Flattens into a caller's image (e.g. the rows of a larger frame): writes the pixels of
/// rows.region ∩ out.data_window, leaving the others alone. Each output channel is matched by
/// name: a colour channel, "A" or "Z" of the block; channels the block lacks are set to 0
/// (Z: kEmptyDepth). Stats are added to *stats.
void flatten_into(const DeepRows& rows, FlatImage& out, FlattenStats* stats = nullptr,
                  int threads = 0);

}  // namespace multirig
