// Measures of flat images shared by the geometry tests.
#pragma once

#include "multirig/deep/flat_image.h"

namespace multirig::test {

/// The alpha-weighted mean x of pixel centres over the data window (pixels), NaN where the image
/// has no alpha: where an object alone on an empty background appears, to a fraction of a pixel.
double alpha_centroid_x(const FlatImage& img);

}  // namespace multirig::test
