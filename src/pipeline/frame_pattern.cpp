#include "multirig/pipeline/frame_pattern.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <regex>

#include "multirig/base/echoed.h"
#include "multirig/base/error.h"

namespace multirig {
namespace {
// One "####" run or one "%0Nd"/"%d".
const std::regex& pattern_regex() {
    static const std::regex re(R"(#+|%0?(\d*)d)");
    return re;
}

std::string padded(int frame, int width) {
    std::string digits = std::to_string(frame < 0 ? -static_cast<long long>(frame) : frame);
    if (int(digits.size()) < width) digits.insert(0, size_t(width) - digits.size(), '0');
    return frame < 0 ? "-" + digits : digits;
}
}  // namespace

bool has_frame_pattern(const std::string& pattern, size_t literal) {
    literal = std::min(literal, pattern.size());
    return std::regex_search(pattern.begin() + ptrdiff_t(literal), pattern.end(), pattern_regex());
}

std::optional<FramePattern> split_frame_pattern(const std::string& pattern, size_t literal) {
    literal = std::min(literal, pattern.size());
    std::smatch m;
    if (!std::regex_search(pattern.begin() + ptrdiff_t(literal), pattern.end(), m,
                           pattern_regex()))
        return std::nullopt;
    std::string token = m.str(0);
    // Counted in 64 bits and compared before use: the run of '#' or the digits may be huge.
    uint64_t width = 0;
    if (token[0] == '#') {
        width = token.size();
    } else if (m[1].length() > 0) {
        const std::string digits = m.str(1);
        if (std::from_chars(digits.data(), digits.data() + digits.size(), width).ec != std::errc())
            width = UINT64_MAX;  // more digits than 64 bits hold
    }
    if (width > uint64_t(kMaxFramePadding))
        throw Error(pattern, "frame number padded to more than " +
                                 std::to_string(kMaxFramePadding) + " digits ('" +
                                 (token.size() > 24 ? token.substr(0, 21) + "..." : token) + "')");
    return FramePattern{pattern.substr(0, literal) + m.prefix().str(), m.suffix().str(),
                        int(width)};
}

std::string expand_frame(const FramePattern& p, int frame) {
    return p.prefix + padded(frame, p.width) + p.suffix;
}

std::string expand_frame(const std::string& pattern, int frame, size_t literal) {
    const std::optional<FramePattern> p = split_frame_pattern(pattern, literal);
    return p ? expand_frame(*p, frame) : pattern;
}

std::optional<int> frame_of_name(const FramePattern& p, const std::string& name) {
    if (name.size() <= p.prefix.size() + p.suffix.size() || name.compare(0, p.prefix.size(), p.prefix) != 0 ||
        name.compare(name.size() - p.suffix.size(), p.suffix.size(), p.suffix) != 0)
        return std::nullopt;
    const char* first = name.data() + p.prefix.size();
    const char* last = name.data() + name.size() - p.suffix.size();
    int frame = 0;
    const auto [end, ec] = std::from_chars(first, last, frame);
    if (ec != std::errc() || end != last) return std::nullopt;
    // The padding must be the pattern's own: "01001" is not frame 1001 of "####".
    if (expand_frame(p, frame) != name) return std::nullopt;
    return frame;
}

std::vector<int> parse_frame_range(const std::string& text, const std::string& where) {
    static const std::regex re(R"(^\s*(-?\d+)\s*(?:-\s*(-?\d+)\s*(?:x\s*(\d+))?)?\s*$)");
    std::smatch m;
    // No range is longer ("-2147483648-2147483647x2147483647" is 33); std::regex recurses per
    // character, and a 5,000,000-digit argument would overflow the stack.
    if (text.size() > 64 || !std::regex_match(text, m, re))
        throw Error(where, echoed(text) + " is not a frame range (A, A-B or A-BxSTEP)");
    auto to_int = [&](const std::string& s) {
        int v = 0;
        auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
        if (ec != std::errc() || p != s.data() + s.size())
            throw Error(where, "'" + s + "' is out of range");
        return v;
    };
    int a = to_int(m.str(1));
    int b = m[2].matched ? to_int(m.str(2)) : a;
    int step = m[3].matched ? to_int(m.str(3)) : 1;
    if (b < a) throw Error(where, "frame range " + echoed(text) + " ends before it starts");
    if (step < 1) throw Error(where, "frame step must be >= 1");
    // In 64 bits: b - a overflows int for a range such as -2147483648-2147483647.
    if ((static_cast<long long>(b) - a) / step >= kMaxFrames)
        throw Error(where, "frame range " + echoed(text) + " holds more than " +
                               std::to_string(kMaxFrames) + " frames");
    std::vector<int> frames;
    for (long long f = a; f <= b; f += step) frames.push_back(int(f));
    return frames;
}

}  // namespace multirig
