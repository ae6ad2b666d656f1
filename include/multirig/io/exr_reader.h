// Reading deep OpenEXR images (scanline or tiled, single- or multi-part, multi-view) in blocks
// of rows, so that a caller can stream an image and never hold all of it. Reading goes through
// OpenEXR's core C API chunk by chunk (deep_part_decoder.h says how); there is no other reader.
//
// Contract:
// - Coordinates are absolute pixel coordinates (the EXR data-window space), half-open Bounds;
//   the Box2i <-> Bounds conversion is exr_box.h's and nowhere else.
// - read(region) accepts any region: pixels outside the data window have zero samples.
// - Half channels are widened to float (DeepChannel::spec.type remembers Half); uint channels keep
//   their uint32 values (ids).
// - Render passes in one file: without ReadOptions::part / part_index, every deep part of the
//   chosen view (the same `view` attribute, or none) is read and the parts are merged as passes
//   (merge_passes: channel union, tidy). channels() is then the union and sample_count() the sum
//   of the parts' stored samples (before coincident samples merge).
// - After read(), every pixel is sorted by (Z, ZBack) (DeepRows::sorted = true) when the part has
//   a Z channel; pixels found out of order are sorted with a stable sort and counted. A part whose
//   header says deepImageState = SORTED or TIDY is trusted unless trust_sorted_state is false.
// - Sanitising rules (applied on read, each counted in ReadReport, never silent):
//     * a sample whose Z is NaN or infinite is dropped (nan_z_dropped);
//     * ZBack NaN, infinite or < Z is set to Z, i.e. the sample becomes a point sample
//       (zback_fixed);
//     * A < 0 or NaN is set to 0 with colour kept (an additive sample, legal in EXR);
//       A > 1 is set to 1 with every colour channel divided by the old A, which keeps the
//       un-premultiplied colour (alpha_clamped counts both).
// - Memory: nothing a header claims is allocated before it is checked. Opening checks each chunk
//   offset table against the file size (the table is stored in it); each read() adds up, from the
//   headers of the chunks it needs, the count tables, the decoded chunks and the samples, and
//   throws Error when that exceeds max_memory. A deep scanline part is decoded for the whole
//   data-window width of the requested rows (deep data is uncompressed, RLE or ZIPS: one row a
//   chunk); a tiled part for the tiles (level 0) that cover the region. Memory follows the rows
//   read, never the image height.
// - Every failure is multirig::Error(path, one-line reason).
// Threads: a read decodes its chunks in parallel on oneTBB with ReadOptions::threads (threads.h;
// inside a caller's arena it shares that arena). After construction, read() and sample_count()
// may be called from several threads at once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "multirig/base/bounds.h"
#include "multirig/deep/deep_rows.h"

#include <OpenEXR/ImfForward.h>

namespace multirig {

struct ReadOptions {
    /// "" = the default (first) view, or the file's only image; "left"/"right" etc. select a view
    /// (a part's `view` attribute, or a view of a single part's `multiView` attribute). A view
    /// requested from a file without views is an Error.
    std::string view;
    /// Name of the part to read ("" = every deep part of the requested view, merged as passes).
    std::string part;
    /// Index of the part to read (-1 = choose by `part` / `view`); used by inspect.
    int part_index = -1;
    /// Bytes one read() call may allocate for the count table and the samples.
    size_t max_memory = size_t(4) << 30;
    /// Refuse parts without Z or A channels (compositing needs both).
    bool require_z_alpha = true;
    /// Trust deepImageState SORTED/TIDY and skip the per-pixel order check.
    bool trust_sorted_state = true;
    /// Threads decoding one read's chunks (threads.h: 0 = the process's CPU allowance).
    int threads = 0;
};

/// What read() found and fixed. Counts are of samples unless they say pixels.
struct ReadReport {
    uint64_t pixels_sorted = 0;  ///< pixels whose samples were not sorted by (Z, ZBack)
    uint64_t nan_z_dropped = 0;  ///< samples dropped for NaN/infinite Z
    uint64_t alpha_clamped = 0;  ///< samples with A < 0, NaN or > 1 (see the rules above)
    uint64_t zback_fixed = 0;    ///< samples with ZBack < Z or not finite, made point samples
    uint64_t samples_read = 0;   ///< samples decoded (before dropping)
    void add(const ReadReport& o);
    bool any_fix() const { return pixels_sorted || nan_z_dropped || alpha_clamped || zback_fixed; }
    /// e.g. "sorted 12 pixels, dropped 3 samples with NaN Z" ("" when nothing was fixed).
    std::string to_string() const;
};

class DeepExrReader {
public:
    /// Opens the file and chooses the part (see ReadOptions). Error when the file is missing,
    /// not OpenEXR, not deep, damaged, lacks the view, or lacks Z/A (require_z_alpha).
    explicit DeepExrReader(const std::string& path, ReadOptions options = {});
    ~DeepExrReader();
    DeepExrReader(const DeepExrReader&) = delete;
    DeepExrReader& operator=(const DeepExrReader&) = delete;

    const std::string& path() const { return path_; }
    Bounds display_window() const;
    Bounds data_window() const;
    /// Channels as read() returns them (view prefix removed for a multiView part), sorted by name
    /// as OpenEXR lists them.
    const std::vector<ChannelSpec>& channels() const;
    /// The header of the (first) part being read, as OpenEXR's C++ API holds it.
    const Imf::Header& header() const;
    /// The (first) part being read.
    int part_index() const;
    /// Every part being read (several when passes are merged).
    const std::vector<int>& part_indices() const;
    bool is_tiled() const;
    /// deepImageState is SORTED or TIDY (in every part being read).
    bool declared_sorted() const;
    /// Views the file holds ("" entries never appear; empty when the file has no views).
    std::vector<std::string> views() const;
    /// What the caller should tell the user (flat parts of the view, which are not read).
    const std::vector<std::string>& warnings() const;
    /// The view being read ("" when the file has no views).
    const std::string& view() const;

    /// Samples stored in `region` (any region), from the chunk headers and, for chunks the region
    /// cuts, their count tables; no sample is decoded.
    uint64_t sample_count(Bounds region);
    /// Reads `region` (any region; see the contract above). `report` (may be null) is added to.
    DeepRows read(Bounds region, ReadReport* report = nullptr);
    /// read(data_window()).
    DeepRows read_all(ReadReport* report = nullptr) { return read(data_window(), report); }

    /// True when the file opens as OpenEXR and has at least one deep part. Never throws.
    static bool is_deep(const std::string& path);

private:
    struct Impl;
    std::string path_;
    std::unique_ptr<Impl> impl_;
};

/// Reads a whole deep image (convenience for tests and small images).
DeepRows read_deep_exr(const std::string& path, const ReadOptions& options = {},
                       ReadReport* report = nullptr);

/// "1.5 GiB", "512 MiB", "12 KiB", "100 B".
std::string format_bytes(uint64_t bytes);

/// Translates an exception thrown by OpenEXR into Error(path, one-line message); used by every
/// EXR reader and writer. `doing` prefixes the message, e.g. "cannot read".
[[noreturn]] void rethrow_exr_error(const std::string& path, const std::string& doing);

}  // namespace multirig
