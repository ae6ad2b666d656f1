// Writing flat and deep OpenEXR images, streaming blocks of rows in order.
//
// Every writer writes to an OutputFile (temporary name in the target folder) and renames it into
// place in finish(); a writer destroyed without finish() (an exception, a bad input) leaves
// nothing behind. Coordinates are absolute pixel coordinates, half-open Bounds (exr_box.h does the
// one conversion to OpenEXR's inclusive boxes).
//
// - Flat: scanline, ZIP compression (16 rows per chunk). Half and Float channels (Uint is not
//   flat output's business and is refused). Values are float in memory, narrowed to half here.
//   A single-part flat file is written through OpenEXR's core C API with libdeflate
//   (core_flat_writer.h: the C++ writer's zlib was the profile's largest single cost); multi-part
//   files through the C++ API.
// - Deep: deep scanline, ZIPS compression. Half channels are narrowed from float, Uint channels
//   written from DeepChannel::ids. `tidy` writes deepImageState = TIDY: the caller guarantees
//   sorted, non-overlapping samples (no attribute otherwise, which means "messy").
// - Multi-view: the multi-part convention of OpenEXR 2+: one part per view, named after the view
//   and carrying the `view` attribute ("left", "right"). (The `multiView` attribute belongs to the
//   older single-part convention, where channels carry view prefixes; it is not written into
//   multi-part files.) DeepExrReader reads either by ReadOptions::view.
// - write_rows blocks must cover the full data-window width and come top to bottom, each block
//   starting at the row after the previous one; finish() requires every row to have been written.
// - close() completes the file under its temporary name; finish() closes (if needed) and renames.
//   Between the two, patch_doubles() sets double attributes written as placeholders at open
//   (io/exr_header_patch.h: values known only once the pixels are written).
//   A job with several outputs closes them all before renaming any, so that a failure while
//   closing one (a full disk) leaves none of them behind.
// Errors: Error(path, what); OpenEXR exceptions translated. Not thread-safe (one writer, one
// thread; the flat writer codes chunks on its `threads`, OpenEXR's pool compresses the multi-part
// ones).
#pragma once

#include <OpenEXR/ImfForward.h>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "multirig/base/bounds.h"
#include "multirig/deep/deep_rows.h"
#include "multirig/deep/flat_image.h"
#include "multirig/io/header_camera.h"

namespace multirig {

struct ExrAttributes {
    /// Copy this header's non-structural attributes (owner, comments, chromaticities, camera
    /// matrices, framesPerSecond, ...). Skipped: channels, windows, compression, lineOrder, type,
    /// name, view, multiView, chunkCount, tiles, version, deepImageState, preview and the like.
    const Imf::Header* pass_on = nullptr;
    std::map<std::string, std::string> strings;  ///< string attributes, e.g. "multirig:version"
    std::map<std::string, double> numbers;       ///< double attributes
    /// The standard camera attributes (header_camera.h), over any pass_on copied; for a
    /// multi-part file, view_cameras[view name] of each part over `camera`.
    std::optional<ExrCamera> camera;
    std::map<std::string, ExrCamera> view_cameras;
    /// The camera of the part named `view` ("" for a single part): null when none.
    const ExrCamera* camera_of(const std::string& view) const;
};

/// Names of the header attributes that pass_on never copies (they describe the file's layout).
bool is_structural_attribute(const std::string& name);

/// One view (part) of a multi-view file.
struct ExrView {
    std::string name;   ///< the part's name and its `view` attribute
    Bounds data_window;
};

class ExrPartsWriter;  // shared machinery (exr_writer.cpp)

class CoreFlatWriter;  // core_flat_writer.h
class OutputFile;      // output_file.h

class FlatExrWriter {
public:
    /// `threads` (threads.h) code the ZIP chunks of each block of rows.
    FlatExrWriter(const std::string& path, Bounds display_window, Bounds data_window,
                  std::vector<ChannelSpec> channels, const ExrAttributes& attributes = {},
                  int threads = 1);
    ~FlatExrWriter();
    /// `block.data_window` spans the data window's columns and the next rows; its channels are
    /// found by name (every writer channel must be present).
    void write_rows(const FlatImage& block);
    void close();
    /// After close(): sets double attributes the header already has (exr_header_patch.h).
    void patch_doubles(const std::map<std::string, double>& numbers);
    void finish();

private:
    std::unique_ptr<OutputFile> out_;
    std::unique_ptr<CoreFlatWriter> w_;
};

/// Writes a whole flat image; the channels' spec.type (Half/Float) is written.
void write_flat_exr(const std::string& path, const FlatImage& image,
                    const ExrAttributes& attributes = {});

/// Two views, "left" and "right", in one multi-part flat file (parts named left/right with `view`).
class MultiViewExrWriter {
public:
    MultiViewExrWriter(const std::string& path, Bounds display_window, Bounds data_window,
                       std::vector<ChannelSpec> channels, const ExrAttributes& attributes = {});
    ~MultiViewExrWriter();
    /// Both blocks cover the same rows.
    void write_rows(const FlatImage& left, const FlatImage& right);
    void close();
    /// After close(): sets double attributes every part's header already has.
    void patch_doubles(const std::map<std::string, double>& numbers);
    void finish();

private:
    std::unique_ptr<ExrPartsWriter> w_;
};

void write_flat_exr_views(const std::string& path, const FlatImage& left, const FlatImage& right,
                          const ExrAttributes& attributes = {});

class DeepExrWriter {
public:
    /// Single-part deep scanline file.
    DeepExrWriter(const std::string& path, Bounds display_window, Bounds data_window,
                  std::vector<ChannelSpec> channels, const ExrAttributes& attributes = {},
                  bool tidy = false);
    /// Multi-part, one part per view (named after it, with the `view` attribute).
    DeepExrWriter(const std::string& path, Bounds display_window, std::vector<ExrView> views,
                  std::vector<ChannelSpec> channels, const ExrAttributes& attributes = {},
                  bool tidy = false);
    ~DeepExrWriter();
    /// `block.region` spans the part's data-window columns and its next rows; channels by name.
    void write_rows(const DeepRows& block, size_t part = 0);
    void close();
    /// After close(): sets double attributes every part's header already has.
    void patch_doubles(const std::map<std::string, double>& numbers);
    void finish();

private:
    std::unique_ptr<ExrPartsWriter> w_;
};

/// Writes a whole deep image; data window = rows.region.
void write_deep_exr(const std::string& path, const DeepRows& rows, Bounds display_window,
                    const ExrAttributes& attributes = {}, bool tidy = false);
/// Two views in one multi-part deep file; both must have the same channels.
void write_deep_exr_views(const std::string& path, const DeepRows& left, const DeepRows& right,
                          Bounds display_window, const ExrAttributes& attributes = {},
                          bool tidy = false);

}  // namespace multirig
