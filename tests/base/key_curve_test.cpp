// Keyed values (base/key_curve.h) against their definitions, worked out here by hand: linear and
// step between keys, held outside them, and the Fritsch-Carlson monotone cubic (Fritsch and
// Carlson, "Monotone Piecewise Cubic Interpolation", SIAM J. Numer. Anal. 17, 1980): the
// Hermite cubic with tangents the mean of the neighbouring secants, zero at an extremum, scaled
// into the circle of radius 3 where they exceed it.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>

#include "multirig/base/error.h"
#include "multirig/base/key_curve.h"

namespace multirig {
using nlohmann::json;

namespace {

std::string refusal(const json& j) {
    try {
        parse_key_curve(j, "shot.json: blends[0].start");
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST(KeyCurve, LinearStepAndHeldOutsideTheKeys) {
    const std::vector<Key> keys = {{1001, 20.0}, {1060, 26.5}, {1100, 31.0}};
    const KeyCurve linear(keys, KeyInterp::Linear), step(keys, KeyInterp::Step);
    for (const KeyCurve* c : {&linear, &step}) {
        EXPECT_EQ(c->at(900), 20.0);
        EXPECT_EQ(c->at(1001), 20.0);
        EXPECT_EQ(c->at(1060), 26.5);
        EXPECT_EQ(c->at(1100), 31.0);
        EXPECT_EQ(c->at(5000), 31.0);
    }
    EXPECT_DOUBLE_EQ(linear.at(1030), 20.0 + 6.5 * 29.0 / 59.0);
    EXPECT_DOUBLE_EQ(linear.at(1080), 26.5 + 4.5 * 20.0 / 40.0);
    EXPECT_EQ(step.at(1059), 20.0);
    EXPECT_EQ(step.at(1099), 26.5);
    const KeyCurve one({{7, 3.5}}, KeyInterp::Smooth);
    EXPECT_EQ(one.at(-100), 3.5);
    EXPECT_EQ(one.at(100), 3.5);
}

// Keys (0, 0), (10, 10), (20, 10): secants 1 and 0. Tangents m0 = 1 (the end secant), m1 = 0
// (the secants' signs differ: an extremum of the data), m2 = 0; span 0 has alpha = 1, beta = 0,
// inside the circle. At frame 5 (t = 1/2, h = 10) the Hermite basis is h00 = h01 = 1/2,
// h10 = 1/8, h11 = -1/8: y = 0/2 + 10 * 1/8 * 1 + 10/2 - 10 * 1/8 * 0 = 6.25. Span 1 is flat.
TEST(KeyCurve, SmoothIsTheHermiteCubicOfTheMeanSecants) {
    const KeyCurve c({{0, 0.0}, {10, 10.0}, {20, 10.0}}, KeyInterp::Smooth);
    EXPECT_DOUBLE_EQ(c.at(5), 6.25);
    // t = 0.3: h00 = 2t^3 - 3t^2 + 1, h10 = t^3 - 2t^2 + t, h01 = -2t^3 + 3t^2.
    const double t = 0.3;
    EXPECT_DOUBLE_EQ(c.at(3), 10 * (t * t * t - 2 * t * t + t) + 10 * (-2 * t * t * t + 3 * t * t));
    for (int f = 10; f <= 20; ++f) EXPECT_EQ(c.at(f), 10.0) << f;
}

// Keys (0, 0), (10, 10), (20, 100): secants 1 and 9, tangents 1, 5, 9. Span 0 has alpha = 1,
// beta = 5: alpha^2 + beta^2 = 26 > 9, so both are scaled by tau = 3 / sqrt(26): m0 =
// 3/sqrt(26), m1 = 15/sqrt(26). Span 1 then has alpha = m1/9, beta = 1, inside. At frame 5:
// y = 10 * (m0 - m1) / 8 + 5 = 5 - 15/sqrt(26). At frame 15, with m1 and m2 = 9:
// y = 10 + 90/2 + 10 * (m1 - 9) / 8.
TEST(KeyCurve, SmoothLimitsItsTangentsToTheMonotoneRegion) {
    const KeyCurve c({{0, 0.0}, {10, 10.0}, {20, 100.0}}, KeyInterp::Smooth);
    const double m0 = 3 / std::sqrt(26.0), m1 = 15 / std::sqrt(26.0);
    EXPECT_NEAR(c.at(5), 10 * (m0 - m1) / 8 + 5, 1e-12);
    EXPECT_NEAR(c.at(15), 10 + 45 + 10 * (m1 - 9) / 8, 1e-12);
    // Without the limit (m0 = 1, m1 = 5) frame 5 would be 10 * (1 - 5) / 8 + 5 = 0: the curve
    // would touch its lower key mid-span.
    EXPECT_GT(c.at(5), 0.5);
}

// The property that keeps ordered values ordered: on every span the smooth value stays within
// its two keys (and is monotone there), for random keys; a plain cubic through the same keys
// overshoots (Catmull-Rom does at the step of the first case).
TEST(KeyCurve, SmoothNeverOvershootsBetweenKeys) {
    const KeyCurve flat_then_up({{0, 0.0}, {10, 0.0}, {20, 10.0}, {30, 10.0}}, KeyInterp::Smooth);
    for (int f = 0; f <= 10; ++f) EXPECT_EQ(flat_then_up.at(f), 0.0) << f;
    for (int f = 20; f <= 30; ++f) EXPECT_EQ(flat_then_up.at(f), 10.0) << f;
    std::mt19937 rng(12);
    std::uniform_int_distribution<int> gap(1, 30);
    std::uniform_real_distribution<double> value(-50, 50);
    for (int trial = 0; trial < 200; ++trial) {
        std::vector<Key> keys;
        int frame = 0;
        for (int k = 0; k < 6; ++k) keys.push_back({frame += gap(rng), value(rng)});
        const KeyCurve c(keys, KeyInterp::Smooth);
        for (size_t k = 0; k + 1 < keys.size(); ++k) {
            const double lo = std::min(keys[k].value, keys[k + 1].value);
            const double hi = std::max(keys[k].value, keys[k + 1].value);
            const double dir = keys[k + 1].value >= keys[k].value ? 1 : -1;
            double last = keys[k].value;
            for (int f = keys[k].frame; f <= keys[k + 1].frame; ++f) {
                const double v = c.at(f);
                EXPECT_GE(v, lo - 1e-9) << trial;
                EXPECT_LE(v, hi + 1e-9) << trial;
                EXPECT_GE(dir * (v - last), -1e-9) << trial;
                last = v;
            }
        }
    }
}

TEST(KeyCurve, ParsesTheShotFileForm) {
    const KeyCurve c = parse_key_curve(
        json::parse(R"({"keys": [[1001, 20.0], [1060, 26.5], [1100, 31.0]], "interp": "smooth"})"),
        "w");
    EXPECT_EQ(c.interp(), KeyInterp::Smooth);
    ASSERT_EQ(c.keys().size(), 3u);
    EXPECT_EQ(c.keys()[1], (Key{1060, 26.5}));
    EXPECT_EQ(key_curve_json(c),
              json::parse(R"({"keys": [[1001, 20.0], [1060, 26.5], [1100, 31.0]],
                              "interp": "smooth"})"));
    EXPECT_EQ(parse_key_curve(json::parse(R"({"keys": [[1, 2]]})"), "w").interp(),
              KeyInterp::Linear);
    EXPECT_EQ(parse_key_curve(json::parse(R"({"keys": [[1.0, 2]]})"), "w").keys()[0].frame, 1);
}

TEST(KeyCurve, BadKeysAreOneLineNamingTheirPath) {
    const std::string w = "shot.json: blends[0].start";
    EXPECT_EQ(refusal(json::parse(R"({"keys": [[1, 20], [1, 25]]})")),
              w + ".keys[1]: frame 1 is not after the previous key's 1 (keys are strictly "
                  "increasing frames)");
    EXPECT_EQ(refusal(json::parse(R"({"keys": [[5, 20], [2, 25]]})")),
              w + ".keys[1]: frame 2 is not after the previous key's 5 (keys are strictly "
                  "increasing frames)");
    EXPECT_EQ(refusal(json::parse(R"({"keys": [[1099511627776, 20]]})")),
              w + ".keys[0]: frame 1099511627776 is not a whole frame in [-100000000, "
                  "100000000]");
    EXPECT_EQ(refusal(json::parse(R"({"keys": [[1.5, 20]]})")),
              w + ".keys[0]: frame 1.5 is not a whole frame in [-100000000, 100000000]");
    EXPECT_EQ(refusal(json::parse(R"({"keys": [[1, {"keys": [[1, 2]]}]]})")),
              w + ".keys[0]: must be [frame, value], two numbers");
    EXPECT_EQ(refusal(json::parse(R"({"keys": {"keys": [[1, 2]]}})")),
              w + ".keys: must be a non-empty list of [frame, value]");
    EXPECT_EQ(refusal(json::parse(R"({"keys": []})")),
              w + ".keys: must be a non-empty list of [frame, value]");
    EXPECT_EQ(refusal(json::parse(R"({"keys": [[1, 1e300]]})")),
              w + ".keys[0]: value 1e+300 is not a finite number of magnitude at most 1e+12");
    EXPECT_EQ(refusal(json::parse(R"({"keys": [[1, 2]], "interp": "cubic"})")),
              w + ".interp: 'cubic' is not one of linear, step, smooth");
    EXPECT_EQ(refusal(json::parse(R"({"keys": [[1, 2]], "ease": 1})")), w + ".ease: unknown key");
    json many = {{"keys", json::array()}};
    for (int f = 0; f <= int(kKeysMax); ++f) many["keys"].push_back({f, 1.0});
    EXPECT_EQ(refusal(many), w + ".keys: has 10001 keys, more than 10000");
}

}  // namespace multirig
