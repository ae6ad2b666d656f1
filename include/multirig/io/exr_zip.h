// OpenEXR's ZIP and ZIPS block coding on libdeflate instead of zlib. A block is coded as: split
// into even and odd bytes (the first half holds the bytes at even offsets), a byte predictor
// (each byte stored as the difference to the previous one, plus 128), then one zlib stream; a
// block that does not shrink is stored raw. OpenEXR 3.2+ made the same switch for the same
// reason: libdeflate works on whole buffers about twice as fast as zlib's streams, both ways
// (bench/inflate_bench.cpp and docs/benchmarks.md measure it here).
//
// Thread safety: every function may be called from any number of threads at once (each thread
// has its own libdeflate decompressor and scratch buffer).
#pragma once

#include <OpenEXR/openexr.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace multirig {

/// Decodes one ZIP/ZIPS-compressed block of `packed_size` bytes into exactly `out_size` bytes at
/// `out` (which must not overlap `packed`). False when the stream is damaged or does not decode
/// to exactly `out_size` bytes (nothing is promised about `out` then).
bool exr_zip_uncompress(const void* packed, size_t packed_size, void* out, size_t out_size);

/// Codes `size` bytes at `raw` as one ZIP/ZIPS block into `out` (resized to the stored size): the
/// zlib stream at libdeflate `level` (1-12; OpenEXR's own default is 4), or the raw bytes when
/// the stream would not be smaller, as OpenEXR's writers store such blocks.
void exr_zip_compress(const void* raw, size_t size, int level, std::vector<uint8_t>& out);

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
