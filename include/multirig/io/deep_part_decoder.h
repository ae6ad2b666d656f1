// Decoding one deep part of an OpenEXR file (deep scanline, or level 0 of deep tiled) into
// DeepRows, chunk by chunk, through OpenEXR's core C API. The engine of DeepExrReader
// (exr_reader.h states the rules the caller sees; this header says how they are kept).
//
// How a read(region) runs:
// 1. The chunks (scanline blocks or tiles) that cover the region are listed and their chunk
//    headers read (exr_read_scanline_chunk_info / exr_read_tile_chunk_info: offsets and the
//    packed, unpacked and count-table sizes). A chunk whose sizes cannot be true (outside the
//    file, more than zlib can expand from what is stored) is refused as damaged.
// 2. Memory: the count tables, the decoded chunks and the output samples (sample counts follow
//    exactly from the unpacked sizes) are added up and checked against max_memory before anything
//    is allocated.
// 3. The chunks are decoded in parallel (exr_decoding_run: read, inflate, count table), ZIP/ZIPS
//    through libdeflate (exr_zip.h) in the pipeline's decompress stage; each task keeps its
//    chunk's decoded bytes and count table, nothing else.
// 4. Offsets of the region's pixels from the count tables (one serial prefix sum), the output
//    allocated once, then every chunk unpacked in parallel straight into the structure-of-arrays
//    rows (half widened to float, float and uint copied), sanitised and sorted pixel by pixel
//    where it lands. Only when samples must be dropped (NaN Z) does a second, compacting pass run.
// Memory therefore follows the rows of the region (one block), never the data window.
// Thread safety: read() and sample_count() are const and may run concurrently on one decoder.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "multirig/base/bounds.h"
#include "multirig/deep/deep_rows.h"
#include "multirig/io/exr_core_file.h"

namespace multirig {

struct ReadReport;

/// What to decode from the part and how.
struct DeepDecodeSpec {
    /// Output channel c is the part's channel file_channel[c] (index in its channel list, the
    /// order the file stores them: sorted by name); specs[c] is its name and type as returned.
    std::vector<int> file_channel;
    std::vector<ChannelSpec> specs;
    int z = -1, zback = -1, alpha = -1;  ///< output channel indices (-1: absent)
    bool check_order = true;             ///< sort pixels found out of (Z, ZBack) order
    size_t max_memory = size_t(4) << 30;
    int threads = 0;  ///< threads.h's knob
};

class DeepPartDecoder {
  public:
    /// `file` must outlive the decoder. Error when the part is not deep or its layout is damaged.
    DeepPartDecoder(const ExrCoreFile& file, int part, DeepDecodeSpec spec);

    Bounds data_window() const { return data_; }
    bool tiled() const { return tiled_; }
    int block_height() const { return tiled_ ? tile_h_ : lines_per_chunk_; }
    const DeepDecodeSpec& spec() const { return spec_; }

    /// Samples stored for the pixels of `region` (any region). Whole chunks count from their
    /// headers; chunks the region cuts have their count tables decoded.
    uint64_t sample_count(Bounds region) const;
    /// The pixels of `region` (any region: outside the data window they have no samples).
    DeepRows read(Bounds region, ReadReport* report) const;

  private:
    struct ExrChunk;
    std::vector<exr_chunk_info_t> chunk_infos(const Bounds& r) const;
    Bounds chunk_box(const exr_chunk_info_t& ci) const;
    void check_sizes(const exr_chunk_info_t& ci) const;
    /// The bytes a read of `region` allocates; Error past max_memory.
    uint64_t check_memory(const std::vector<exr_chunk_info_t>& infos, const Bounds& region) const;
    void read_chunks(const std::vector<exr_chunk_info_t>& infos, const Bounds& r, DeepRows& out,
                     ReadReport* report) const;
    ExrChunk decode(const exr_chunk_info_t& ci, bool counts_only) const;
    void unpack(const ExrChunk& c, const Bounds& r, DeepRows& out, ReadReport& rep,
                bool& drops) const;
    void drop_samples(DeepRows& out, ReadReport& rep) const;
    std::string rows_text(const Bounds& b) const;

    const ExrCoreFile& file_;
    int part_;
    DeepDecodeSpec spec_;
    Bounds data_;
    bool tiled_ = false;
    int tile_w_ = 1, tile_h_ = 1, lines_per_chunk_ = 1;
    exr_compression_t compression_ = EXR_COMPRESSION_NONE;
    std::vector<int> file_bytes_;   // bytes per sample of each channel in the file
    size_t file_sample_bytes_ = 0;  // their sum
    std::vector<int> colour_;       // output colour channels (divided when A > 1 is clamped)
};

}  // namespace multirig
