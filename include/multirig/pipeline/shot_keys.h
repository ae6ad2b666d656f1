// The keyed values of a shot: which blend and rig values may be animated, where their keys live
// in the shot's JSON, and the shot's typed values at a frame (docs/shot-file.md, "Keys").
//
// parse_shot takes the keys out of the JSON (take_shot_keys) and parses the rest as a still shot
// at the first key of every value; shot_values_at puts each frame's values back. Every consumer
// that works on a frame goes through resolve_frame_rigs (frame_rigs.h), which starts from
// shot_values_at, so the frame job, its stamp, analyze, the report, tune and Python agree on a
// frame's values.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <span>
#include <string>
#include <vector>

#include "multirig/base/error.h"
#include "multirig/base/key_curve.h"

namespace multirig {

struct Shot;

/// What a keyed value drives: blends[index].<name> or rigs[index].<name>.
enum class KeyOwner { Blend, Rig };

struct ShotKey {
    KeyOwner owner = KeyOwner::Blend;
    size_t index = 0;
    std::string name;  ///< "start", "end", "ratio", "tension"; "interaxial", "convergence", "hit_px"
    KeyCurve curve{{Key{}}, KeyInterp::Linear};

    /// "blends[0].start" / "rigs[1].interaxial" (the JSON path inside the shot file).
    std::string path() const;
};

/// The blend values that may be keyed (the numeric blend keys of blend_keys()).
std::span<const char* const> keyable_blend_values();
/// The rig values that may be keyed.
std::span<const char* const> keyable_rig_values();

/// The shot JSON `j` with every keyed value replaced by its value at its first key, and the
/// keys found (in the order blends then rigs, each in the order of the file). Error names the
/// JSON path of a bad key, or of a keyed value that may not be keyed. `root` is "<file>:".
nlohmann::json take_shot_keys(const nlohmann::json& j, const std::string& root,
                              std::vector<ShotKey>& keys);

/// The shot JSON `j` with every keyed value replaced by its value at `frame`: what a frame's
/// stamp records, so that moving a key redoes only the frames whose values change.
nlohmann::json shot_json_at(const nlohmann::json& j, int frame);

/// The shot's typed values at `frame`: every key evaluated into the blends and rigs, and the
/// values checked as parse_shot checks a still shot's (Error "<file>: rigs[0].interaxial: frame
/// 1042: must be > 0"). The camera is the shot's as it stands (a rig given by convergence gets
/// its HIT once the frame's camera is known, frame_rigs.h). A shot without keys is returned as
/// it is.
Shot shot_values_at(const Shot& shot, int frame);

/// Error(e's where + ": frame N", e's problem): a frame's values at fault, named with the frame.
[[noreturn]] void rethrow_at_frame(const Error& e, int frame);

/// The shot with `key` set (replacing the value's keys, or making it keyed), or with the value
/// made constant again when `curve` is null: what tune's Key button and Python write.
void set_shot_key(Shot& shot, KeyOwner owner, size_t index, const std::string& name,
                  const KeyCurve* curve);

}  // namespace multirig
