// Engines: who finds the hits (design.md 4).
//
// An engine answers one question per blend interval, row (slice) and eye: for each ray
// i in [0, W) (s = i + 0.5), which samples or depth pieces of the blend's two rigs does the curve
// take (design.md 3.2). Weights, mixing and compositing are shared code after it (compositor.h).
//
// Every engine takes every decision through the shared functions of slice_path.h (the column of a
// depth, the crossing depths, the point rule, the volume-piece cut), so all engines return
// bit-identical hit lists (engine_equivalence_test checks it); they differ only in how they find
// the candidate samples. Adding an engine: one class implementing slice_hits, one line in
// make_engine, one line in engine_equivalence_test's list.
//
// Thread safety: slice_hits and slice_rays are const and may be called concurrently from many
// threads; each call writes only its own `hits` (`work`), `sink` and `stats`.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "multirig/blend/cast_ray_hit.h"
#include "multirig/deep/deep_rows.h"
#include "multirig/engines/engine_stats.h"
#include "multirig/stereo/camera.h"

namespace multirig {

class BlendGeometry;
class SlicePath;

/// One slice of one eye: the blend's two rig-eye images. Both cover row `row` and columns [0, W)
/// at least (pixels outside a file's data window are present with no samples), and every pixel is
/// sorted by (Z, ZBack) (DeepRows::sorted). Samples outside [0, W) are never taken.
struct SliceInputs {
    const DeepRows* near = nullptr;  ///< side 0: rig m, camera `eye`
    const DeepRows* far = nullptr;   ///< side 1: rig m+1, camera `eye`
    int row = 0;                     ///< absolute y
    Eye eye = Eye::Left;
    /// The blend's tap paths of this eye (side 0, 1) when the caller keeps them (the compositor
    /// does, per blend and eye); when null, the engine builds them (SlicePaths).
    const SlicePath* paths[2] = {nullptr, nullptr};

    const DeepRows* side(int k) const { return k == 0 ? near : far; }
};

enum class EngineKind { Auto, Reference, March, Quadtree, Splat };

const char* to_string(EngineKind k);
/// A registry name (engine_registry); anything else throws Error(where, ...) listing them.
EngineKind parse_engine_kind(const std::string& name, const std::string& where = "engine");

/// The one limit of EngineOptions::quadtree_depth, for every front end (CLI, bench, Python).
constexpr int kQuadtreeDepthMax = 30;

struct EngineOptions {
    int quadtree_depth =
        7;  ///< max_depth of the quadtree engine (design.md 4.3), in [1, kQuadtreeDepthMax]
};

/// What Engine::slice_rays hands a slice's hits to, a block of consecutive rays at a time.
class RayBlockSink {
  public:
    /// hits[k] holds ray first + k's hits in canonical order, for k < count (empty for a ray that
    /// is not active), valid during the call only. Every active ray comes in exactly one block,
    /// blocks in increasing ray order without overlap; rays of a block with no active ray may
    /// be left out. The engine's per-thread state is in use during the call, so the sink must
    /// not call an engine, nor wait on parallel work (the thread could run another slice there).
    virtual void rays(int first, int count, const std::vector<CastRayHit>* hits) = 0;

  protected:
    ~RayBlockSink() = default;
};

class Engine {
  public:
    virtual ~Engine();
    /// The kind's name (to_string); `auto` builds a concrete engine and reports its name.
    virtual const char* name() const = 0;

    /// hits.size() becomes W; hits[i] receives ray i's hits in canonical order (cleared first).
    /// active.size() == W; active[i] == 0 means ray i was opaque before za: it is skipped and
    /// nothing is counted for it (its hits[i] is left empty). Counts are added to `stats`
    /// (the caller's, one per thread).
    virtual void slice_hits(const BlendGeometry& geometry, const SliceInputs& in,
                            const std::vector<char>& active,
                            std::vector<std::vector<CastRayHit>>& hits,
                            EngineStats& stats) const = 0;
    /// The hits of slice_hits, handed to `sink` a block of rays at a time, for a caller that is
    /// done with a ray's hits before it needs the next ray's (the compositor). `work` is the
    /// caller's buffer (its contents are unspecified afterwards); counts go to `stats` as in
    /// slice_hits. The default calls slice_hits and hands over one block; an engine that finds
    /// every ray's hits at once (splat) forms a block's lists only when the block is due, so
    /// that they are still in cache when they are read.
    virtual void slice_rays(const BlendGeometry& geometry, const SliceInputs& in,
                            const std::vector<char>& active,
                            std::vector<std::vector<CastRayHit>>& work, RayBlockSink& sink,
                            EngineStats& stats) const;
};

/// One engine of the registry: its kind, its name on the command line, in shot files and in
/// Python, and its factory.
struct EngineEntry {
    EngineKind kind;
    const char* name;
    std::unique_ptr<Engine> (*make)(const EngineOptions& options);
};
/// THE list of engines (as pbrt maps names to factories in one place): to_string,
/// parse_engine_kind, make_engine, the CLI's help and the tests' engine lists go through it.
std::span<const EngineEntry> engine_registry();
/// "auto, reference, march, quadtree or splat": the registry's names for messages and help.
std::string engine_names_text();

/// The one factory. `auto` (design.md 4.5) is the measured rule: the splat engine for every slice
/// (docs/engines.md gives the measurement: no input was found where another engine is faster);
/// hits are identical whichever engine runs, so the rule affects time only. A per-slice rule
/// (a cost model) would be an engine of its own that holds the candidates and picks in slice_hits
/// and slice_rays (both: a slice_rays left to the default loses the splat engine's blocks).
/// Throws Error for options out of range (quadtree_depth).
std::unique_ptr<Engine> make_engine(EngineKind kind, const EngineOptions& options = {});

}  // namespace multirig
