// The compositor: from the rigs' deep rows to the composited rows of both eyes (design.md 3, 3.5).
// The one entry point the pipeline uses.
//
// For output eye e, row y, column i (s = i + 0.5) the cast ray is, front to back:
//   front   rig 1's pixel (i, y), depths < za_1 (a volume sample straddling za_1 is split there);
//   blend m the hits of the blend curve (engine.h), weighted (hit_weight, view_weights.h: blend
//           weight x tap slot weight, renormalized over the views that know the depth) and mixed
//           by the blend's alpha mode (view_mix.h);
//   middle  rig m+1's pixel (i, y), depths in [zb_m, za_{m+1}) (volumes split at both ends);
//   back    the last rig's pixel (i, y), depths >= zb_last.
// With one rig and no blend it is the plain flatten of that rig. Everything is composited with
// "over", stopping at A >= 1 - 1e-6 (OverAccumulator); a ray opaque before za_m is not handed to
// blend m's engine. In compositor.cpp each row and eye runs these steps as named functions:
// composite_segment (front), then per blend the engine's slice_rays, which hands the rays' hits
// a block at a time to BlendRays, and per ray composite_ray_hits (each hit weighed by weigh_hit,
// mixed by IntervalMixer, each equivalent sample composited as soon as it is complete, the ray
// stopping once opaque; for flat output in mix mode the interval's totals are composited
// instead, design.md 3.3, with the same stop), then composite_segment (middle / back), then
// write_flat_row (and deep_row). A piece's split, colour and views, which do not
// depend on the ray, are computed once for the two rays that take it through their two tap slots
// (PieceMemos).
//
// Volume pieces (segments' clipped samples and engines' pieces) get alpha 1 - (1-a)^x and colour
// scaled by a'/a (x when a = 0), x = piece thickness / sample thickness (OpenEXR's rule).
//
// Outputs per eye: flat rows with every colour channel of any input (union; missing = 0), "A",
// "Z" (depth of the first composited sample with non-zero alpha; +inf (kEmptyDepth, as flatten()
// writes) when there is none) and, optionally, "parallax" (the composite's parallax at that depth:
// p_1 before za_1, p_c in a blend, p_{m+1} between and behind; 0 when there is no visible sample).
// With deep_output also the cast ray's composited samples as deep rows (weights applied, mix
// contributions as equivalent samples, each pixel stably sorted by (Z, ZBack)), which flatten with
// plain "over" to the flat rows.
// Mix mode gives hits with the same depth range one equivalent sample, so tidy inputs give tidy
// deep output except where volume pieces of the two rigs partly overlap inside a blend (fog seen
// by both rigs): those stay separate samples in compositing order (sorted, not tidy; the
// pipeline may pass them through make_tidy, which changes the flatten by OpenEXR's merge rule).
//
// Thread safety: a Compositor's settings, geometry and paths are immutable after construction;
// its one mutable part is a pool of per-row work buffers under its own mutex (results never
// depend on which buffers a row gets). composite_rows may be called concurrently. Rows are
// processed in parallel (parallel_rows); results do not depend on the thread count.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "multirig/blend/blend_geometry.h"
#include "multirig/blend/blend_settings.h"
#include "multirig/blend/shot_geometry.h"
#include "multirig/deep/deep_rows.h"
#include "multirig/deep/flat_image.h"
#include "multirig/engines/engine.h"
#include "multirig/engines/slice_path.h"
#include "multirig/pipeline/composite_stats.h"
#include "multirig/stereo/camera.h"

namespace multirig {

struct CompositorOptions {
    EngineKind engine = EngineKind::Auto;
    EngineOptions engine_options;     ///< the engine's own knobs (quadtree_depth), checked by it
    bool allow_inconsistent = false;  ///< warn instead of refusing a disparity-inconsistent blend
    bool deep_output = false;
    bool parallax_channel = false;
    int threads = 0;  ///< 0: the CPU allowance (base/threads.h); 1: inline
};

class Compositor {
  public:
    /// Validates with validate_blends (Error names "<where>blends[m]..."); builds one
    /// BlendGeometry per blend and the engine (make_engine throws for options out of range).
    Compositor(const Camera& camera, std::vector<Rig> rigs, std::vector<BlendSettings> blends,
               CompositorOptions options, const std::string& where = "");
    ~Compositor();
    Compositor(Compositor&&) noexcept;
    Compositor& operator=(Compositor&&) noexcept;

    /// Warnings of construction (inconsistent blends allowed by allow_inconsistent).
    const std::vector<std::string>& warnings() const { return warnings_; }
    /// The camera, the rigs and every blend's geometry (parallax_at: the `parallax` channel).
    const ShotGeometry& shot_geometry() const { return shot_; }
    const Camera& camera() const { return shot_.camera(); }
    const std::vector<Rig>& rigs() const { return shot_.rigs(); }
    const std::vector<BlendSettings>& blends() const { return shot_.blends(); }
    const BlendGeometry& geometry(int blend) const { return shot_.geometry(blend); }
    /// The tap path of blend `blend`, eye e, side (the same for every row).
    const SlicePath& path(int blend, Eye e, int side) const {
        return paths_[path_index(blend, e, side)];
    }
    /// What a volume piece that fills a segment of path(blend, e, side) (most of a dense blend's
    /// pieces) takes from the segment alone: BlendGeometry::taps_both at its middle and
    /// BlendGeometry::blend_u at its two ends (the segment's bounds as floats, as hits have them).
    struct SegmentViews {
        std::array<BlendGeometry::Taps, 2> taps;
        double u0 = 0.0, u1 = 0.0;
    };
    const std::vector<SegmentViews>& segment_views(int blend, Eye e, int side) const {
        return segment_views_[path_index(blend, e, side)];
    }
    const Engine& engine() const { return *engine_; }
    const CompositorOptions& options() const { return options_; }

    /// inputs[k][eye_index(e)]: rig k, camera e. Flat output channels: the union of the inputs'
    /// colour channels in order of first appearance (rig 0 left, rig 0 right, rig 1 left, ...),
    /// Float when any input has it as Float, else Half; then "A" (likewise), "Z" (Float) and,
    /// with parallax_channel, "parallax" (Float). Throws Error when an input lacks Z or A.
    std::vector<ChannelSpec> output_channels(
        const std::vector<std::array<const DeepRows*, 2>>& inputs) const;
    /// Deep output channels: the same colour channels and "A", then "Z", "ZBack" (Float) and the
    /// union of the inputs' unsigned-int channels (ids, copied from each sample's source).
    std::vector<ChannelSpec> deep_output_channels(
        const std::vector<std::array<const DeepRows*, 2>>& inputs) const;
    /// One message when some input has unsigned-int channels (dropped from flat output).
    std::vector<std::string> channel_warnings(
        const std::vector<std::array<const DeepRows*, 2>>& inputs) const;

    /// What the stereo QC reads of a ray (design.md 11): the first sample that takes the ray's
    /// alpha to 0.5 (OverAccumulator::half_z; a ray that never gets there has none).
    static constexpr float kNotVisible = std::numeric_limits<float>::quiet_NaN();
    /// visible_source of rig k's straight segment (k = 0 in front of the first blend, k = m+1
    /// between blend m and the next, or behind the last).
    static int segment_source(int rig) { return 2 * rig; }
    /// visible_source of blend m.
    static int blend_source(int blend) { return 2 * blend + 1; }
    /// At most this many rigs (their sources fit visible_source's type).
    static constexpr size_t kMaxRigs = 1000;

    struct EyeRows {
        FlatImage flat;  ///< data_window = [0,W) x [y0,y1), display window [0,W) x [0,H)
        std::optional<DeepRows> deep;  ///< when deep_output: region [0,W) x [y0,y1), sorted
        /// Per pixel of flat's data window, row-major, always computed (whether or not the
        /// `parallax` channel is written): the composite's parallax (px, the channel's curve:
        /// p_1 before za_1, p_c in a blend, p_{m+1} behind it) at the depth of the first sample
        /// that takes the ray's alpha to 0.5, that depth (scene units), and the stage it came
        /// from (segment_source, blend_source). kNotVisible / -1 where alpha never reaches 0.5.
        /// (The `parallax` channel is at Z, the first sample with non-zero alpha: the same
        /// wherever that sample is opaque enough on its own.)
        std::vector<float> visible_parallax, visible_depth;
        std::vector<int16_t> visible_source;
    };

    /// Composites rows [y0, y1) of both eyes into out[eye_index(e)]. inputs.size() ==
    /// rigs().size(); every input covers [0, W) x [y0, y1) at least and is sorted (Error
    /// otherwise). Stats are added to `stats`.
    void composite_rows(const std::vector<std::array<const DeepRows*, 2>>& inputs, int y0, int y1,
                        std::array<EyeRows, 2>& out, CompositeStats& stats) const;

  private:
    static size_t path_index(int blend, Eye e, int side) {
        return size_t(blend) * 4 + size_t(eye_index(e)) * 2 + size_t(side);
    }

    ShotGeometry shot_;  // never changed after construction: paths_ point into its blends
    CompositorOptions options_;
    std::vector<std::string> warnings_;
    std::vector<SlicePath> paths_;
    std::vector<std::vector<SegmentViews>> segment_views_;  // as paths_
    std::unique_ptr<Engine> engine_;
    // The per-row work buffers of finished row tasks, for the next ones (one set per concurrent
    // task; allocating them per row was 3% of a dense frame). Guarded by its own mutex.
    struct WorkPool;
    std::unique_ptr<WorkPool> work_pool_;
};

}  // namespace multirig
