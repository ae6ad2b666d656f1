#include "multirig/deep/deep_rows.h"

#include <cassert>

namespace multirig {

const char* to_string(SampleType t) {
    switch (t) {
        case SampleType::Uint: return "uint";
        case SampleType::Half: return "half";
        case SampleType::Float: return "float";
    }
    return "?";
}

int DeepRows::find(std::string_view name) const {
    for (size_t c = 0; c < channels.size(); ++c)
        if (channels[c].spec.name == name) return int(c);
    return -1;
}

std::vector<int> DeepRows::colour_channels() const {
    std::vector<int> out;
    for (size_t c = 0; c < channels.size(); ++c) {
        const auto& s = channels[c].spec;
        if (s.type == SampleType::Uint || s.name == "Z" || s.name == "ZBack" || s.name == "A")
            continue;
        out.push_back(int(c));
    }
    return out;
}

std::vector<ChannelSpec> DeepRows::specs() const {
    std::vector<ChannelSpec> out;
    for (const auto& c : channels) out.push_back(c.spec);
    return out;
}

DeepRowsBuilder::DeepRowsBuilder(Bounds region, std::vector<ChannelSpec> channels) {
    rows_.region = region;
    rows_.offsets.reserve(region.area() + 1);
    for (auto& spec : channels) rows_.channels.push_back(DeepChannel{std::move(spec), {}, {}});
}

size_t DeepRowsBuilder::add_sample() {
    size_t s = 0;
    for (auto& c : rows_.channels) {
        if (c.is_uint()) {
            s = c.ids.size();
            c.ids.push_back(0);
        } else {
            s = c.values.size();
            c.values.push_back(0.0f);
        }
    }
    return s;
}

void DeepRowsBuilder::set(int channel, size_t sample, float value) {
    auto& c = rows_.channels[size_t(channel)];
    if (c.is_uint())
        c.ids[sample] = uint32_t(value);
    else
        c.values[sample] = value;
}

void DeepRowsBuilder::set_id(int channel, size_t sample, uint32_t value) {
    auto& c = rows_.channels[size_t(channel)];
    if (c.is_uint())
        c.ids[sample] = value;
    else
        c.values[sample] = float(value);
}

void DeepRowsBuilder::end_pixel() {
    assert(rows_.offsets.size() <= rows_.region.area());
    uint64_t n = rows_.channels.empty() ? rows_.offsets.back()
                 : rows_.channels[0].is_uint() ? rows_.channels[0].ids.size()
                                               : rows_.channels[0].values.size();
    rows_.offsets.push_back(n);
}

DeepRows DeepRowsBuilder::finish() && {
    assert(rows_.offsets.size() == rows_.region.area() + 1);
    return std::move(rows_);
}

}  // namespace multirig
