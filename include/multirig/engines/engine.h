// Engines: who finds the hits (DESIGN.md 4).
//
// An engine answers one question per blend interval, row (slice) and eye: for each ray
// i in [0, W) (s = i + 0.5), which samples or depth pieces of the blend's two rigs does the curve
// take (DESIGN.md 3.2). Weights, mixing and compositing are shared code after it (compositor.h).
//
// Every engine decides through BlendGeometry's shared functions (column_of for point samples,
// ray_crossings/column_crossings for volume cuts), so all engines return bit-identical hit lists;
// engine_equivalence_test checks it. Volume pieces: a volume sample [Z, ZBack) is clipped to
// [za, zb) and cut at the depths where ray s's curve changes column (the crossings of the whole
// interval, computed once per ray and side); a piece belongs to the column that column_of gives at
// the piece's depth midpoint. The midpoint (not the piece start) is used because a piece start is a
// crossing depth, where column_of may fall on either side within the root finder's tolerance.
//
// Thread safety: slice_hits is const and may be called concurrently from many threads.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "multirig/stereo/camera.h"
#include "multirig/blend/cast_ray_hit.h"
#include "multirig/deep/deep_rows.h"

namespace multirig {

class BlendGeometry;

/// One slice of one eye: the blend's two rig-eye images. Both cover row `row` and columns [0, W)
/// at least (pixels outside a file's data window are present with no samples), and every pixel is
/// sorted by (Z, ZBack) (DeepRows::sorted). Samples outside [0, W) are never taken.
struct SliceInputs {
    const DeepRows* near = nullptr;  ///< side 0: rig m, camera `eye`
    const DeepRows* far = nullptr;   ///< side 1: rig m+1, camera `eye`
    int row = 0;                     ///< absolute y
    Eye eye = Eye::Left;

    const DeepRows* side(int k) const { return k == 0 ? near : far; }
};

/// Work counted by engines (summed over rays; the paper's Results figures).
struct EngineStats {
    uint64_t rays = 0;                 ///< rays handed to the engine (active ones)
    uint64_t intersection_tests = 0;   ///< explicit curve/pixel-boundary tests (march: crossings)
    uint64_t max_tests_per_ray = 0;
    uint64_t deep_pixels_crossed = 0;  ///< (side, column) cells the curves pass through
    uint64_t max_pixels_per_ray = 0;
    uint64_t samples_tested = 0;       ///< samples whose depth/column was examined
    uint64_t hits = 0;                 ///< CastRayHits returned

    void add(const EngineStats& o);
    /// Records one ray's counts (updates totals and maxima).
    void add_ray(uint64_t tests, uint64_t pixels);
};

enum class EngineKind { Auto, Reference, March, Quadtree, Splat };

const char* to_string(EngineKind k);
/// "auto", "reference", "march", "quadtree", "splat"; anything else throws Error(where, ...).
EngineKind parse_engine_kind(const std::string& name, const std::string& where = "engine");

struct EngineOptions {
    int quadtree_depth = 7;  ///< max_depth of the quadtree engine (DESIGN.md 4.3)
};

class Engine {
public:
    virtual ~Engine();
    virtual const char* name() const = 0;

    /// hits.size() becomes W; hits[i] receives ray i's hits in canonical order (cleared first).
    /// active.size() == W; active[i] == 0 means ray i was opaque before za: it is skipped and
    /// nothing is counted for it (its hits[i] is left empty).
    virtual void slice_hits(const BlendGeometry& geometry, const SliceInputs& in,
                            const std::vector<char>& active,
                            std::vector<std::vector<CastRayHit>>& hits,
                            EngineStats& stats) const = 0;
};

/// Auto currently resolves to March (the fastest engine built so far; the rule will be revised by
/// measurement when the quadtree and splat engines land). Quadtree and Splat are not built yet.
std::unique_ptr<Engine> make_engine(EngineKind kind, const EngineOptions& options = {});
std::unique_ptr<Engine> make_reference_engine();  // engine_reference.cpp
std::unique_ptr<Engine> make_march_engine();      // engine_march.cpp

// ---- shared pieces of every engine's decision (all go through BlendGeometry) ----------------

/// The path of ray s of eye e through rig `side`'s columns, inside the blend [lo, hi) = [za, zb)
/// (for both sides and every shape: in mix mode a hit of weight 0 still attenuates its rig's
/// transmittance, so the hard shape's side_range is not used):
/// bounds = lo, the column crossings in (lo, hi) ascending, hi; segment j = [bounds[j],
/// bounds[j+1]) lies in column columns[j] (column_of at the segment's midpoint, which the
/// crossing contract makes the column of the whole open segment). Columns may be outside [0, W).
struct RayPath {
    std::vector<double> bounds;
    std::vector<int> columns;
    size_t segments() const { return columns.size(); }
    /// Crossings found (= explicit intersection tests of the march engine).
    size_t crossings() const { return bounds.size() < 2 ? 0 : bounds.size() - 2; }
};
void ray_path(const BlendGeometry& g, int side, Eye e, double s, RayPath& path);
/// The path of ray i from the path of ray 0 (s = 0.5): column_of(side, e, i + 0.5, z) =
/// i + column_of(side, e, 0.5, z) exactly and the crossings depend on frac(s) only
/// (BlendGeometry), so every ray of every row walks the same boundary depths, shifted by i
/// columns. Equal to ray_path(g, side, e, i + 0.5, path), at the cost of a copy; engines compute
/// ray 0's path once per slice and side.
void shifted_path(const RayPath& ray0, int i, RayPath& path);

/// True when ray s takes the point sample at depth z of column c (DESIGN.md 3.2): z inside the
/// side's range and column_of(side, e, s, z) == c.
bool takes_point(const BlendGeometry& g, int side, Eye e, double s, const RayPath& path, int c,
                 double z);

/// The hits of ray s on the volume sample [z, zback) (zback > z) of column c: the sample clipped
/// to the path's [lo, hi), cut at the path's bounds inside it; a piece whose column_of at its
/// midpoint equals c is a hit. Pieces that round to zero thickness in float are dropped. Appends
/// to `out`.
void take_volume(const BlendGeometry& g, int side, Eye e, double s, const RayPath& path, int c,
                 uint64_t sample, double z, double zback, std::vector<CastRayHit>& out);

/// Sorts into canonical order and removes duplicates.
void finish_hits(std::vector<CastRayHit>& hits);

/// The prologue of a slice: `hits` sized to W rays and cleared; false when no ray is active
/// (every ray opaque before za), so the engine has nothing to do.
bool begin_slice(const BlendGeometry& g, const std::vector<char>& active,
                 std::vector<std::vector<CastRayHit>>& hits);

}  // namespace multirig
