#include "multirig/engines/engine_choice.h"

#include "multirig/engines/engine_quadtree.h"
#include "multirig/engines/engine_splat.h"

namespace multirig {

EngineKind auto_engine_choice() { return EngineKind::Splat; }

AutoEngine::AutoEngine(const EngineOptions& options) {
    chosen_ = auto_engine_choice() == EngineKind::Quadtree
                  ? make_quadtree_engine(options.quadtree_depth)
                  : make_splat_engine();
}

AutoEngine::~AutoEngine() = default;

const QuadtreeEngine* AutoEngine::quadtree() const {
    return dynamic_cast<const QuadtreeEngine*>(chosen_.get());
}

void AutoEngine::slice_hits(const BlendGeometry& geometry, const SliceInputs& in,
                            const std::vector<char>& active,
                            std::vector<std::vector<CastRayHit>>& hits, EngineStats& stats) const {
    chosen_->slice_hits(geometry, in, active, hits, stats);
}

std::unique_ptr<Engine> make_accelerated_engine(EngineKind kind, const EngineOptions& options) {
    switch (kind) {
        case EngineKind::Auto: return std::make_unique<AutoEngine>(options);
        case EngineKind::Quadtree: return make_quadtree_engine(options.quadtree_depth);
        case EngineKind::Splat: return make_splat_engine();
        default: return nullptr;
    }
}

}  // namespace multirig
