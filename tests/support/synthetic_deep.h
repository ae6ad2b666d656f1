// Random deep rows and rig setups for tests (engines, compositor, quadtree, splat).
//
// Everything is generated from a caller's std::mt19937_64 so a failing case is reproducible from
// its seed. Generated DeepRows are sorted by (Z, ZBack) within each pixel (rows.sorted == true),
// hold channels R, G, B (configurable), A, Z and (optionally) ZBack, premultiplied colour.
#pragma once

#include <functional>
#include <random>
#include <string>
#include <vector>

#include "multirig/blend/blend_settings.h"
#include "multirig/stereo/camera.h"
#include "multirig/deep/deep_rows.h"

namespace multirig::test {

/// A camera, rigs near to far and one blend per neighbouring pair, disparity-consistent
/// (validate_blends accepts it without warnings).
struct SyntheticScene {
    Camera camera;
    std::vector<Rig> rigs;
    std::vector<BlendSettings> blends;
    std::string to_string() const;
};

/// Random W, f, rigs (interaxial growing with the rig index, convergence behind), blend depths,
/// shape (linear / bezier / hard), tension, ratio and weight curve. `width` 0 = random in [16, 96].
SyntheticScene random_scene(std::mt19937_64& rng, int width = 0, int height = 4,
                            int rig_count = 2, AlphaMode alpha = AlphaMode::Mix);

/// One sample to write; colour has one value per colour channel (premultiplied).
struct SyntheticSample {
    float z = 0, zback = 0, alpha = 0;
    std::vector<float> colour;
};

/// Rows from a function filling each pixel's samples (any order; they are sorted by (Z, ZBack)).
/// Channels: `colours`, "A", "Z", and "ZBack" when with_zback (else zback is ignored).
DeepRows make_deep_rows(Bounds region, const std::vector<std::string>& colours, bool with_zback,
                        const std::function<void(int x, int y, std::vector<SyntheticSample>&)>& fill);

struct RandomDeepOptions {
    Bounds region;                 ///< may extend beyond [0, W): samples there must never be taken
    int data_x0 = INT32_MIN;       ///< columns [data_x0, data_x1) hold samples, others are empty
    int data_x1 = INT32_MAX;       ///< (an EXR data window narrower than the frame)
    double z_min = 1, z_max = 100;
    double mean_samples = 3;       ///< per pixel (Poisson)
    double volume_fraction = 0.3;  ///< fraction of volume samples (ZBack > Z)
    double max_thickness = 10;     ///< of volume samples
    std::vector<double> special_depths;  ///< depths hit on purpose (za, zb, ...), 10% of samples
    double opaque_fraction = 0.1;  ///< samples with alpha exactly 1
    bool tidy = false;             ///< true: non-overlapping; false: overlaps, coincident samples
    bool with_zback = true;
    std::vector<std::string> colours = {"R", "G", "B"};
};
DeepRows random_deep_rows(std::mt19937_64& rng, const RandomDeepOptions& options);

/// Rows for rig-eye inputs of `scene`: region [-3, W+3) x [y0, y1), depths spread over
/// [0.5 za_1, 1.5 zb_last] with the blend ends as special depths; `messy` as !tidy.
DeepRows random_scene_rows(std::mt19937_64& rng, const SyntheticScene& scene, int y0, int y1,
                           bool messy, double mean_samples = 3);

}  // namespace multirig::test
