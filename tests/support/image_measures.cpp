#include "support/image_measures.h"

#include <cmath>

namespace multirig::test {

double alpha_centroid_x(const FlatImage& img) {
    const int a = img.find("A");
    double sw = 0, sx = 0;
    for (int y = img.data_window.y0; y < img.data_window.y1; ++y)
        for (int x = img.data_window.x0; x < img.data_window.x1; ++x) {
            const double w = img.at(a, x, y);
            sw += w;
            sx += w * (x + 0.5);
        }
    return sw > 0 ? sx / sw : NAN;
}

}  // namespace multirig::test
