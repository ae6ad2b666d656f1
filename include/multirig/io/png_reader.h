// Reading 8-bit PNG images (libpng's simplified API): the previews `multirig composite` writes,
// read back for the shot report's thumbnails and by tests that check screenshots.
//
// Any PNG (grey, palette, 16-bit, with or without alpha) comes back as 8-bit RGBA, rows top to
// bottom, colour as stored (sRGB-encoded for the previews; not linearised here).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace multirig {

struct Rgba8Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgba;  ///< width * height * 4 bytes, row-major, top row first

    const uint8_t* pixel(int x, int y) const {
        return &rgba[(size_t(y) * size_t(width) + size_t(x)) * 4];
    }
};

/// Reads `path`. Error(path, ...) when it is not a readable PNG or has more than `max_pixels`
/// pixels (checked on the header, before the pixels are allocated).
Rgba8Image read_png(const std::string& path, uint64_t max_pixels = uint64_t(1) << 28);

}  // namespace multirig
