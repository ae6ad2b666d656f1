#include "multirig/base/key_curve.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <nlohmann/json.hpp>

#include "multirig/base/error.h"
#include "multirig/base/json.h"

namespace multirig {
using nlohmann::json;

namespace {

// The Fritsch-Carlson tangents: the mean of the neighbouring secants (0 at a local extremum or a
// flat span), then limited per span to the circle of radius 3 in (alpha, beta), the region where
// the Hermite cubic is monotone (Fritsch and Carlson 1980, eq. 8 and section 4, step 5).
std::vector<double> monotone_tangents(const std::vector<Key>& k) {
    const size_t n = k.size();
    std::vector<double> m(n, 0.0);
    if (n < 2) return m;
    std::vector<double> d(n - 1);
    for (size_t i = 0; i + 1 < n; ++i)
        d[i] = (k[i + 1].value - k[i].value) / double(k[i + 1].frame - k[i].frame);
    m[0] = d[0];
    m[n - 1] = d[n - 2];
    for (size_t i = 1; i + 1 < n; ++i) m[i] = d[i - 1] * d[i] <= 0 ? 0.0 : (d[i - 1] + d[i]) / 2;
    for (size_t i = 0; i + 1 < n; ++i) {
        if (d[i] == 0) {
            m[i] = m[i + 1] = 0;
            continue;
        }
        const double a = m[i] / d[i], b = m[i + 1] / d[i], s = a * a + b * b;
        if (s > 9) {
            const double t = 3 / std::sqrt(s);
            m[i] = t * a * d[i];
            m[i + 1] = t * b * d[i];
        }
    }
    return m;
}

// The cubic Hermite of span [k0, k1] with tangents m0, m1 at `frame`, written from y0 (h00 =
// 1 - h01) so that a flat span is exactly flat.
double hermite(const Key& k0, const Key& k1, double m0, double m1, int frame) {
    const double h = double(k1.frame - k0.frame), t = (frame - k0.frame) / h;
    const double t2 = t * t, t3 = t2 * t;
    const double h01 = -2 * t3 + 3 * t2, h10 = t3 - 2 * t2 + t, h11 = t3 - t2;
    return k0.value + (k1.value - k0.value) * h01 + h * (m0 * h10 + m1 * h11);
}

KeyInterp parse_interp(const json& j, const std::string& where) {
    const std::string s = json_string_or(j, "interp", "linear", where);
    for (KeyInterp i : {KeyInterp::Linear, KeyInterp::Step, KeyInterp::Smooth})
        if (s == to_string(i)) return i;
    throw Error(json_path(where, "interp"), "'" + s + "' is not one of linear, step, smooth");
}

// A frame as typed: whole numbers in full (2^40 is 1099511627776, not 1.09951e+12).
std::string frame_text(double f) {
    return f == std::floor(f) && std::abs(f) < 1e18 ? std::to_string((long long)f)
                                                    : format_number(f);
}

Key parse_key(const json& k, const std::string& where) {
    if (!k.is_array() || k.size() != 2 || !k[0].is_number() || !k[1].is_number())
        throw Error(where, "must be [frame, value], two numbers");
    const double f = k[0].get<double>(), v = k[1].get<double>();
    if (!(std::abs(f) <= kKeyFrameMax) || f != std::floor(f))
        throw Error(where, "frame " + frame_text(f) + " is not a whole frame in [" +
                               std::to_string(-kKeyFrameMax) + ", " +
                               std::to_string(kKeyFrameMax) + "]");
    if (!(std::abs(v) <= kKeyValueMax))
        throw Error(where, "value " + format_number(v) + " is not a finite number of magnitude " +
                               "at most " + format_number(kKeyValueMax));
    return {int(f), v};
}

}  // namespace

const char* to_string(KeyInterp interp) {
    switch (interp) {
        case KeyInterp::Linear: return "linear";
        case KeyInterp::Step: return "step";
        case KeyInterp::Smooth: return "smooth";
    }
    return "?";
}

KeyCurve::KeyCurve(std::vector<Key> keys, KeyInterp interp)
    : keys_(std::move(keys)), interp_(interp) {
    assert(!keys_.empty());
    assert(std::adjacent_find(keys_.begin(), keys_.end(), [](const Key& a, const Key& b) {
               return a.frame >= b.frame;
           }) == keys_.end());
    if (interp_ == KeyInterp::Smooth) tangents_ = monotone_tangents(keys_);
}

double KeyCurve::at(int frame) const {
    if (frame <= keys_.front().frame) return keys_.front().value;
    if (frame >= keys_.back().frame) return keys_.back().value;
    // The span [i - 1, i] holding the frame: keys_[i] is the first key after it.
    const auto after = std::upper_bound(keys_.begin(), keys_.end(), frame,
                                        [](int f, const Key& k) { return f < k.frame; });
    const size_t i = size_t(after - keys_.begin());
    const Key &k0 = keys_[i - 1], &k1 = keys_[i];
    switch (interp_) {
        case KeyInterp::Step: return k0.value;
        case KeyInterp::Linear:
            return k0.value + (k1.value - k0.value) * double(frame - k0.frame) /
                                  double(k1.frame - k0.frame);
        case KeyInterp::Smooth: return hermite(k0, k1, tangents_[i - 1], tangents_[i], frame);
    }
    return k0.value;
}

bool is_keyed(const json& j) { return j.is_object() && j.contains("keys"); }

KeyCurve parse_key_curve(const json& j, const std::string& where) {
    if (!j.is_object()) throw Error(where, "must be a number or {\"keys\": [[frame, value], ...]}");
    json_check_keys(j, {"keys", "interp"}, where);
    const std::string kw = json_path(where, "keys");
    if (!j.contains("keys") || !j.at("keys").is_array() || j.at("keys").empty())
        throw Error(kw, "must be a non-empty list of [frame, value]");
    const json& list = j.at("keys");
    if (list.size() > kKeysMax)
        throw Error(kw, "has " + std::to_string(list.size()) + " keys, more than " +
                            std::to_string(kKeysMax));
    std::vector<Key> keys;
    keys.reserve(list.size());
    for (size_t i = 0; i < list.size(); ++i) {
        const std::string w = kw + "[" + std::to_string(i) + "]";
        const Key k = parse_key(list[i], w);
        if (!keys.empty() && k.frame <= keys.back().frame)
            throw Error(w, "frame " + std::to_string(k.frame) +
                               " is not after the previous key's " +
                               std::to_string(keys.back().frame) +
                               " (keys are strictly increasing frames)");
        keys.push_back(k);
    }
    return KeyCurve(std::move(keys), parse_interp(j, where));
}

json key_curve_json(const KeyCurve& curve) {
    json keys = json::array();
    for (const Key& k : curve.keys()) keys.push_back({k.frame, k.value});
    return {{"keys", keys}, {"interp", to_string(curve.interp())}};
}

}  // namespace multirig
