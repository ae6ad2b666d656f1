#include "multirig/engines/engine.h"

#include "multirig/base/error.h"
#include "multirig/engines/engine_march.h"
#include "multirig/engines/engine_quadtree.h"
#include "multirig/engines/engine_reference.h"
#include "multirig/engines/engine_splat.h"

namespace multirig {

Engine::~Engine() = default;

void Engine::slice_rays(const BlendGeometry& geometry, const SliceInputs& in,
                        const std::vector<char>& active, std::vector<std::vector<CastRayHit>>& work,
                        RayBlockSink& sink, EngineStats& stats) const {
    slice_hits(geometry, in, active, work, stats);
    sink.rays(0, int(work.size()), work.data());
}

const char* to_string(EngineKind k) {
    switch (k) {
        case EngineKind::Auto: return "auto";
        case EngineKind::Reference: return "reference";
        case EngineKind::March: return "march";
        case EngineKind::Quadtree: return "quadtree";
        case EngineKind::Splat: return "splat";
    }
    return "?";
}

EngineKind parse_engine_kind(const std::string& name, const std::string& where) {
    for (EngineKind k : {EngineKind::Auto, EngineKind::Reference, EngineKind::March,
                         EngineKind::Quadtree, EngineKind::Splat})
        if (name == to_string(k)) return k;
    throw Error(where, "unknown engine '" + name +
                           "' (expected auto, reference, march, quadtree or splat)");
}

std::unique_ptr<Engine> make_engine(EngineKind kind, const EngineOptions& options) {
    switch (kind) {
        case EngineKind::Reference: return std::make_unique<ReferenceEngine>();
        case EngineKind::March: return std::make_unique<MarchEngine>();
        case EngineKind::Quadtree: return std::make_unique<QuadtreeEngine>(options.quadtree_depth);
        case EngineKind::Auto:  // the measured rule (engine.h): splat for every slice
        case EngineKind::Splat: return std::make_unique<SplatEngine>();
    }
    throw Error("engine", "unknown engine kind");
}

}  // namespace multirig
