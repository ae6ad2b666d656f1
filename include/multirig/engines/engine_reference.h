// The reference engine (design.md 4.1): the oracle the other engines are compared with.
//
// For each ray and side it lists the candidate columns (the columns of the path's segments and of
// its boundary depths, design.md 3.2) and tests every sample of those deep pixels with the shared
// rules (slice_path.h): a point sample with take_point, a volume sample with take_volume. No
// binary search, no skipping: obvious and slow (cost ~ columns crossed x samples per pixel).
#pragma once

#include "multirig/engines/engine.h"

namespace multirig {

class ReferenceEngine final : public Engine {
public:
    const char* name() const override { return "reference"; }
    void slice_hits(const BlendGeometry& geometry, const SliceInputs& in,
                    const std::vector<char>& active, std::vector<std::vector<CastRayHit>>& hits,
                    EngineStats& stats) const override;
};

}  // namespace multirig
