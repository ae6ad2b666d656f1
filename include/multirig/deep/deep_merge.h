// Merging deep images (render passes of one camera) into one tidy deep image.
//
// OpenEXR's "merge" is concatenating the sample lists of each pixel; multirig then makes the
// result tidy (deep_sample_rules.h), so that coincident samples of different passes are merged
// with the document's formula and volumes are split where other passes' samples begin or end.
#pragma once

#include <span>

#include "multirig/deep/deep_rows.h"

namespace multirig {

/// Merges several deep row blocks (passes) into one tidy block.
/// - Channels: the union, in order of first appearance (first pass first). A channel that is
///   half in one pass and float in another becomes float. A channel that is uint in one pass and
///   half/float in another is an Error.
/// - A pass missing a channel contributes 0 for it (colour, A, ids), except ZBack, which is its
///   Z (point samples).
/// - Region: the union of the passes' regions; pixels outside a pass contribute nothing.
/// - Ids (uint channels): a merged sample keeps the id of its first piece in (depth, pass)
///   order; a sample from a pass without that channel has id 0.
/// Every pass needs a Z channel (Error otherwise, where = "pass <k>"). Parallel over rows;
/// the result does not depend on the thread count. Null pointers are not allowed.
DeepRows merge_passes(std::span<const DeepRows* const> passes, int threads = 0);

/// Just the concatenation (OpenEXR's "merge"), untidy: each pixel holds pass 0's samples, then
/// pass 1's, ... Same channel and region rules as merge_passes.
DeepRows concatenate_passes(std::span<const DeepRows* const> passes, int threads = 0);

}  // namespace multirig
