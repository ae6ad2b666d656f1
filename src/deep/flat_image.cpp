#include "multirig/deep/flat_image.h"

namespace multirig {

int FlatImage::find(std::string_view name) const {
    for (size_t c = 0; c < channels.size(); ++c)
        if (channels[c].spec.name == name) return int(c);
    return -1;
}

FlatImage make_flat_image(Bounds display_window, Bounds data_window,
                          const std::vector<ChannelSpec>& channels) {
    FlatImage img;
    img.display_window = display_window;
    img.data_window = data_window;
    for (const auto& spec : channels)
        img.channels.push_back(FlatChannel{spec, std::vector<float>(data_window.area(), 0.0f)});
    return img;
}

}  // namespace multirig
