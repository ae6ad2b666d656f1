// OpenEXR's ZIP and ZIPS block coding undone with libdeflate instead of zlib: inflate the zlib
// stream, then undo the byte predictor (each byte stored as the difference to the previous one,
// plus 128) and the split into even and odd bytes (the first half of the block holds the bytes
// at even offsets). OpenEXR 3.2+ made the same switch for the same reason: libdeflate inflates
// whole buffers about twice as fast as zlib's streaming inflate, and checks adler32 faster.
//
// Thread safety: every function may be called from any number of threads at once (each thread
// has its own libdeflate decompressor and scratch buffer).
#pragma once

#include <cstddef>

namespace multirig {

/// Decodes one ZIP/ZIPS-compressed block of `packed_size` bytes into exactly `out_size` bytes at
/// `out` (which must not overlap `packed`). False when the stream is damaged or does not decode
/// to exactly `out_size` bytes (nothing is promised about `out` then).
bool exr_zip_uncompress(const void* packed, size_t packed_size, void* out, size_t out_size);

/// The largest factor by which a zlib stream can expand (deflate's 258-byte matches in one bit
/// each, plus headers): a block claiming more than packed * kMaxZipExpansion + 64 bytes is damaged.
constexpr size_t kMaxZipExpansion = 1032;

}  // namespace multirig
