#include "multirig/pipeline/frame_pattern.h"

#include <gtest/gtest.h>

#include "multirig/base/error.h"

namespace multirig {

TEST(FramePattern, ExpandsHashesAndPrintf) {
    EXPECT_EQ(expand_frame("renders/fg.left.####.exr", 1001), "renders/fg.left.1001.exr");
    EXPECT_EQ(expand_frame("fg.####.exr", 7), "fg.0007.exr");
    EXPECT_EQ(expand_frame("fg.%04d.exr", 42), "fg.0042.exr");
    EXPECT_EQ(expand_frame("fg.%d.exr", 42), "fg.42.exr");
    EXPECT_EQ(expand_frame("fg.##.exr", 12345), "fg.12345.exr");
    EXPECT_EQ(expand_frame("fg.####.exr", -3), "fg.-0003.exr");
    EXPECT_EQ(expand_frame("fg.exr", 1001), "fg.exr");
    EXPECT_TRUE(has_frame_pattern("a.#.exr"));
    EXPECT_TRUE(has_frame_pattern("a.%04d.exr"));
    EXPECT_FALSE(has_frame_pattern("a.exr"));
}

TEST(FramePattern, ParsesRanges) {
    EXPECT_EQ(parse_frame_range("1001-1004", "--frames"), (std::vector<int>{1001, 1002, 1003, 1004}));
    EXPECT_EQ(parse_frame_range("12", "--frames"), (std::vector<int>{12}));
    EXPECT_EQ(parse_frame_range("1-9x4", "--frames"), (std::vector<int>{1, 5, 9}));
    EXPECT_THROW(parse_frame_range("10-1", "--frames"), Error);
    EXPECT_THROW(parse_frame_range("abc", "--frames"), Error);
    EXPECT_THROW(parse_frame_range("1-5x0", "--frames"), Error);
    try {
        parse_frame_range("1..5", "--frames");
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()), "--frames: '1..5' is not a frame range (A, A-B or A-BxSTEP)");
    }
}

}  // namespace multirig
