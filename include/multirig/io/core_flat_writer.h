// One flat scanline part written through OpenEXR's core C API with ZIP compression (16 rows a
// chunk), the chunks coded by libdeflate (exr_zip.h) on `threads` tasks: the engine of
// FlatExrWriter (exr_writer.h states the contract callers see).
//
// Why not OpenEXR's C++ OutputFile: its zlib deflate, the float -> half copies around it and its
// frame-buffer copying were a third of a whole composite's instructions (callgrind, castle
// 2048x858; docs/benchmarks.md). Multi-part files stay on the C++ API: the core API of 3.1 takes
// the parts of a file one after another, and the multi-view writer interleaves them row block by
// row block.
//
// - Rows arrive in blocks of any height, top to bottom over the full data-window width; each
//   chunk is coded and written as soon as its 16 rows (or the data window's last rows) are in.
//   Memory: one chunk of packed rows plus the blocks' complete chunks.
// - Chunks are written in increasing y, so the file does not depend on the thread count.
// - Attributes passed on from an Imf::Header are converted to the core API's types one by one;
//   types it does not know (deepImageState, user types) go through as the C++ library serialises
//   them.
// Not thread-safe (one writer, one thread); its own chunk coding runs on `threads` (threads.h).
#pragma once

#include <OpenEXR/openexr.h>

#include <filesystem>
#include <string>
#include <vector>

#include "multirig/base/bounds.h"
#include "multirig/deep/deep_rows.h"
#include "multirig/deep/flat_image.h"
#include "multirig/io/exr_writer.h"

namespace multirig {

class CoreFlatWriter {
  public:
    /// Writes to `fd` (an OutputFile's temporary, not owned); errors name `path` (the name the
    /// user gave).
    CoreFlatWriter(int fd, const std::string& path, Bounds display, Bounds data_window,
                   std::vector<ChannelSpec> channels, const ExrAttributes& attributes, int threads);
    ~CoreFlatWriter();  ///< an unfinished file is left incomplete (its OutputFile removes it)
    CoreFlatWriter(const CoreFlatWriter&) = delete;
    CoreFlatWriter& operator=(const CoreFlatWriter&) = delete;

    void write_rows(const FlatImage& block);
    /// Requires every row written; writes the chunk offset table and closes the file.
    void close();

  private:
    void define_part(Bounds display, const ExrAttributes& attributes);
    void define_camera(int part, const ExrCamera& camera);
    void pack_row(const FlatImage& block, int y);
    void write_chunks(int first, int last);

    std::string path_;
    int fd_ = -1;  // the core API's write callback reads it through user_data
    exr_context_t ctx_ = nullptr;
    Bounds data_;
    std::vector<ChannelSpec> channels_;  // sorted by name, the order chunks store them
    int threads_;
    int next_row_;
    size_t row_bytes_ = 0;
    std::vector<std::vector<uint8_t>> chunks_;  // packed rows of the chunks not yet written
    int first_pending_ = 0;                     // chunk index of chunks_[0]
};

}  // namespace multirig
