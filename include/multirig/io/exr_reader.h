// Reading deep OpenEXR images (scanline or tiled, single- or multi-part, multi-view) in blocks
// of rows, so that a caller can stream an image and never hold all of it.
//
// Contract:
// - Coordinates are absolute pixel coordinates (the EXR data-window space), half-open Bounds;
//   the Box2i <-> Bounds conversion is exr_box.h's and nowhere else.
// - read(region) accepts any region: pixels outside the data window have zero samples.
// - Half channels are widened to float (DeepChannel::spec.type remembers Half); uint channels keep
//   their uint32 values (ids).
// - After read(), every pixel is sorted by (Z, ZBack) (DeepRows::sorted = true) when the part has
//   a Z channel; pixels found out of order are sorted with a stable sort and counted.
// - Sanitising rules (applied on read, each counted in ReadReport, never silent):
//     * a sample whose Z is NaN or infinite is dropped (nan_z_dropped);
//     * ZBack NaN, infinite or < Z is set to Z, i.e. the sample becomes a point sample
//       (zback_fixed);
//     * A < 0 or NaN is set to 0 with colour kept (an additive sample, legal in EXR);
//       A > 1 is set to 1 with every colour channel divided by the old A, which keeps the
//       un-premultiplied colour (alpha_clamped counts both).
// - Memory: before allocating, each read() checks the count table and then the sample count of
//   the rows it must decode against ReadOptions::max_memory and throws Error if exceeded. A deep
//   scanline part is decoded for the whole data-window width of the requested rows; a tiled part
//   for the tiles (level 0) that cover the region.
// - Every failure is multirig::Error(path, one-line reason); OpenEXR's exceptions are translated.
// Thread safety: one reader per thread (OpenEXR's part objects are not re-entrant); decompression
// itself uses OpenEXR's global thread pool, which only the application sizes (base/threads.h).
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
    /// Name of the part to read ("" = the first deep part of the requested view).
    std::string part;
    /// Index of the part to read (-1 = choose by `part` / `view`); used by inspect.
    int part_index = -1;
    /// Bytes one read() call may allocate for the count table and the samples.
    size_t max_memory = size_t(4) << 30;
    /// Refuse parts without Z or A channels (compositing needs both).
    bool require_z_alpha = true;
    /// Trust deepImageState SORTED/TIDY and skip the per-pixel order check.
    bool trust_sorted_state = true;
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
    /// The header of the part being read.
    const Imf::Header& header() const;
    int part_index() const;
    bool is_tiled() const;
    /// deepImageState is SORTED or TIDY.
    bool declared_sorted() const;
    /// Views the file holds ("" entries never appear; empty when the file has no views).
    std::vector<std::string> views() const;
    /// What the caller should tell the user (e.g. deep parts of the same view left unread).
    const std::vector<std::string>& warnings() const;
    /// The view being read ("" when the file has no views).
    const std::string& view() const;

    /// Total samples in `region` (any region), reading only the count table.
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
