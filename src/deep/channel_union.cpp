#include "multirig/deep/channel_union.h"

#include "multirig/base/error.h"

namespace multirig {

int add_to_channel_union(std::vector<ChannelSpec>& channels, const ChannelSpec& c,
                         const std::string& where, const std::string& earlier) {
    for (size_t i = 0; i < channels.size(); ++i) {
        ChannelSpec& have = channels[i];
        if (have.name != c.name) continue;
        if ((have.type == SampleType::Uint) != (c.type == SampleType::Uint))
            throw Error(where, "channel " + c.name + " is " + to_string(c.type) + " here but " +
                                   to_string(have.type) + " in " + earlier);
        if (have.type != c.type) have.type = SampleType::Float;  // half + float
        return int(i);
    }
    channels.push_back(c);
    return int(channels.size() - 1);
}

}  // namespace multirig
