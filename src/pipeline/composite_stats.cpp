#include "multirig/pipeline/composite_stats.h"

namespace multirig {

void CompositeStats::add(const CompositeStats& o) {
    rays += o.rays;
    rays_opaque_before_blend += o.rays_opaque_before_blend;
    rays_blend_empty += o.rays_blend_empty;
    early_exits += o.early_exits;
    samples_composited += o.samples_composited;
    for (int k = 0; k < 2; ++k) hits_slot[k] += o.hits_slot[k];
    hits_reweighted += o.hits_reweighted;
    rays_unknown_at_blend_end += o.rays_unknown_at_blend_end;
    if (rays_lost_behind_blend.size() < o.rays_lost_behind_blend.size())
        rays_lost_behind_blend.resize(o.rays_lost_behind_blend.size(), 0);
    for (size_t m = 0; m < o.rays_lost_behind_blend.size(); ++m)
        rays_lost_behind_blend[m] += o.rays_lost_behind_blend[m];
    engine.add(o.engine);
    engine_seconds += o.engine_seconds;
    composite_seconds += o.composite_seconds;
}

nlohmann::json CompositeStats::to_json() const {
    auto ratio = [](double a, double b) { return b > 0 ? a / b : 0.0; };
    const uint64_t rest = rays - rays_opaque_before_blend;
    nlohmann::json j;
    j["threads"] = threads;
    j["rays"] = rays;
    j["rays_opaque_before_blend"] = rays_opaque_before_blend;
    j["fraction_opaque_before_blend"] = ratio(double(rays_opaque_before_blend), double(rays));
    j["rays_blend_empty"] = rays_blend_empty;
    j["fraction_blend_empty_of_rest"] = ratio(double(rays_blend_empty), double(rest));
    j["early_exits"] = early_exits;
    j["samples_composited"] = samples_composited;
    j["blend_hits"] = {{"slot0", hits_slot[0]},
                       {"slot1", hits_slot[1]},
                       {"reweighted", hits_reweighted},
                       {"rays_unknown_at_blend_end", rays_unknown_at_blend_end}};
    j["rays_lost_behind_blend"] = rays_lost_behind_blend;
    j["engine"] = {
        {"rays", engine.rays},
        {"intersection_tests", engine.intersection_tests},
        {"tests_per_ray_mean", ratio(double(engine.intersection_tests), double(engine.rays))},
        {"tests_per_ray_max", engine.max_tests_per_ray},
        {"deep_pixels_crossed", engine.deep_pixels_crossed},
        {"pixels_per_ray_mean", ratio(double(engine.deep_pixels_crossed), double(engine.rays))},
        {"pixels_per_ray_max", engine.max_pixels_per_ray},
        {"samples_tested", engine.samples_tested},
        {"hits", engine.hits},
        {"volume_hits", engine.volume_hits},
    };
    const QuadtreeStats& q = engine.quadtree;
    j["seconds"] = {{"engine", engine_seconds},
                    {"composite", composite_seconds},
                    {"quadtree_build", q.build_seconds}};
    j["quadtree"] = {{"trees", q.trees},
                     {"leaves", q.leaves},
                     {"empty_leaves", q.empty_leaves},
                     {"depth_histogram", q.depth_histogram}};
    return j;
}

}  // namespace multirig
