// The procedural deep renderer: analytic ray casting of a Scene from one camera of one rig.
//
// Rays (design.md 2, camera.h): pixel (i, j), sub-pixel offset (u, v) in [0, 1)^2, camera e of
// rig k: origin (e*b/2, 0, 0), direction (Rig::ray_slope(i+u), Camera::row_slope(j+v), 1). The
// direction's z is 1, so the ray parameter IS the planar depth z of the hit (the Z of design.md 2).
//
// Samples of one ray, front to back, until the first opaque (opacity 1) surface:
// - a surface (plane, or entry into a sphere/box) gives a point sample: Z = ZBack = z of the hit,
//   A = opacity, colour = texture colour * opacity (premultiplied);
// - a volume gives its extent along the ray, clipped by the opaque end: [Z, ZBack) with
//   A = 1 - exp(-density * (ZBack - Z)). Thickness is PLANAR depth (the z extent), not distance
//   along the ray, so that ZBack - Z is the thickness for the alpha: the OpenEXR rule for
//   splitting a volume sample, a' = 1 - (1-a)^x, holds exactly on it.
// - Nothing is emitted where a ray hits nothing (the sky): such pixels have zero samples and
//   flatten to alpha 0. Surfaces with opacity 0 emit nothing.
//
// Sub-pixel merging (the pixel's deep samples): each of `spp` jittered rays is traced; hits of
// the same surface object are merged into one point sample at the mean depth of the rays that
// hit it; volume extents of all rays are cut at a common set of depths (every volume entry/exit
// of every ray and every merged surface depth inside a volume) into volume samples. The samples
// are then visited in (Z, ZBack) order keeping each ray's transmittance T_r; a sample adds
// dA = mean_r(T_r * a_r) (and dC alike) and is written with A = dA / (1 - A_before),
// C = dC / (1 - A_before), so that plain front-to-back "over" of the pixel's samples gives
// exactly the mean of the rays' own composites (coverage-correct). A sample with nothing in front
// thus has A = coverage * opacity: an edge pixel 60% covered by an opaque surface gets A = 0.6,
// an interior pixel A = 1. Output is tidy by construction: sorted by (Z, ZBack), volume samples
// do not overlap each other, and no point sample lies strictly inside a volume sample.
// (Approximation: inside one pixel, the order of two objects is that of their mean depths.)
//
// Channels: R, G, B, A (half), Z (float), and ZBack (float) only when the scene has volumes.
// Determinism: the jitter of pixel (x, y) is seeded from (seed, x, y, eye, FNV-1a of rig name),
// so the output does not depend on the thread count or on the rows region it was rendered in.
// Thread safety: render_deep and trace_path only read the Scene; call them concurrently freely.
#pragma once

#include <Imath/ImathVec.h>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "multirig/base/bounds.h"
#include "multirig/deep/deep_rows.h"
#include "multirig/render/scene.h"
#include "multirig/stereo/camera.h"
#include "multirig/stereo/rig_config.h"

namespace multirig {

/// The largest jitter seed a user may give (`--seed`, render(seed=)): one rule for every caller.
inline constexpr long long kMaxSeed = 2147483647;

struct RenderOptions {
    int spp = 8;  ///< rays per pixel (>= 1)
    uint64_t seed = 0;   ///< 0..kMaxSeed (the CLI and Python check that one rule)
    bool jitter = true;  ///< false: rays at the centres of a regular grid (spp 1: pixel centre)
    int threads = 0;     ///< for parallel_rows: 0 = the CPU allowance, 1 = inline
    /// The rig's rendering volume (design.md 2, 6): a surface outside [near, far) is not hit, a
    /// ray whose near lies inside an opaque solid gets one sample of it at near (the cut face,
    /// A = 1), volume extents are cut at both planes. A semi-transparent solid is a shell whose
    /// one sample is its entry (scene.h): past its entry, nothing of it is left. Default: nothing
    /// clipped.
    ClipPlanes clip;
};

/// "WxH" (the --size of render and demo) -> width, height, whole numbers in [1, 65536];
/// Error(where, ...) otherwise.
void parse_image_size(const std::string& text, int& width, int& height, const std::string& where);
/// The camera at another resolution with the same framing: f and cx scaled by width/W, cy by
/// height/H (so with the same aspect ratio every scene point lands at the same relative image
/// position; with another aspect the vertical field of view changes). width, height >= 1.
Camera scale_camera(const Camera& camera, int width, int height);
/// The rig set at another resolution: camera as scale_camera, and every rig's HIT (pixels)
/// scaled by width/W, so that convergence distances and parallax in units of image width stay.
RigSet scale_rig_set(const RigSet& rigs, int width, int height);

/// The channel list render_deep produces for `scene`.
std::vector<ChannelSpec> deep_render_channels(const Scene& scene);

/// Renders the pixels of `region` (half-open, display-window coordinates; any block of rows and
/// columns, may extend outside the camera's frame) of camera `eye` of `rig`. sorted = true.
DeepRows render_deep(const Scene& scene, const Camera& camera, const Rig& rig, Eye eye,
                     Bounds region, const RenderOptions& options);

/// The sub-pixel offsets (u, v) in [0, 1)^2 used for pixel (x, y) (for tests and tools).
std::vector<Imath::V2d> subpixel_offsets(const Rig& rig, Eye eye, int x, int y,
                                         const RenderOptions& options);

/// One sample along a path (a ray or a polyline). Colour premultiplied; z and zback are planar
/// depths of the path's points; zback == z for surfaces, zback > z for volume pieces.
struct PathSample {
    int object = -1;  ///< index into Scene::objects (volume piece where volumes overlap: -1)
    double z = 0, zback = 0;
    float alpha = 0;
    Imath::V3f color{0.f};
    bool is_volume() const { return zback > z; }
};

struct Rgba {
    Imath::V3f color{0.f};  ///< premultiplied
    float alpha = 0;
};

/// Casts a path along `polyline` (points in camera space; each segment straight) against the
/// scene and returns its samples in path order, ending at the first opaque surface. Each segment
/// is [P_k, P_k+1) (a surface exactly at a joint counts once). With `infinite_tail`, the last
/// segment continues past its end point to infinity. Volume samples: one per contiguous piece
/// of a volume along the path, cut at the surface hits inside it; alpha from its z extent as for
/// straight rays (1 - exp(-density * dz)). With 2 points from a camera centre and
/// infinite_tail, this is exactly the ray render_deep casts (spp 1).
/// Samples are ordered by planar depth, so z must not decrease along the polyline (design.md 3's
/// curved rays satisfy it). A polyline with fewer than 2 points has no samples.
std::vector<PathSample> trace_path(const Scene& scene, std::span<const Imath::V3d> polyline,
                                   bool infinite_tail = false);

/// Front-to-back "over" of samples in the given order: C += (1-A)*c, A += (1-A)*a.
Rgba composite(std::span<const PathSample> samples);

}  // namespace multirig
