// `multirig inspect`: what an OpenEXR file holds, as a compositor wants to see it before use.
//
// Per part: name, view, type (scanline/tiled, flat/deep), compression, channels and their types,
// display and data windows (reported in EXR's inclusive convention and as width x height),
// attributes (value as text where the type is simple). For deep parts also: total samples,
// samples per pixel (mean over the data window, max, histogram), depth range, point vs volume
// samples, pixels not sorted by (Z, ZBack), samples the reader's sanitising rules would fix
// (exr_reader.h). Deep parts are read in blocks of rows with DeepExrReader, so memory stays bounded
// by `max_memory` per block whatever the image height; a block that needs more is an Error.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "multirig/base/bounds.h"
#include "multirig/deep/deep_rows.h"

namespace multirig {

struct InspectedAttribute {
    std::string name;
    std::string type;   ///< OpenEXR type name, e.g. "string", "box2i", "v2f"
    std::string value;  ///< "" when the type has no simple text form
};

/// Samples in a depth range [z0, z1) (e.g. a blend interval: how dense a composite's blend is).
/// A point sample counts when z0 <= Z < z1, a volume sample when it overlaps: Z < z1, ZBack > z0.
struct DepthRangeCounts {
    double z0 = 0, z1 = 0;
    uint64_t point_samples = 0, volume_samples = 0;
};

struct DeepStatistics {
    uint64_t total_samples = 0;
    double mean_per_pixel = 0;  ///< over the data window's area
    uint32_t max_per_pixel = 0;
    /// samples in a pixel -> pixels (samples kept by the reader: NaN-Z samples are not counted here,
    /// but are in total_samples and nan_z)
    std::map<uint32_t, uint64_t> histogram;
    bool has_depth = false;
    double depth_min = 0, depth_max = 0;  ///< over Z (and ZBack) of finite samples
    uint64_t point_samples = 0;           ///< ZBack absent or == Z
    uint64_t volume_samples = 0;          ///< ZBack > Z
    uint64_t unsorted_pixels = 0;         ///< pixels not sorted by (Z, ZBack) in the file
    uint64_t nan_z = 0, alpha_out_of_range = 0, zback_before_z = 0;
    bool declared_sorted = false;         ///< deepImageState SORTED or TIDY
    std::optional<DepthRangeCounts> in_range;  ///< when inspect_exr was given a range
};

struct InspectedPart {
    int index = 0;
    std::string name;  ///< "" when the part has no name
    std::string view;  ///< "" when the part has no view attribute
    std::string type;  ///< "scanlineimage", "tiledimage", "deepscanline", "deeptile"
    bool deep = false, tiled = false;
    std::string compression;
    Bounds display_window, data_window;
    std::vector<ChannelSpec> channels;
    std::vector<std::string> multi_view;  ///< the multiView attribute (single-part multi-view)
    std::vector<InspectedAttribute> attributes;
    std::optional<DeepStatistics> deep_stats;
};

struct Inspection {
    std::string path;
    std::vector<std::string> views;  ///< from parts' view attributes or a multiView attribute
    std::vector<InspectedPart> parts;
};

/// Reads the file's headers and, for deep parts, all sample data in row blocks. Error(path, ...)
/// for a missing, non-OpenEXR or damaged file, or a block above `max_memory` bytes. With
/// `depth_range` = {z0, z1} (z0 < z1), deep parts also count the samples in [z0, z1).
Inspection inspect_exr(const std::string& path, size_t max_memory = size_t(4) << 30,
                       std::optional<std::array<double, 2>> depth_range = std::nullopt);
std::string to_text(const Inspection& inspection);
nlohmann::json to_json(const Inspection& inspection);

/// Parses "Z0,Z1" (two finite numbers, Z0 < Z1; e.g. "20,60"): the --depth-range of inspect.
/// Error(where, ...) when malformed.
std::array<double, 2> parse_depth_range(const std::string& text,
                                        const std::string& where = "--depth-range");

/// Parses a byte size: "4G", "512M", "64K", "1.5G", "1000" (bytes); K/M/G/T are powers of 1024,
/// an optional trailing "B"/"iB" is accepted. Error("--max-memory", ...) when malformed.
size_t parse_byte_size(const std::string& text, const std::string& where = "--max-memory");

}  // namespace multirig
