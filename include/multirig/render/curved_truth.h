// The curved-ray ground truth (design.md 6): the shot's cast rays themselves, cast against the
// analytic scene, with no deep images in between. The error of a composite against this image is
// the project's quality figure (docs/quality.md).
//
// For output eye e and pixel (i, j), each of `spp` sub-pixel rays (u, v) (the offsets of the deep
// renderer for rig 0, eye e, pixel (i, j): subpixel_offsets, so edges get the same coverage
// statistics as the deep renders) follows the cast ray of design.md 3 for s = i + u in the slice
// plane of row coordinate y = j + v, which contains the baseline and has Y = row_slope(y) * z:
//   rig 0's straight ray from its camera centre (z = 0) to za_0, blend 0's curve (a polyline of
//   `points_per_blend` points uniform in t, from cast_ray_path), rig 1's straight ray, ...,
//   the last rig's ray from the last zb to infinity.
// The 3D polyline (X(z), Y(z), z) is traced by trace_path and composited front to back with "over".
// A hard shape's jump is not a segment: the path is cut there and traced in two pieces, so that
// nothing lying along the jump is seen.
//
// Weights: none. A perfect compositor shows each surface the curved ray meets once, with its own
// opacity; the blend weights of design.md 3.3 only decide how two *renders* of the same surface
// are mixed, and in the ground truth there is one scene, not two renders. So the truth's ground
// plane is opaque through the whole blend (what `mix` keeps and `paper` loses), and an object
// seen in only one rig's render (the frame edge) is here seen fully.
//
// Pixel values: the mean over the sub-pixel rays of each ray's composite (premultiplied RGB, A),
// the same coverage-correct average render_deep's merged samples flatten to. Z: the depth of the
// first visible (alpha > 0) surface: per object, the mean depth of the rays whose first visible
// sample is that object, and the nearest of these means (render_deep merges a surface's hits at
// their mean depth, so a composite's Z is comparable); +inf (kEmptyDepth) where no ray sees
// anything (as flatten() and the compositor's flat output).
//
// Polyline error: the chord of a blend curve between points t_k, t_k+1 deviates from the curve by
// about max|X''(t)| / (8 (points-1)^2); polyline_error_px measures it in pixels. By default the
// number of points is chosen per render so that it stays below 0.01 px (built-in rigs: about 20
// points at 2048 px width, fewer at smaller sizes); tracing cost grows with the points, so "many
// points" is a waste once the chord is a hundredth of a pixel from the curve.
//
// Thread safety: pure function of its arguments; parallel over rows (parallel_rows), results do not
// depend on the thread count.
#pragma once

#include <Imath/ImathVec.h>

#include <cstdint>
#include <vector>

#include "multirig/blend/blend_geometry.h"
#include "multirig/blend/blend_settings.h"
#include "multirig/base/bounds.h"
#include "multirig/stereo/camera.h"
#include "multirig/render/deep_renderer.h"
#include "multirig/deep/flat_image.h"
#include "multirig/render/scene.h"

namespace multirig {

struct CurvedRenderOptions {
    int spp = 8;          ///< sub-pixel rays per pixel (>= 1); use the deep renders' spp
    uint64_t seed = 0;    ///< jitter seed (the deep renders' seed gives their offsets for rig 0)
    bool jitter = true;   ///< false: regular grid (spp 1: the pixel centre)
    int threads = 0;      ///< 0: the CPU allowance (base/threads.h); 1: inline
    /// Polyline points per blend curve: >= 2, or 0 = automatic (auto_points_per_blend with
    /// max_polyline_error_px).
    int points_per_blend = 0;
    double max_polyline_error_px = 0.01;
    /// Accept disparity-inconsistent blends (the truth of such a shot is still well defined).
    bool allow_inconsistent = false;
};

/// The deep-renderer options whose sub-pixel offsets render_curved uses.
RenderOptions curved_render_options_as_render(const CurvedRenderOptions& options);

/// Samples along the whole cast ray of eye e at pixel coordinates (s, y) (s = column coordinate,
/// y = row coordinate, both continuous), front to back: trace_path on every piece of the ray, in
/// order. Consecutive pieces meet at a hard switch depth; the last ends on the last rig's ray
/// beyond every blend end and is continued to infinity (trace_path's infinite_tail).
/// `geometries[m]` joins rigs[m] and rigs[m+1].
std::vector<PathSample> trace_cast_ray(const Scene& scene, const Camera& camera,
                                       const std::vector<Rig>& rigs,
                                       const std::vector<BlendGeometry>& geometries, Eye e,
                                       double s, double y, int points_per_blend);

/// Largest distance in pixels (f * |dX| / z, measured at the midpoints between polyline points)
/// between blend curve `g` of ray s, eye e, and its polyline of `points` points.
double polyline_error_px(const BlendGeometry& g, Eye e, double s, int points);

/// The smallest number of polyline points per blend for which polyline_error_px stays below
/// `max_error_px` at five columns across the frame in both eyes (the error varies smoothly with
/// s), for every blend (hard blends need 2).
int auto_points_per_blend(const std::vector<BlendGeometry>& geometries, double max_error_px);

/// Renders the ground truth of `region` (half-open; display-window pixel coordinates) of eye e.
/// Returns a FlatImage with display window [0, W) x [0, H), data window `region` and channels
/// R, G, B, A, Z (all Float; colour premultiplied). The blends are checked with validate_blends
/// (Error as there; where = "blends"), so invalid shots are refused before any work.
FlatImage render_curved(const Scene& scene, const Camera& camera, const std::vector<Rig>& rigs,
                        const std::vector<BlendSettings>& blends, Eye eye, Bounds region,
                        const CurvedRenderOptions& options);

/// Mean absolute difference per pixel and channel over R, G, B, A (the quality figure), over the
/// pixels of `a` and `b`'s common data window. Colour channels are premultiplied. Channels are
/// found by name; a missing G or B counts as R. `b` may hold other channels (they are ignored).
struct ImageError {
    double mean_abs_rgba = 0;     ///< mean over pixels and the 4 channels
    double mean_abs_alpha = 0;    ///< A only
    double max_abs_rgba = 0;      ///< largest single difference
    double fraction_over_0_1 = 0; ///< pixels whose largest channel difference exceeds 0.1
    uint64_t pixels = 0;
};
ImageError compare_rgba(const FlatImage& a, const FlatImage& b);

}  // namespace multirig
