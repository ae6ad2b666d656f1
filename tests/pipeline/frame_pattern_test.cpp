#include "multirig/pipeline/frame_pattern.h"

#include <gtest/gtest.h>

#include <climits>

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

TEST(FramePattern, FindsTheFrameOfAName) {
    const FramePattern hashes = *split_frame_pattern("renders/fg.left.####.exr");
    EXPECT_EQ(frame_of_name(hashes, "renders/fg.left.1001.exr"), 1001);
    EXPECT_EQ(frame_of_name(hashes, "renders/fg.left.0007.exr"), 7);
    EXPECT_EQ(frame_of_name(hashes, "renders/fg.left.12345.exr"), 12345);  // wider than the run
    EXPECT_EQ(frame_of_name(hashes, "renders/fg.left.-0003.exr"), -3);
    EXPECT_EQ(frame_of_name(hashes, "renders/fg.left.007.exr"), std::nullopt);    // not its padding
    EXPECT_EQ(frame_of_name(hashes, "renders/fg.left.01001.exr"), std::nullopt);  // nor this
    EXPECT_EQ(frame_of_name(hashes, "renders/fg.left..exr"), std::nullopt);
    EXPECT_EQ(frame_of_name(hashes, "renders/fg.left.10a1.exr"), std::nullopt);
    EXPECT_EQ(frame_of_name(hashes, "renders/bg.left.1001.exr"), std::nullopt);
    EXPECT_EQ(frame_of_name(hashes, "renders/fg.left.99999999999.exr"), std::nullopt);  // no int
    const FramePattern plain = *split_frame_pattern("fg.%d.exr");
    EXPECT_EQ(frame_of_name(plain, "fg.42.exr"), 42);
    EXPECT_EQ(frame_of_name(plain, "fg.042.exr"), std::nullopt);
    EXPECT_EQ(split_frame_pattern("fg.exr"), std::nullopt);
    EXPECT_EQ(expand_frame(*split_frame_pattern("fg.%04d.exr"), 42), "fg.0042.exr");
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

// Found by fuzz/frame_pattern_fuzzer.cpp: "%04294967296d" threw std::out_of_range from stoi, and
// "%0999999999d" built a gigabyte file name.
TEST(FramePattern, RefusesPaddingWiderThanTheLimit) {
    const std::string widest = "f." + std::string(kMaxFramePadding, '#') + ".exr";
    EXPECT_EQ(expand_frame(widest, 42), "f." + std::string(kMaxFramePadding - 2, '0') + "42.exr");
    EXPECT_EQ(expand_frame("f.%016d.exr", -7), "f.-0000000000000007.exr");
    for (const std::string& pattern : std::vector<std::string>{
             "nkg.%4294967296d.exr", "left.%0999999999d.exr", "f.%017d.exr",
             "f.%099999999999999999999999999999d.exr", "f." + std::string(17, '#') + ".exr"})
        EXPECT_THROW(expand_frame(pattern, 1), Error) << pattern;
    try {
        expand_frame("left.%0999999999d.exr", 1);
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()),
                  "left.%0999999999d.exr: frame number padded to more than 16 digits "
                  "('%0999999999d')");
    }
}

// The issue-13 case: b - a overflowed int, the limit saw -1 and 4.29e9 frames were queued.
TEST(FramePattern, RangeLimitIsCheckedIn64Bits) {
    try {
        parse_frame_range("-2147483648-2147483647", "--frames");
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()),
                  "--frames: frame range '-2147483648-2147483647' holds more than 1000000 frames");
    }
    EXPECT_EQ(parse_frame_range("1-1000000", "--frames").size(), size_t(kMaxFrames));
    EXPECT_THROW(parse_frame_range("0-1000000", "--frames"), Error);
    EXPECT_EQ(parse_frame_range("-2147483648-2147483647x2147483647", "--frames"),
              (std::vector<int>{INT_MIN, -1, INT_MAX - 1}));
    EXPECT_EQ(parse_frame_range("2147483647", "--frames"), (std::vector<int>{INT_MAX}));
    EXPECT_THROW(parse_frame_range("2147483648", "--frames"), Error);
}

}  // namespace multirig
