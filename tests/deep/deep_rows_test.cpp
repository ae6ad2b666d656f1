#include "multirig/deep/deep_rows.h"

#include <gtest/gtest.h>

namespace multirig {

TEST(DeepRows, BuilderLaysOutPixelsInRasterOrder) {
    DeepRowsBuilder b({10, 20, 13, 22}, {{"A", SampleType::Half}, {"Z", SampleType::Float},
                                          {"id", SampleType::Uint}, {"R", SampleType::Half}});
    // 3x2 pixels; pixel k gets k % 3 samples.
    for (int k = 0; k < 6; ++k) {
        for (int s = 0; s < k % 3; ++s) {
            size_t i = b.add_sample();
            b.set(1, i, float(10 * k + s));
            b.set_id(2, i, uint32_t(k));
        }
        b.end_pixel();
    }
    DeepRows rows = std::move(b).finish();
    EXPECT_EQ(rows.total_samples(), 0u + 1 + 2 + 0 + 1 + 2);
    EXPECT_EQ(rows.sample_count(10, 20), 0u);
    EXPECT_EQ(rows.sample_count(12, 20), 2u);
    EXPECT_EQ(rows.sample_count(11, 21), 1u);
    EXPECT_EQ(rows.first_sample(12, 21), 4u);
    EXPECT_FLOAT_EQ(rows.channels[1].values[rows.first_sample(12, 21) + 1], 51.0f);
    EXPECT_EQ(rows.channels[2].ids[rows.first_sample(12, 21)], 5u);
    EXPECT_EQ(rows.z_channel(), 1);
    EXPECT_EQ(rows.alpha_channel(), 0);
    EXPECT_EQ(rows.zback_channel(), -1);
    EXPECT_EQ(rows.colour_channels(), std::vector<int>{3});
}

}  // namespace multirig
