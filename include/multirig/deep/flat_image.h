// FlatImage: a flat (one value per pixel and channel) image or block of rows, as float.
//
// `data_window` is half-open (see bounds.h) and is the region the values cover; the display
// window is the image's frame. Values are stored per channel, row-major over the data window.
// Colour channels are premultiplied by A, as in EXR. `spec.type` is the type to write (Half or
// Float; Uint channels are not part of flat output).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "multirig/base/bounds.h"
#include "multirig/deep/deep_rows.h"

namespace multirig {

struct FlatChannel {
    ChannelSpec spec;
    std::vector<float> values;
};

struct FlatImage {
    Bounds display_window;
    Bounds data_window;
    std::vector<FlatChannel> channels;

    int find(std::string_view name) const;
    size_t index(int x, int y) const {
        return size_t(y - data_window.y0) * size_t(data_window.width()) +
               size_t(x - data_window.x0);
    }
    float& at(int channel, int x, int y) { return channels[size_t(channel)].values[index(x, y)]; }
    float at(int channel, int x, int y) const {
        return channels[size_t(channel)].values[index(x, y)];
    }
};

/// Makes a zero-filled flat image.
FlatImage make_flat_image(Bounds display_window, Bounds data_window,
                          const std::vector<ChannelSpec>& channels);

}  // namespace multirig
