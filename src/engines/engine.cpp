#include "multirig/engines/engine.h"

#include <algorithm>
#include <cassert>

#include "multirig/engines/engine_choice.h"
#include "multirig/base/error.h"

namespace multirig {

Engine::~Engine() = default;

void EngineStats::add(const EngineStats& o) {
    rays += o.rays;
    intersection_tests += o.intersection_tests;
    max_tests_per_ray = std::max(max_tests_per_ray, o.max_tests_per_ray);
    deep_pixels_crossed += o.deep_pixels_crossed;
    max_pixels_per_ray = std::max(max_pixels_per_ray, o.max_pixels_per_ray);
    samples_tested += o.samples_tested;
    hits += o.hits;
}

void EngineStats::add_ray(uint64_t tests, uint64_t pixels) {
    ++rays;
    intersection_tests += tests;
    max_tests_per_ray = std::max(max_tests_per_ray, tests);
    deep_pixels_crossed += pixels;
    max_pixels_per_ray = std::max(max_pixels_per_ray, pixels);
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
        case EngineKind::March: return make_march_engine();
        case EngineKind::Reference: return make_reference_engine();
        case EngineKind::Auto:
        case EngineKind::Quadtree:
        case EngineKind::Splat: return make_accelerated_engine(kind, options);  // engine_choice.h
    }
    throw Error("engine", "unknown engine kind");
}

}  // namespace multirig

#include "multirig/blend/blend_geometry.h"

namespace multirig {

void ray_path(const BlendGeometry& g, int side, Eye e, double s, RayPath& path) {
    // The whole interval for both sides, also for the hard shape (not side_range): a hit of
    // weight 0 still attenuates its rig's transmittance in mix mode (DESIGN.md 3.2, 3.3).
    const double lo = g.za(), hi = g.zb();
    path.bounds.clear();
    path.columns.clear();
    if (!(lo < hi)) return;
    g.column_crossings(side, e, s, lo, hi, path.bounds);
    // Hard shape: the column jumps at switch_depth() on both sides; make sure the bound is there
    // (blend's column_crossings of 0e26b60 omits it for side 0; harmless once it is returned).
    if (g.spec().shape == RayShape::Hard) {
        const double zs = g.switch_depth();
        auto it = std::lower_bound(path.bounds.begin(), path.bounds.end(), zs);
        if (zs > lo && zs < hi && (it == path.bounds.end() || *it != zs))
            path.bounds.insert(it, zs);
    }
    path.bounds.insert(path.bounds.begin(), lo);
    path.bounds.push_back(hi);
    for (size_t j = 0; j + 1 < path.bounds.size(); ++j)
        path.columns.push_back(
            g.column_of(side, e, s, 0.5 * (path.bounds[j] + path.bounds[j + 1])));
}

void shifted_path(const RayPath& ray0, int i, RayPath& path) {
    path.bounds = ray0.bounds;
    path.columns.resize(ray0.columns.size());
    for (size_t j = 0; j < ray0.columns.size(); ++j) path.columns[j] = ray0.columns[j] + i;
}

bool takes_point(const BlendGeometry& g, int side, Eye e, double s, const RayPath& path, int c,
                 double z) {
    if (path.bounds.empty() || !(z >= path.bounds.front() && z < path.bounds.back())) return false;
    return g.column_of(side, e, s, z) == c;
}

void take_volume(const BlendGeometry& g, int side, Eye e, double s, const RayPath& path, int c,
                 uint64_t sample, double z, double zback, std::vector<CastRayHit>& out) {
    if (path.bounds.empty()) return;
    const double lo = std::max(z, path.bounds.front());
    const double hi = std::min(zback, path.bounds.back());
    if (!(lo < hi)) return;
    // First bound strictly above lo.
    auto it = std::upper_bound(path.bounds.begin(), path.bounds.end(), lo);
    double p0 = lo;
    while (true) {
        const double p1 = (it != path.bounds.end() && *it < hi) ? *it : hi;
        if (p1 > p0) {
            const float f0 = float(p0), f1 = float(p1);
            if (f0 < f1 && g.column_of(side, e, s, 0.5 * (p0 + p1)) == c)
                out.push_back({int16_t(side), int32_t(c), sample, f0, f1});
        }
        if (p1 >= hi) break;
        p0 = p1;
        ++it;
    }
}

void finish_hits(std::vector<CastRayHit>& hits) {
    sort_canonical(hits);
    hits.erase(std::unique(hits.begin(), hits.end()), hits.end());
}

bool begin_slice(const BlendGeometry& g, const std::vector<char>& active,
                 std::vector<std::vector<CastRayHit>>& hits) {
    const int W = g.camera().width;
    assert(int(active.size()) == W);
    hits.resize(size_t(W));
    for (auto& h : hits) h.clear();
    return std::any_of(active.begin(), active.end(), [](char a) { return a != 0; });
}

}  // namespace multirig
