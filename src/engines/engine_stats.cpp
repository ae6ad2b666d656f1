#include "multirig/engines/engine_stats.h"

#include <algorithm>

namespace multirig {

void QuadtreeStats::add(const QuadtreeStats& o) {
    trees += o.trees;
    leaves += o.leaves;
    empty_leaves += o.empty_leaves;
    if (depth_histogram.size() < o.depth_histogram.size())
        depth_histogram.resize(o.depth_histogram.size(), 0);
    for (size_t d = 0; d < o.depth_histogram.size(); ++d) depth_histogram[d] += o.depth_histogram[d];
    build_seconds += o.build_seconds;
}

void EngineStats::add(const EngineStats& o) {
    rays += o.rays;
    intersection_tests += o.intersection_tests;
    max_tests_per_ray = std::max(max_tests_per_ray, o.max_tests_per_ray);
    deep_pixels_crossed += o.deep_pixels_crossed;
    max_pixels_per_ray = std::max(max_pixels_per_ray, o.max_pixels_per_ray);
    samples_tested += o.samples_tested;
    hits += o.hits;
    volume_hits += o.volume_hits;
    quadtree.add(o.quadtree);
}

void EngineStats::add_ray(uint64_t tests, uint64_t pixels) {
    ++rays;
    intersection_tests += tests;
    max_tests_per_ray = std::max(max_tests_per_ray, tests);
    deep_pixels_crossed += pixels;
    max_pixels_per_ray = std::max(max_pixels_per_ray, pixels);
}

}  // namespace multirig
