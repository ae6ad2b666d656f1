// The geometry of a whole shot: its camera, its rigs front to back, and one BlendGeometry per
// blend (design.md 3), built once and shared by whoever needs the composite's parallax: the
// compositor, analyze, the curved-ray truth, stereo QC and tune.
//
// Depths split into segments: rig 0 alone before blend 0's start, blend m over [za_m, zb_m),
// rig m+1 alone from zb_m to the next blend's start, the last rig behind the last blend.
//
// Immutable after construction and thread-safe to read; moving keeps geometry(m)'s address (the
// blends live on the heap), which the compositor's slice paths rely on.
#pragma once

#include <vector>

#include "multirig/blend/blend_geometry.h"
#include "multirig/blend/blend_settings.h"
#include "multirig/stereo/camera.h"

namespace multirig {

class ShotGeometry {
  public:
    ShotGeometry() = default;
    /// `blends` must be valid for `rigs` (validate_blends): blends.size() == rigs.size() - 1, or
    /// no blend; asserted, not reported.
    ShotGeometry(const Camera& camera, std::vector<Rig> rigs, std::vector<BlendSettings> blends);

    const Camera& camera() const { return camera_; }
    const std::vector<Rig>& rigs() const { return rigs_; }
    const std::vector<BlendSettings>& blends() const { return blends_; }
    const BlendGeometry& geometry(int blend) const { return geometries_[size_t(blend)]; }
    const std::vector<BlendGeometry>& geometries() const { return geometries_; }

    /// The blend whose interval holds planar depth z, else -1 (a rig's own segment).
    int blend_at(double z) const;
    /// The rig whose own segment holds z, else -1 (z lies in a blend).
    int rig_at(double z) const;
    /// The composite's parallax at z (px): p_0 before blend 0, p_c(z) of blend m over
    /// [za_m, zb_m), p_{m+1} from zb_m on (design.md 3.5: the `parallax` channel's values).
    double parallax_at(double z) const;

  private:
    // The first blend that ends beyond z, else blends().size().
    size_t next_blend_end(double z) const;

    Camera camera_;
    std::vector<Rig> rigs_;
    std::vector<BlendSettings> blends_;
    std::vector<BlendGeometry> geometries_;
};

}  // namespace multirig
