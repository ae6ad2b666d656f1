// The one rule for the channels of several deep images taken together (a rig eye's passes, the
// rigs of a composite): the union in order of first appearance, where a channel that is Half in
// one image and Float in another is Float, and one that is unsigned int (an id) in one and Half
// or Float in another is an error: no output could hold both.
#pragma once

#include <string>
#include <vector>

#include "multirig/deep/deep_rows.h"

namespace multirig {

/// Adds `c` to `channels` (the union so far) and returns its index there. Throws Error(where,
/// "channel N is uint here but float in <earlier>") on a uint / non-uint clash; `earlier` names
/// what the union came from ("an earlier pass", "an earlier input").
int add_to_channel_union(std::vector<ChannelSpec>& channels, const ChannelSpec& c,
                         const std::string& where, const std::string& earlier);

}  // namespace multirig
