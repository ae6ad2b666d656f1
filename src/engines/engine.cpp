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

namespace {

template <class E>
std::unique_ptr<Engine> make_plain(const EngineOptions&) {
    return std::make_unique<E>();
}

std::unique_ptr<Engine> make_quadtree(const EngineOptions& options) {
    return std::make_unique<QuadtreeEngine>(options.quadtree_depth);
}

// `auto` is the measured rule (engine.h): splat for every slice.
constexpr EngineEntry kEngines[] = {
    {EngineKind::Auto, "auto", make_plain<SplatEngine>},
    {EngineKind::Reference, "reference", make_plain<ReferenceEngine>},
    {EngineKind::March, "march", make_plain<MarchEngine>},
    {EngineKind::Quadtree, "quadtree", make_quadtree},
    {EngineKind::Splat, "splat", make_plain<SplatEngine>},
};

const EngineEntry& entry(EngineKind kind) {
    for (const EngineEntry& e : kEngines)
        if (e.kind == kind) return e;
    throw Error("engine", "unknown engine kind");
}

}  // namespace

std::span<const EngineEntry> engine_registry() { return kEngines; }

std::string engine_names_text() {
    std::string text;
    const size_t n = std::size(kEngines);
    for (size_t k = 0; k < n; ++k)
        text += std::string(k == 0 ? "" : k + 1 == n ? " or " : ", ") + kEngines[k].name;
    return text;
}

const char* to_string(EngineKind k) { return entry(k).name; }

EngineKind parse_engine_kind(const std::string& name, const std::string& where) {
    for (const EngineEntry& e : kEngines)
        if (name == e.name) return e.kind;
    throw Error(where, "unknown engine '" + name + "' (expected " + engine_names_text() + ")");
}

std::unique_ptr<Engine> make_engine(EngineKind kind, const EngineOptions& options) {
    return entry(kind).make(options);
}

}  // namespace multirig
