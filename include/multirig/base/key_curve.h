// One animated value of a shot: keys at whole frames and how to go between them
// (docs/shot-file.md, "Keys"). Before the first key and after the last the value is held.
//
//   {"keys": [[1001, 20.0], [1060, 26.5], [1100, 31.0]], "interp": "smooth"}
//
// `smooth` is the monotone cubic of Fritsch and Carlson (1980): a Hermite cubic per span whose
// tangents are limited so that it never leaves the range of its two keys. A value the artist
// orders at the keys (a blend's start below its end) therefore stays ordered between them.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace multirig {

enum class KeyInterp {
    Linear,  ///< straight between neighbouring keys
    Step,    ///< each key held until the next
    Smooth,  ///< monotone cubic (Fritsch-Carlson)
};
const char* to_string(KeyInterp interp);

struct Key {
    int frame = 0;
    double value = 0;
    bool operator==(const Key&) const = default;
};

/// At most this many keys on one value (a key on every frame of a seven-minute shot).
inline constexpr size_t kKeysMax = 10000;
/// Key frames lie in [-kKeyFrameMax, kKeyFrameMax].
inline constexpr int kKeyFrameMax = 100000000;
/// A key's value is at most this in magnitude (far beyond any depth or interaxial; it keeps the
/// cubic's arithmetic finite).
inline constexpr double kKeyValueMax = 1e12;

class KeyCurve {
public:
    /// `keys`: at least one, frames strictly increasing (parse_key_curve checks user input; this
    /// asserts it).
    KeyCurve(std::vector<Key> keys, KeyInterp interp);

    double at(int frame) const;
    const std::vector<Key>& keys() const { return keys_; }
    KeyInterp interp() const { return interp_; }
    /// The first and last key's frames.
    int first_frame() const { return keys_.front().frame; }
    int last_frame() const { return keys_.back().frame; }
    bool operator==(const KeyCurve& o) const { return keys_ == o.keys_ && interp_ == o.interp_; }

private:
    std::vector<Key> keys_;
    KeyInterp interp_;
    std::vector<double> tangents_;  ///< Smooth: the limited slope at each key (value per frame)
};

/// True when `j` is a keyed value (an object with "keys") rather than a number.
bool is_keyed(const nlohmann::json& j);
/// Reads {"keys": [[frame, value], ...], "interp": "linear"|"step"|"smooth"} (interp default
/// linear). Error names `where` and the key at fault: "shot.json: blends[0].start.keys[2]: frame
/// 1060 is not after the previous key's 1060".
KeyCurve parse_key_curve(const nlohmann::json& j, const std::string& where);
/// The same object back (frames as integers).
nlohmann::json key_curve_json(const KeyCurve& curve);

}  // namespace multirig
