// What the user asks of one blend interval (design.md 3.1-3.3), and its validation.
//
// A shot with N rigs (near to far) has N-1 blend intervals; interval m, [start, end) in scene
// units along z, joins rig m (its "near" side) to rig m+1 (its "far" side).
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <span>
#include <string>
#include <vector>

#include "multirig/stereo/camera.h"

namespace multirig {

/// The cast ray's shape inside the interval (design.md 3.1).
enum class RayShape {
    Linear,  ///< straight segment C0-C3: monotone parallax, C0 only at the ends
    Bezier,  ///< cubic Bezier tangent to both rigs' rays: C1 at the ends (default)
    Hard,    ///< no blend: rig m's ray up to (start+end)/2, rig m+1's from there (comparison)
};
/// Blend weights as a function of u = (z - start)/(end - start) (design.md 3.3).
enum class WeightCurve {
    Linear,  ///< w_far = u
    Smooth,  ///< w_far = u^2 (3 - 2u)
};
/// How the two rigs' samples are combined (design.md 3.3).
enum class AlphaMode {
    Mix,    ///< depth-varying mix of the rigs' views, one transmittance per rig (default)
    Paper,  ///< the paper: a' = w a, c' = w c
};
/// How a blend curve reads a rig's columns (design.md 3.6).
enum class Resample {
    Linear,   ///< two-tap tent between the neighbouring pixel centres: sub-pixel parallax (default)
    Nearest,  ///< whole samples of the column the curve lies in (design.md 3.2, the paper)
};

struct BlendSettings {
    double start = 0;  ///< za, scene units, > 0
    double end = 0;    ///< zb > za; the interval is [start, end)
    RayShape shape = RayShape::Bezier;
    double ratio = 1.0;          ///< |C0C1| / |C2C3| along z, > 0 (bezier only)
    double tension = 2.0 / 3.0;  ///< in (0, 1]; l1 + l2 = tension (bezier only)
    WeightCurve weights = WeightCurve::Linear;
    AlphaMode alpha = AlphaMode::Mix;
    Resample resample = Resample::Linear;
    /// Renormalize the weights at each depth over the rig views that know it (design.md 3.6);
    /// false: over the views whose column is in the frame (the frame-edge rule alone).
    bool visibility = true;

    /// `hard` has no blend curve: neither resample nor visibility applies to it (design.md 3.6).
    bool linear_taps() const { return shape != RayShape::Hard && resample == Resample::Linear; }
    bool view_visibility() const { return shape != RayShape::Hard && visibility; }

    std::string to_string() const;
};

const char* to_string(RayShape);
const char* to_string(WeightCurve);
const char* to_string(AlphaMode);
const char* to_string(Resample);

/// Parse the config spellings ("linear", "bezier", "hard"; "linear", "smooth"; "mix", "paper";
/// "linear", "nearest").
/// Anything else throws Error(where, "must be one of linear, bezier, hard") (resp. the others).
RayShape parse_ray_shape(const std::string& text, const std::string& where);
WeightCurve parse_weight_curve(const std::string& text, const std::string& where);
AlphaMode parse_alpha_mode(const std::string& text, const std::string& where);
Resample parse_resample(const std::string& text, const std::string& where);

/// One blend object of a config: {"start", "end", optional "shape", "ratio", "tension",
/// "weights", "alpha", "resample", "visibility"} (defaults as in BlendSettings). `where` is the
/// JSON path of `j`, e.g. "shot.json: blends[0]". Checks types and unknown keys only; ranges are
/// validate_blends' job.
BlendSettings parse_blend_settings(const nlohmann::json& j, const std::string& where);
/// The same object back, every key given (what --stats and the report print of a blend).
nlohmann::json blend_settings_json(const BlendSettings& b);

/// One key of a blend object, as the shot file spells it. blend_keys() is THE list of them: the
/// parser, the JSON writer, BlendSettings::to_string, the outputs' multirig:blendM.* attributes
/// and analyze's text and JSON all go through it, so that a new key cannot miss one of them
/// (BlendKeys.EveryKeyReachesEveryPlace checks each).
/// How a control edits a blend key (`multirig tune` builds its controls from the table).
enum class BlendKeyKind {
    Depth,   ///< a depth in scene units, on the shot's depth scale
    Choice,  ///< one of `choices`
    Log,     ///< a number on a log scale over [min, max]
    Linear,  ///< a number over [min, max]
    Bool,
};
const char* to_string(BlendKeyKind kind);

struct BlendKey {
    const char* name;
    bool required;     ///< start and end; the others have BlendSettings' defaults
    bool bezier_only;  ///< applies to the bezier shape alone (ratio, tension)
    /// The key's value in `b`: a number, a string or a bool, as the shot file writes it.
    nlohmann::json (*value)(const BlendSettings& b);
    /// Reads the key of object `j` (absent: left as it is) into `b`; Error names where.key.
    void (*read)(const nlohmann::json& j, const std::string& where, BlendSettings& b);
    BlendKeyKind kind;
    const char* choices;  ///< Choice: the spellings, comma-separated; else ""
    /// Log, Linear: a control's range, within what validate_blends accepts (a typed value may
    /// go beyond it up to those bounds).
    double min, max;
};
/// Every blend key, in the order docs/shot-file.md lists them.
std::span<const BlendKey> blend_keys();
/// The table as the tune page reads it: [{key, kind, required, bezier_only, choices?, min?,
/// max?}, ...].
nlohmann::json blend_keys_json();
/// A key's value as text: numbers as a stream prints them, strings bare, bools true/false.
std::string blend_value_text(const nlohmann::json& value);

/// The bounds validate_blends puts on a blend: ratio in [1/kBlendRatioMax, kBlendRatioMax]; the
/// parallax of each rig at its end of the blend within kParallaxMaxWidths image widths.
inline constexpr double kBlendRatioMax = 1000;
inline constexpr double kParallaxMaxWidths = 4;

/// Validates a blend list for `rigs` (near to far) on `camera`:
///   blends.size() == rigs.size() - 1; start > 0; start < end; end_m <= start_{m+1};
///   0 < tension <= 1; ratio within the bound above; all values finite;
///   |p_m(start_m)| and |p_{m+1}(end_m)| <= kParallaxMaxWidths * W (always an error: the work of
///   a cast ray grows with its parallax);
///   disparity consistency p_m(start_m) < p_{m+1}(end_m) (design.md 2; one number for both eyes).
/// Violations throw Error naming json_path(where, "blends[m]") (plus ".start", ".tension", ...
/// where one field is at fault); an inconsistent blend's message gives both parallaxes in pixels.
/// With allow_inconsistent, inconsistency is not an error: one warning string per inconsistent
/// blend is returned instead (the caller prints them). Other violations always throw.
/// `where` is the path of the object holding "blends" (e.g. "shot.json:"), as in rig_config.h.
std::vector<std::string> validate_blends(const Camera& camera, const std::vector<Rig>& rigs,
                                         const std::vector<BlendSettings>& blends,
                                         bool allow_inconsistent, const std::string& where);

/// The clipping planes of a shot's rigs from its blends (design.md 2): rig m renders
/// [za_{m-1}, zb_m), the first from 0, the last to infinity (the paper's near2 = za, far1 = zb).
/// One entry per rig: blends.size() + 1.
std::vector<ClipPlanes> clip_planes_of_blends(const std::vector<BlendSettings>& blends);

}  // namespace multirig
