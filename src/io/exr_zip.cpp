#include "multirig/io/exr_zip.h"

#include <libdeflate.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace multirig {

namespace {

struct Inflater {
    std::unique_ptr<libdeflate_decompressor, decltype(&libdeflate_free_decompressor)> d{
        libdeflate_alloc_decompressor(), &libdeflate_free_decompressor};
    std::vector<uint8_t> scratch;
};

// Bytes [1, n) become running sums of (byte - 128) after byte 0, modulo 256. SSE2: a prefix sum
// of 16 bytes in four shift-and-add steps, plus the last byte of the block before.
void undo_predictor(uint8_t* t, size_t n) {
    if (n < 2) return;
    size_t i = 1;
#if defined(__SSE2__)
    const __m128i bias = _mm_set1_epi8(char(-128));
    for (; i + 16 <= n; i += 16) {
        __m128i x = _mm_add_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(t + i)), bias);
        x = _mm_add_epi8(x, _mm_slli_si128(x, 1));
        x = _mm_add_epi8(x, _mm_slli_si128(x, 2));
        x = _mm_add_epi8(x, _mm_slli_si128(x, 4));
        x = _mm_add_epi8(x, _mm_slli_si128(x, 8));
        x = _mm_add_epi8(x, _mm_set1_epi8(char(t[i - 1])));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(t + i), x);
    }
#endif
    for (; i < n; ++i) t[i] = uint8_t(t[i - 1] + t[i] - 128);
}

// out[2j] = t[j], out[2j + 1] = t[(n + 1) / 2 + j].
void interleave(const uint8_t* t, size_t n, uint8_t* out) {
    const uint8_t* even = t;
    const uint8_t* odd = t + (n + 1) / 2;
    const size_t pairs = n / 2;
    size_t j = 0;
#if defined(__SSE2__)
    for (; j + 16 <= pairs; j += 16) {
        const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(even + j));
        const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(odd + j));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 2 * j), _mm_unpacklo_epi8(a, b));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 2 * j + 16), _mm_unpackhi_epi8(a, b));
    }
#endif
    for (; j < pairs; ++j) {
        out[2 * j] = even[j];
        out[2 * j + 1] = odd[j];
    }
    if (n % 2) out[n - 1] = even[pairs];
}

// The inverses: even bytes to the first half, then differences to the previous byte.
void split(const uint8_t* in, size_t n, uint8_t* t) {
    uint8_t* even = t;
    uint8_t* odd = t + (n + 1) / 2;
    for (size_t j = 0; j < n / 2; ++j) {
        even[j] = in[2 * j];
        odd[j] = in[2 * j + 1];
    }
    if (n % 2) even[n / 2] = in[n - 1];
}

void apply_predictor(uint8_t* t, size_t n) {
    for (size_t i = n; i-- > 1;) t[i] = uint8_t(t[i] - t[i - 1] + 128);
}

struct Deflater {
    int level = -1;
    std::unique_ptr<libdeflate_compressor, decltype(&libdeflate_free_compressor)> c{
        nullptr, &libdeflate_free_compressor};
    std::vector<uint8_t> scratch;
};

}  // namespace

void exr_zip_compress(const void* raw, size_t size, int level, std::vector<uint8_t>& out) {
    thread_local Deflater deflater;
    if (deflater.level != level) {
        deflater.c.reset(libdeflate_alloc_compressor(level));
        deflater.level = level;
    }
    std::vector<uint8_t>& t = deflater.scratch;
    t.resize(size);
    split(static_cast<const uint8_t*>(raw), size, t.data());
    apply_predictor(t.data(), size);
    size_t n = 0;
    if (deflater.c) {
        out.resize(libdeflate_zlib_compress_bound(deflater.c.get(), size));
        n = libdeflate_zlib_compress(deflater.c.get(), t.data(), size, out.data(), out.size());
    }
    if (n == 0 || n >= size) {  // no compressor (out of memory), or no gain: stored raw
        out.assign(static_cast<const uint8_t*>(raw), static_cast<const uint8_t*>(raw) + size);
        return;
    }
    out.resize(n);
}

bool exr_zip_uncompress(const void* packed, size_t packed_size, void* out, size_t out_size) {
    thread_local Inflater inflater;
    if (!inflater.d) return false;
    std::vector<uint8_t>& scratch = inflater.scratch;
    if (scratch.size() < out_size) scratch.resize(out_size);
    // A null "actual size" asks libdeflate for exactly out_size bytes, no more, no fewer.
    const bool ok =
        libdeflate_zlib_decompress(inflater.d.get(), packed, packed_size, scratch.data(), out_size,
                                   nullptr) == LIBDEFLATE_SUCCESS;
    if (ok) {
        undo_predictor(scratch.data(), out_size);
        interleave(scratch.data(), out_size, static_cast<uint8_t*>(out));
    }
    // Keep a chunk-sized buffer for the next chunk, not the largest one ever seen.
    if (scratch.size() > (size_t(16) << 20)) std::vector<uint8_t>().swap(scratch);
    return ok;
}

namespace {

// `stored` bytes become `size` bytes, by copy when they are equal (a writer stores a block raw
// when compressing does not pay).
bool uncompress_block(exr_compression_t c, const void* stored, size_t stored_size, void* out,
                      size_t size) {
    if (stored_size == size) {
        if (out != stored && size) std::memcpy(out, stored, size);
        return true;
    }
    return c != EXR_COMPRESSION_NONE && exr_zip_uncompress(stored, stored_size, out, size);
}

}  // namespace

bool exr_zip_stage_handles(exr_compression_t c) {
    return c == EXR_COMPRESSION_NONE || c == EXR_COMPRESSION_ZIP || c == EXR_COMPRESSION_ZIPS;
}

exr_result_t exr_zip_decompress_stage(exr_decode_pipeline_t* d) {
    const auto c = exr_compression_t(d->chunk.compression);
    const size_t table = size_t(d->chunk.width) * size_t(d->chunk.height) * 4;
    // OpenEXR's C++ writer stores an uncompressed edge tile's count table at the full tile size;
    // the table is its first width * height entries (as the C++ reader takes it).
    const size_t stored = c == EXR_COMPRESSION_NONE
                              ? std::min<size_t>(d->chunk.sample_count_table_size, table)
                              : d->chunk.sample_count_table_size;
    if (!uncompress_block(c, d->packed_sample_count_table, stored, d->sample_count_table, table))
        return EXR_ERR_CORRUPT_CHUNK;
    if (d->decode_flags & EXR_DECODE_SAMPLE_DATA_ONLY) return EXR_ERR_SUCCESS;
    return uncompress_block(c, d->packed_buffer, d->chunk.packed_size, d->unpacked_buffer,
                            d->chunk.unpacked_size)
               ? EXR_ERR_SUCCESS
               : EXR_ERR_CORRUPT_CHUNK;
}

}  // namespace multirig
