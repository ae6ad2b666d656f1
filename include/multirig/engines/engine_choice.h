// The `auto` engine (DESIGN.md 4.5): which engine finds the hits when the user does not say.
//
// The rule, settled by measurement (docs/engines.md, scripts/bench.sh): splat is chosen for every
// slice. On castle and fog at 2048x858 (the benchmark) splat is faster than quadtree and march on
// both the sparse and the dense blend, because its cost is one pass over the samples in the blend
// interval, while the others pay per ray for the path (march: the root-finding of the crossings;
// quadtree: the tree build plus the march inside non-empty leaves), and a ray-driven search can only
// touch at least the same samples. Hits are identical whichever engine runs, so the rule affects
// time only.
//
// Thread safety: as every engine, slice_hits is const and may be called concurrently.
#pragma once

#include <memory>

#include "multirig/engines/engine.h"

namespace multirig {

class QuadtreeEngine;

/// The engine `auto` resolves to (the rule above): EngineKind::Splat.
EngineKind auto_engine_choice();

class AutoEngine final : public Engine {
public:
    explicit AutoEngine(const EngineOptions& options = {});
    ~AutoEngine() override;
    const char* name() const override { return "auto"; }
    /// The engine the rule chose ("splat").
    const Engine& chosen() const { return *chosen_; }
    /// The quadtree engine when the rule chose it (its figures), else nullptr.
    const QuadtreeEngine* quadtree() const;
    void slice_hits(const BlendGeometry& geometry, const SliceInputs& in,
                    const std::vector<char>& active, std::vector<std::vector<CastRayHit>>& hits,
                    EngineStats& stats) const override;

private:
    std::unique_ptr<Engine> chosen_;
};

/// Builds the engine of `kind` for make_engine (engine.cpp): Auto -> AutoEngine, Quadtree ->
/// QuadtreeEngine(options.quadtree_depth), Splat -> SplatEngine; Reference/March are not built
/// here (nullptr).
std::unique_ptr<Engine> make_accelerated_engine(EngineKind kind, const EngineOptions& options);

}  // namespace multirig
