// Parallax analysis of blend intervals and cast-ray polylines (for `multirig analyze`, its SVG
// top view, and the ground-truth renderer that casts the curved rays against a scene).
//
// Units: z and X in scene units, parallax in pixels (x_R - x_L, design.md 2).
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "multirig/blend/blend_geometry.h"
#include "multirig/blend/shot_geometry.h"

namespace multirig {

struct ParallaxCurve {
    /// `samples` depths uniformly spaced over [za, zb] (both ends included) and the parallaxes of
    /// the near rig, the far rig and the composite there.
    std::vector<double> z, p_near, p_far, p_composite;
    /// True when p_c never decreases over [za, zb] (a depth reversal otherwise).
    bool monotone = true;
    /// Depth ranges [z_from, z_to] where p_c decreases, from the exact extrema of p_c (not from the
    /// samples). Hard shape: a drop at the switch depth is reported as (mid, mid).
    std::vector<std::pair<double, double>> reversals;
    /// |dp_c/dz - dp_m/dz| at za (from inside the interval), |dp_c/dz - dp_{m+1}/dz| at zb,
    /// pixels per scene unit: 0 for bezier (C1), > 0 for linear (the seams of paper Figure 6).
    double slope_jump_start = 0, slope_jump_end = 0;
    /// Hard shape: p_far(mid) - p_near(mid), the parallax jump at the switch; 0 otherwise.
    double value_jump = 0;
    /// Parallax at the interval's ends: p_near(za) and p_far(zb) (consistent iff first < second).
    double p_start = 0, p_end = 0;
};

/// samples >= 2.
ParallaxCurve analyze_blend(const BlendGeometry& geometry, int samples = 512);

/// A shot's blends analysed: its geometry, each blend's curve, each rig's clipping planes.
struct ShotAnalysis {
    ShotGeometry geometry;
    std::vector<ParallaxCurve> curves;  ///< [m]: analyze_blend(geometry.geometry(m))
    /// Each rig's clipping planes from the blends (clip_planes_of_blends, design.md 2).
    std::vector<ClipPlanes> planes;
};

/// `blends` must be valid for `rigs` (validate_blends; analyze reports inconsistent blends
/// rather than refusing them).
ShotAnalysis analyze_shot(const Camera& camera, const std::vector<Rig>& rigs,
                          const std::vector<BlendSettings>& blends, int samples = 512);

/// (X, z) points of ray s of eye e across the blend interval, at t = j / (points - 1),
/// j = 0..points-1 (points >= 2). Hard: the straight pieces, with both points at the switch.
std::vector<std::array<double, 2>> cast_ray_polyline(const BlendGeometry& geometry, Eye e, double s,
                                                     int points);

/// The whole cast ray of eye e, pixel coordinate s, clipped to depths [z_min, z_max], as (X, z)
/// points in ascending z: rig 0's straight ray up to za_0, blend 0's curve (points_per_blend
/// points uniformly in t, plus the exact clip points), rig 1's straight ray up to za_1, ... and
/// the last rig's ray to z_max. Straight pieces contribute only their end points; a hard switch
/// contributes two points at the same z. `blends[m]` must join rigs[m] and rigs[m+1] of `camera`.
std::vector<std::array<double, 2>> cast_ray_path(const Camera& camera, const std::vector<Rig>& rigs,
                                                 const std::vector<BlendGeometry>& blends, Eye e,
                                                 double s, double z_min, double z_max,
                                                 int points_per_blend);

}  // namespace multirig
