#include "multirig/pipeline/shot_keys.h"

#include <algorithm>
#include <array>
#include <limits>
#include <nlohmann/json.hpp>

#include "multirig/base/error.h"
#include "multirig/base/json.h"
#include "multirig/blend/blend_settings.h"
#include "multirig/pipeline/shot.h"
#include "multirig/stereo/rig_config.h"

namespace multirig {
using nlohmann::json;

namespace {

constexpr std::array<const char*, 3> kRigValues = {"interaxial", "convergence", "hit_px"};

bool listed(std::span<const char* const> names, const std::string& name) {
    return std::any_of(names.begin(), names.end(), [&](const char* n) { return name == n; });
}

std::string list_text(std::span<const char* const> names) {
    std::string s;
    for (const char* n : names) s.append(s.empty() ? "" : ", ").append(n);
    return s;
}

// Calls visit(owner, index, name, value, where) on every keyed value of the shot JSON `j`
// (blends first, then rigs, each in file order); a keyed value that may not be keyed is an Error.
template <class Json, class Visit>
void for_each_keyed(Json& j, const std::string& root, Visit&& visit) {
    const auto walk = [&](const char* list, KeyOwner owner, std::span<const char* const> names) {
        if (!j.is_object() || !j.contains(list) || !j.at(list).is_array()) return;
        auto& items = j.at(list);
        for (size_t i = 0; i < items.size(); ++i) {
            if (!items[i].is_object()) continue;
            const std::string w = json_path(root, std::string(list) + "[" + std::to_string(i) + "]");
            for (auto it = items[i].begin(); it != items[i].end(); ++it) {
                if (!is_keyed(*it)) continue;
                if (!listed(names, it.key()))
                    throw Error(json_path(w, it.key()),
                                "cannot be keyed (the keyable values are " + list_text(names) + ")");
                visit(owner, i, it.key(), *it, json_path(w, it.key()));
            }
        }
    };
    walk("blends", KeyOwner::Blend, keyable_blend_values());
    walk("rigs", KeyOwner::Rig, keyable_rig_values());
}

// The value named `name` of blend `b` set to `v`, through the blend key table's own reader.
void set_blend_value(BlendSettings& b, const std::string& name, double v) {
    for (const BlendKey& k : blend_keys())
        if (name == k.name) k.read(json{{name, v}}, "", b);
}

void set_rig_value(ShotRig& r, const std::string& name, double v) {
    if (name == "interaxial") r.rig.interaxial = v;
    if (name == "convergence") r.convergence = v;
    if (name == "hit_px") r.rig.hit_px = v;
}

// A keyed rig's values at a frame, checked as parse_rig checks a still rig's; a rig given by
// convergence gets its HIT on the shot's camera, when it has one.
void check_rig_values(const Shot& shot, size_t k, ShotRig& r) {
    json j = {{"name", r.rig.name}, {"interaxial", r.rig.interaxial}};
    if (r.convergence)
        j["convergence"] = *r.convergence;
    else
        j["hit_px"] = r.rig.hit_px;
    Camera stand_in;
    stand_in.focal_px = 1;
    const Rig checked =
        parse_rig(j, shot.camera.value_or(stand_in), shot.file + ": rigs[" + std::to_string(k) + "]");
    if (r.convergence)
        r.rig.hit_px = shot.camera ? checked.hit_px : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

std::string ShotKey::path() const {
    return std::string(owner == KeyOwner::Blend ? "blends[" : "rigs[") + std::to_string(index) +
           "]." + name;
}

std::span<const char* const> keyable_blend_values() {
    static const std::vector<const char*> names = [] {
        std::vector<const char*> out;
        for (const BlendKey& k : blend_keys())
            if (k.kind == BlendKeyKind::Depth || k.kind == BlendKeyKind::Log ||
                k.kind == BlendKeyKind::Linear)
                out.push_back(k.name);
        return out;
    }();
    return names;
}

std::span<const char* const> keyable_rig_values() { return kRigValues; }

json take_shot_keys(const json& j, const std::string& root, std::vector<ShotKey>& keys) {
    // The key lists are read and checked before the shot is copied: a hostile list of 50,000
    // keys copied first took the refusal past its memory bound under AddressSanitizer.
    std::vector<ShotKey> found;
    for_each_keyed(j, root,
                   [&](KeyOwner owner, size_t i, const std::string& name, const json& v,
                       const std::string& where) {
                       found.push_back({owner, i, name, parse_key_curve(v, where)});
                   });
    json out = j;
    for (ShotKey& key : found) {
        const char* list = key.owner == KeyOwner::Blend ? "blends" : "rigs";
        out[list][key.index][key.name] = key.curve.keys().front().value;
        keys.push_back(std::move(key));
    }
    return out;
}

json shot_json_at(const json& j, int frame) {
    json out = j;
    for_each_keyed(out, "", [&](KeyOwner, size_t, const std::string&, json& v,
                                const std::string& where) {
        v = parse_key_curve(v, where).at(frame);
    });
    return out;
}

Shot shot_values_at(const Shot& shot, int frame) {
    if (shot.keys.empty()) return shot;
    Shot s = shot;
    for (const ShotKey& key : shot.keys) {
        const double v = key.curve.at(frame);
        if (key.owner == KeyOwner::Blend)
            set_blend_value(s.blends.at(key.index), key.name, v);
        else
            set_rig_value(s.rigs.at(key.index), key.name, v);
    }
    try {
        for (size_t k = 0; k < s.rigs.size(); ++k)
            if (s.rigs[k].given) check_rig_values(s, k, s.rigs[k]);
    } catch (const Error& e) {
        rethrow_at_frame(e, frame);
    }
    return s;
}

void rethrow_at_frame(const Error& e, int frame) {
    std::string where = e.where();
    if (!where.empty() && where.back() == ':') where.pop_back();
    throw Error(where + ": frame " + std::to_string(frame), e.problem());
}

void set_shot_key(Shot& shot, KeyOwner owner, size_t index, const std::string& name,
                  const KeyCurve* curve) {
    auto& keys = shot.keys;
    const auto same = [&](const ShotKey& k) {
        return k.owner == owner && k.index == index && k.name == name;
    };
    const auto it = std::find_if(keys.begin(), keys.end(), same);
    if (!curve) {
        if (it != keys.end()) keys.erase(it);
        return;
    }
    if (it != keys.end())
        it->curve = *curve;
    else
        keys.push_back({owner, index, name, *curve});
}

}  // namespace multirig
