// The tune page's keys (tune_keys.h): its form, read through the shot's own key parser, and the
// curves its strip plots.
#include "multirig/app/tune/tune_keys.h"

#include <algorithm>
#include <regex>

#include "multirig/base/error.h"
#include "multirig/base/json.h"
#include "multirig/base/key_curve.h"
#include "multirig/pipeline/shot_keys.h"

namespace multirig {

using nlohmann::json;

json tune_keys_json(const std::vector<ShotKey>& keys) {
    json out = json::array();
    for (const ShotKey& k : keys) {
        json j = key_curve_json(k.curve);
        j["path"] = k.path();
        j["owner"] = k.owner == KeyOwner::Blend ? "blend" : "rig";
        j["index"] = k.index;
        j["name"] = k.name;
        j["interp"] = to_string(k.curve.interp());
        out.push_back(j);
    }
    return out;
}

// The page's entries put where a shot file holds them ({"blends": [{"start": {"keys": ...}}]}),
// so that take_shot_keys reads them as it reads a file: one parser, one set of messages.
std::vector<ShotKey> parse_tune_keys(const json& keys, size_t blends, const std::string& root) {
    if (!keys.is_array()) throw Error(json_path(root, "keys"), "must be an array");
    json shot{{"blends", json::array()}};
    for (size_t m = 0; m < blends; ++m) shot["blends"].push_back(json::object());
    static const std::regex blend_path(R"(blends\[(\d{1,4})\]\.(\w{1,32}))");
    for (size_t k = 0; k < keys.size(); ++k) {
        const std::string where = json_path(root, "keys[" + std::to_string(k) + "]");
        const json& e = keys[k];
        if (!e.is_object() || !e.contains("path") || !e.at("path").is_string())
            throw Error(where, "must be an object with a \"path\" (\"blends[0].start\")");
        const std::string path = e.at("path").get<std::string>();
        std::smatch m;
        if (!std::regex_match(path, m, blend_path))
            throw Error(json_path(root, printable(path.substr(0, 64))),
                        "tune keys the blends' values; a rig's keys are the shot file's");
        const size_t b = std::stoul(m[1].str());
        if (b >= blends) throw Error(json_path(root, path), "no such blend");
        json& slot = shot["blends"][b][m[2].str()];
        if (!slot.is_null()) throw Error(json_path(root, path), "is keyed twice");
        slot = {{"keys", e.value("keys", json())}};
        if (e.contains("interp")) slot["interp"] = e.at("interp");
    }
    std::vector<ShotKey> out;
    take_shot_keys(shot, root, out);
    return out;
}

std::vector<ShotKey> blend_keys_of(const std::vector<ShotKey>& keys) {
    std::vector<ShotKey> out;
    for (const ShotKey& k : keys)
        if (k.owner == KeyOwner::Blend) out.push_back(k);
    return out;
}

const ShotKey* find_key(const std::vector<ShotKey>& keys, KeyOwner owner, size_t index,
                        const std::string& name) {
    const auto it = std::find_if(keys.begin(), keys.end(), [&](const ShotKey& k) {
        return k.owner == owner && k.index == index && k.name == name;
    });
    return it == keys.end() ? nullptr : &*it;
}

json key_curves_json(const std::vector<ShotKey>& keys, const std::vector<int>& frames,
                     size_t samples) {
    json out = json::array();
    if (frames.empty()) return out;
    for (const ShotKey& k : keys) {
        std::vector<int> at;
        const size_t n = std::min(samples, frames.size());
        for (size_t i = 0; i < n; ++i) at.push_back(frames[i * (frames.size() - 1) / std::max<size_t>(1, n - 1)]);
        for (const Key& key : k.curve.keys())
            if (key.frame >= frames.front() && key.frame <= frames.back()) at.push_back(key.frame);
        std::sort(at.begin(), at.end());
        at.erase(std::unique(at.begin(), at.end()), at.end());
        json values = json::array();
        for (const int f : at) values.push_back(k.curve.at(f));
        out.push_back({{"path", k.path()}, {"frames", at}, {"values", values}});
    }
    return out;
}

}  // namespace multirig
