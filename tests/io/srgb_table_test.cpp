// Srgb8Table (io/png_writer.h) gives srgb_encode_8bit's code for every float: checked on every
// float of [0, 1] at a stride, every float where a code begins, and the special values.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "multirig/io/png_writer.h"

namespace multirig {
namespace {

float float_of(uint32_t bits) {
    float f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
}

TEST(Srgb8Table, SameCodeAsTheCurveForEveryFloat) {
    const Srgb8Table& table = srgb_table();
    // Every 61st float of [0, 1], and every float of each stride where the code changes (the
    // curve only grows, so each change lies inside one such stride).
    constexpr uint32_t kStride = 61;
    int boundaries = 0;
    for (uint32_t bits = 0; bits < 0x3F800000u; bits += kStride) {
        const unsigned char lo = srgb_encode_8bit(float_of(bits));
        ASSERT_EQ(table(float_of(bits)), lo) << float_of(bits);
        if (srgb_encode_8bit(float_of(bits + kStride)) == lo) continue;
        ++boundaries;
        for (uint32_t b = bits; b <= bits + kStride; ++b)
            ASSERT_EQ(table(float_of(b)), srgb_encode_8bit(float_of(b))) << float_of(b);
    }
    EXPECT_EQ(boundaries, 255);
    for (const float v :
         {0.0f, -0.0f, -1.0f, 1.0f, 2.0f, std::numeric_limits<float>::infinity(),
          -std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN(),
          std::numeric_limits<float>::denorm_min()})
        EXPECT_EQ(table(v), srgb_encode_8bit(v)) << v;
}

}  // namespace
}  // namespace multirig
