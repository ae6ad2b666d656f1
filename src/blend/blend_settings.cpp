#include "multirig/blend/blend_settings.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "multirig/base/error.h"
#include "multirig/base/json.h"

namespace multirig {

const char* to_string(RayShape s) {
    switch (s) {
        case RayShape::Linear:
            return "linear";
        case RayShape::Bezier:
            return "bezier";
        case RayShape::Hard:
            return "hard";
    }
    return "?";
}

const char* to_string(WeightCurve w) { return w == WeightCurve::Linear ? "linear" : "smooth"; }
const char* to_string(AlphaMode a) { return a == AlphaMode::Mix ? "mix" : "paper"; }
const char* to_string(Resample r) { return r == Resample::Linear ? "linear" : "nearest"; }

RayShape parse_ray_shape(const std::string& text, const std::string& where) {
    if (text == "linear") return RayShape::Linear;
    if (text == "bezier") return RayShape::Bezier;
    if (text == "hard") return RayShape::Hard;
    throw Error(where, "must be one of linear, bezier, hard");
}

WeightCurve parse_weight_curve(const std::string& text, const std::string& where) {
    if (text == "linear") return WeightCurve::Linear;
    if (text == "smooth") return WeightCurve::Smooth;
    throw Error(where, "must be one of linear, smooth");
}

AlphaMode parse_alpha_mode(const std::string& text, const std::string& where) {
    if (text == "mix") return AlphaMode::Mix;
    if (text == "paper") return AlphaMode::Paper;
    throw Error(where, "must be one of mix, paper");
}

Resample parse_resample(const std::string& text, const std::string& where) {
    if (text == "linear") return Resample::Linear;
    if (text == "nearest") return Resample::Nearest;
    throw Error(where, "must be one of linear, nearest");
}

namespace {

using nlohmann::json;

// The table's rows: the enum keys read their spelling, the others their JSON type; an absent key
// keeps the default BlendSettings has.
constexpr BlendKey kBlendKeys[] = {
    {"start", true, false, [](const BlendSettings& b) -> json { return b.start; },
     [](const json& j, const std::string& w, BlendSettings& b) {
         b.start = json_number(j, "start", w);
     },
     BlendKeyKind::Depth, "", 0, 0},
    {"end", true, false, [](const BlendSettings& b) -> json { return b.end; },
     [](const json& j, const std::string& w, BlendSettings& b) {
         b.end = json_number(j, "end", w);
     },
     BlendKeyKind::Depth, "", 0, 0},
    {"shape", false, false, [](const BlendSettings& b) -> json { return to_string(b.shape); },
     [](const json& j, const std::string& w, BlendSettings& b) {
         b.shape = parse_ray_shape(json_string_or(j, "shape", to_string(b.shape), w),
                                   json_path(w, "shape"));
     },
     BlendKeyKind::Choice, "bezier,linear,hard", 0, 0},
    {"ratio", false, true, [](const BlendSettings& b) -> json { return b.ratio; },
     [](const json& j, const std::string& w, BlendSettings& b) {
         b.ratio = json_number_or(j, "ratio", b.ratio, w);
     },
     BlendKeyKind::Log, "", 0.05, 20},
    {"tension", false, true, [](const BlendSettings& b) -> json { return b.tension; },
     [](const json& j, const std::string& w, BlendSettings& b) {
         b.tension = json_number_or(j, "tension", b.tension, w);
     },
     BlendKeyKind::Linear, "", 0.01, 1},
    {"weights", false, false, [](const BlendSettings& b) -> json { return to_string(b.weights); },
     [](const json& j, const std::string& w, BlendSettings& b) {
         b.weights = parse_weight_curve(json_string_or(j, "weights", to_string(b.weights), w),
                                        json_path(w, "weights"));
     },
     BlendKeyKind::Choice, "linear,smooth", 0, 0},
    {"alpha", false, false, [](const BlendSettings& b) -> json { return to_string(b.alpha); },
     [](const json& j, const std::string& w, BlendSettings& b) {
         b.alpha = parse_alpha_mode(json_string_or(j, "alpha", to_string(b.alpha), w),
                                    json_path(w, "alpha"));
     },
     BlendKeyKind::Choice, "mix,paper", 0, 0},
    {"resample", false, false, [](const BlendSettings& b) -> json { return to_string(b.resample); },
     [](const json& j, const std::string& w, BlendSettings& b) {
         b.resample = parse_resample(json_string_or(j, "resample", to_string(b.resample), w),
                                     json_path(w, "resample"));
     },
     BlendKeyKind::Choice, "linear,nearest", 0, 0},
    {"visibility", false, false, [](const BlendSettings& b) -> json { return b.visibility; },
     [](const json& j, const std::string& w, BlendSettings& b) {
         b.visibility = json_bool_or(j, "visibility", b.visibility, w);
     },
     BlendKeyKind::Bool, "", 0, 0},
};

}  // namespace

std::span<const BlendKey> blend_keys() { return kBlendKeys; }

const char* to_string(BlendKeyKind kind) {
    switch (kind) {
        case BlendKeyKind::Depth: return "depth";
        case BlendKeyKind::Choice: return "choice";
        case BlendKeyKind::Log: return "log";
        case BlendKeyKind::Linear: return "linear";
        case BlendKeyKind::Bool: return "bool";
    }
    return "?";
}

json blend_keys_json() {
    json keys = json::array();
    for (const BlendKey& k : blend_keys()) {
        json j{{"key", k.name},
               {"kind", to_string(k.kind)},
               {"required", k.required},
               {"bezier_only", k.bezier_only}};
        if (k.kind == BlendKeyKind::Choice) {
            json choices = json::array();
            std::string_view rest = k.choices;
            for (size_t comma; (comma = rest.find(',')) != std::string_view::npos;
                 rest.remove_prefix(comma + 1))
                choices.push_back(std::string(rest.substr(0, comma)));
            choices.push_back(std::string(rest));
            j["choices"] = choices;
        }
        if (k.kind == BlendKeyKind::Log || k.kind == BlendKeyKind::Linear) {
            j["min"] = k.min;
            j["max"] = k.max;
        }
        keys.push_back(j);
    }
    return keys;
}

std::string blend_value_text(const json& value) {
    if (value.is_string()) return value.get<std::string>();
    if (value.is_boolean()) return value.get<bool>() ? "true" : "false";
    std::ostringstream s;
    s << value.get<double>();
    return s.str();
}

// "Blend{[start, end), shape, key=value, ...}": the interval and the shape first, as a reader
// names a blend.
std::string BlendSettings::to_string() const {
    std::ostringstream s;
    s << "Blend{[" << start << ", " << end << "), " << multirig::to_string(shape);
    for (const BlendKey& k : blend_keys()) {
        const std::string name = k.name;
        if (name == "start" || name == "end" || name == "shape") continue;
        s << ", " << name << "=" << blend_value_text(k.value(*this));
    }
    s << "}";
    return s.str();
}

BlendSettings parse_blend_settings(const json& j, const std::string& where) {
    std::vector<std::string> names;
    for (const BlendKey& k : blend_keys()) names.push_back(k.name);
    json_check_keys(j, names, where);
    BlendSettings b;
    for (const BlendKey& k : blend_keys()) k.read(j, where, b);
    return b;
}

json blend_settings_json(const BlendSettings& b) {
    json j;
    for (const BlendKey& k : blend_keys()) j[k.name] = k.value(b);
    return j;
}

namespace {
std::string px(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3f px", v);
    return buf;
}
std::string num(double v) { return format_number(v); }

// The samples' depths are 32-bit floats.
constexpr double kMaxBlendDepth = std::numeric_limits<float>::max();

// A cast ray's cost follows its parallax (the columns it crosses); beyond kParallaxMaxWidths
// image widths no real rig is meant and the work would be unbounded by the image.
void check_parallax_bound(const Camera& camera, const Rig& rig, const char* end, double z, double p,
                          const std::string& w) {
    const double bound = kParallaxMaxWidths * camera.width;
    if (std::abs(p) <= bound) return;
    throw Error(w, "parallax of rig '" + rig.name + "' at " + end + " " + num(z) + " is " + num(p) +
                       " px, beyond " + num(kParallaxMaxWidths) + " image widths (" + num(bound) +
                       " px): check its interaxial (" + num(rig.interaxial) + ") and HIT (" +
                       num(rig.hit_px) + " px)");
}
}  // namespace

std::vector<std::string> validate_blends(const Camera& camera, const std::vector<Rig>& rigs,
                                         const std::vector<BlendSettings>& blends,
                                         bool allow_inconsistent, const std::string& where) {
    std::vector<std::string> warnings;
    std::string list = json_path(where, "blends");
    if (rigs.empty()) throw Error(json_path(where, "rigs"), "must list at least one rig");
    if (blends.size() != rigs.size() - 1)
        throw Error(list, "must have one blend per pair of neighbouring rigs: " +
                              std::to_string(rigs.size()) + " rigs need " +
                              std::to_string(rigs.size() - 1) + ", got " +
                              std::to_string(blends.size()));
    for (size_t m = 0; m < blends.size(); ++m) {
        const BlendSettings& b = blends[m];
        std::string w = json_path(where, "blends[" + std::to_string(m) + "]");
        for (auto [key, v] : {std::pair{"start", b.start}, std::pair{"end", b.end},
                              std::pair{"ratio", b.ratio}, std::pair{"tension", b.tension}})
            if (!std::isfinite(v)) throw Error(json_path(w, key), "must be finite");
        if (!(b.start > 0)) throw Error(json_path(w, "start"), "must be > 0, got " + num(b.start));
        // A blend's depths are compared with the samples' 32-bit depths; beyond a float's range
        // its tap paths overflow (a shift of INT_MIN at end = 1e308).
        if (b.end > kMaxBlendDepth)
            throw Error(json_path(w, "end"), "must be at most " + num(kMaxBlendDepth) +
                                                 " (the largest 32-bit float depth), got " +
                                                 num(b.end));
        if (!(b.start < b.end))
            throw Error(w,
                        "start (" + num(b.start) + ") must be less than end (" + num(b.end) + ")");
        if (m > 0 && blends[m - 1].end > b.start)
            throw Error(w, "start (" + num(b.start) + ") must not be less than the end of blends[" +
                               std::to_string(m - 1) + "] (" + num(blends[m - 1].end) +
                               "): blends are listed near to far and must not overlap");
        if (!(b.tension > 0 && b.tension <= 1))
            throw Error(json_path(w, "tension"), "must be in (0, 1], got " + num(b.tension));
        if (!(b.ratio >= 1 / kBlendRatioMax && b.ratio <= kBlendRatioMax))
            throw Error(json_path(w, "ratio"), "must be in [" + num(1 / kBlendRatioMax) + ", " +
                                                   num(kBlendRatioMax) + "], got " + num(b.ratio));

        double p_start = rigs[m].parallax(camera, b.start);
        double p_end = rigs[m + 1].parallax(camera, b.end);
        check_parallax_bound(camera, rigs[m], "start", b.start, p_start, w);
        check_parallax_bound(camera, rigs[m + 1], "end", b.end, p_end, w);
        if (!(p_start < p_end)) {
            std::string what = "not disparity-consistent: parallax of rig '" + rigs[m].name +
                               "' at start " + num(b.start) + " is " + px(p_start) +
                               ", not less than that of rig '" + rigs[m + 1].name + "' at end " +
                               num(b.end) + ", " + px(p_end) +
                               " (the composite's depth would reverse)";
            if (!allow_inconsistent) throw Error(w, what + "; --allow-inconsistent to proceed");
            warnings.push_back(Error(w, what).what());
        }
    }
    return warnings;
}

std::vector<ClipPlanes> clip_planes_of_blends(const std::vector<BlendSettings>& blends) {
    std::vector<ClipPlanes> planes(blends.size() + 1);
    for (size_t m = 0; m < blends.size(); ++m) {
        planes[m].far = blends[m].end;
        planes[m + 1].near = blends[m].start;
    }
    return planes;
}

}  // namespace multirig
