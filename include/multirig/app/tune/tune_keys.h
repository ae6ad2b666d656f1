// The keyed blend values of the tune page (docs/tune.md, "Keys"): the page holds each keyed
// value's keys and sends them with its values; the server reads them with the shot file's own
// key parser, evaluates them at the frame, and samples their curves for the page's strip.
//
// The page's form of a shot's keys: [{"path": "blends[0].start", "owner": "blend", "index": 0,
// "name": "start", "interp": "linear"|"step"|"smooth", "keys": [[frame, value], ...]}, ...].
// The page edits the blend values' keys (start, end, ratio, tension); the rigs' keys are the
// file's, shown but not edited (a rig's values are its renders': tune composites the frame's).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "multirig/pipeline/shot.h"

namespace multirig {

/// `keys` in the page's form.
nlohmann::json tune_keys_json(const std::vector<ShotKey>& keys);

/// The page's blend keys (a list in the page's form; only "path", "interp" and "keys" are read)
/// for a shot of `blends` blends, through the shot's own key parser: Error names the value,
/// "<root>blends[0].start.keys[2]: ...", for a bad key, a value that may not be keyed, a blend
/// out of range or a rig's key.
std::vector<ShotKey> parse_tune_keys(const nlohmann::json& keys, size_t blends,
                                     const std::string& root);

/// The blend keys of `keys` (the rigs' left out).
std::vector<ShotKey> blend_keys_of(const std::vector<ShotKey>& keys);

/// The key of blends[index].name in `keys`, or null.
const ShotKey* find_key(const std::vector<ShotKey>& keys, KeyOwner owner, size_t index,
                        const std::string& name);

/// Each keyed value's curve over `frames` (the tune range, in order) for the strip: [{"path",
/// "frames": [...], "values": [...]}], at most `samples` frames each (evenly over the range,
/// every key's frame in it included).
nlohmann::json key_curves_json(const std::vector<ShotKey>& keys, const std::vector<int>& frames,
                               size_t samples = 400);

}  // namespace multirig
