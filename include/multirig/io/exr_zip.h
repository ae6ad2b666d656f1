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

#include <OpenEXR/openexr.h>

namespace multirig {

/// Decodes one ZIP/ZIPS-compressed block of `packed_size` bytes into exactly `out_size` bytes at
/// `out` (which must not overlap `packed`). False when the stream is damaged or does not decode
/// to exactly `out_size` bytes (nothing is promised about `out` then).
bool exr_zip_uncompress(const void* packed, size_t packed_size, void* out, size_t out_size);

/// True for the compressions exr_zip_decompress_stage decodes: ZIP, ZIPS and none.
bool exr_zip_stage_handles(exr_compression_t c);

/// A decompress stage (exr_decode_pipeline_t::decompress_fn) for deep chunks compressed with ZIP,
/// ZIPS or not at all, replacing the library's zlib one. OpenEXR 3.1's exr_decoding_run calls it
/// with every buffer allocated: the count table goes to sample_count_table (width * height * 4
/// bytes, file order), the samples to unpacked_buffer. A block whose stored size equals its
/// decoded size is stored raw and copied. For uncompressed chunks it is needed, not optional:
/// 3.1.5's pipeline has no stage that copies their count table (reading one fails without it).
exr_result_t exr_zip_decompress_stage(exr_decode_pipeline_t* decode);

/// The largest factor by which a zlib stream can expand (deflate's 258-byte matches in one bit
/// each, plus headers): a block claiming more than packed * kMaxZipExpansion + 64 bytes is damaged.
constexpr size_t kMaxZipExpansion = 1032;

}  // namespace multirig
