// TuneSession's Save and Save as (tune_session.h): the shot file's bytes with only the changed
// blend values edited, checked by the shot's own parser.
#include "multirig/app/tune/tune_session.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <tuple>

#include "multirig/base/echoed.h"
#include "multirig/base/error.h"
#include "multirig/base/json.h"
#include "multirig/base/regular_file.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/frame_outputs.h"
#include "multirig/pipeline/frame_rigs.h"

namespace multirig {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The indent of a JSON file's text (the spaces before its second line's first key), for a Save
// that changes as few bytes as it can; -1 (one line) when it has no line break inside.
int json_indent(const std::string& text) {
    const size_t nl = text.find('\n');
    if (nl == std::string::npos || nl + 1 >= text.size()) return -1;
    size_t k = nl + 1;
    while (k < text.size() && text[k] == ' ') ++k;
    return int(k - nl - 1);
}

// Where the values of a JSON text lie, so that Save changes the bytes of the values it changes and
// nothing else (the file's layout, comments in strings, number spellings stay). The text is valid
// JSON (parsed before); every loop still stops at its end.
class JsonSpans {
  public:
    explicit JsonSpans(const std::string& text) : t_(text) {}
    struct Span {
        size_t begin = 0, end = 0;
    };
    /// The value that starts at or after `at`.
    Span value(size_t at) const {
        size_t i = skip_space(at);
        const size_t b = i;
        i = skip_value(i);
        return {b, i};
    }
    /// The members of the object at `object`: (key, value span), in order.
    std::vector<std::pair<std::string, Span>> members(Span object) const {
        std::vector<std::pair<std::string, Span>> out;
        size_t i = skip_space(object.begin + 1);
        while (i < object.end && t_[i] == '"') {
            const size_t k = skip_string(i);
            const std::string key = json::parse(t_.substr(i, k - i)).get<std::string>();
            i = skip_space(k) + 1;  // ':'
            const Span v = value(i);
            out.emplace_back(key, v);
            i = skip_space(v.end);
            if (i < object.end && t_[i] == ',') i = skip_space(i + 1);
        }
        return out;
    }
    /// The elements of the array at `array`.
    std::vector<Span> elements(Span array) const {
        std::vector<Span> out;
        size_t i = skip_space(array.begin + 1);
        while (i < array.end && t_[i] != ']') {
            out.push_back(value(i));
            i = skip_space(out.back().end);
            if (i < array.end && t_[i] == ',') ++i;
        }
        return out;
    }

  private:
    size_t skip_space(size_t i) const {
        while (i < t_.size() && std::isspace(static_cast<unsigned char>(t_[i]))) ++i;
        return i;
    }
    size_t skip_string(size_t i) const {
        for (++i; i < t_.size() && t_[i] != '"'; ++i)
            if (t_[i] == '\\') ++i;
        return std::min(t_.size(), i + 1);
    }
    size_t skip_value(size_t i) const {
        if (i >= t_.size()) return i;
        if (t_[i] == '"') return skip_string(i);
        if (t_[i] == '{' || t_[i] == '[') {
            int depth = 0;
            for (; i < t_.size(); ++i) {
                const char c = t_[i];
                if (c == '"')
                    i = skip_string(i) - 1;
                else if (c == '{' || c == '[')
                    ++depth;
                else if ((c == '}' || c == ']') && --depth == 0)
                    return i + 1;
            }
            return i;
        }
        while (i < t_.size() && !std::strchr(",}] \t\r\n", t_[i])) ++i;
        return i;
    }
    const std::string& t_;
};

// `text` with blends[m][key] = value for each edit, changing only those values' bytes (a key
// the blend lacks is added after its last member, laid out as that member is).
std::string edit_blend_keys(const std::string& text,
                            const std::vector<std::tuple<size_t, std::string, json>>& edits) {
    const JsonSpans spans(text);
    const JsonSpans::Span root = spans.value(0);
    JsonSpans::Span blends{};
    for (const auto& [key, span] : spans.members(root))
        if (key == "blends") blends = span;
    const auto list = spans.elements(blends);
    struct Replace {
        size_t at, length;
        std::string with;
    };
    std::vector<Replace> out;
    for (const auto& edit : edits) {
        // Not a structured binding: clang 14 (the fuzz build) cannot capture one in a lambda.
        const size_t m = std::get<0>(edit);
        const std::string& key = std::get<1>(edit);
        const json& value = std::get<2>(edit);
        const auto members = spans.members(list.at(m));
        const auto hit = std::find_if(members.begin(), members.end(),
                                      [&](const auto& kv) { return kv.first == key; });
        if (hit != members.end()) {
            out.push_back({hit->second.begin, hit->second.end - hit->second.begin, value.dump()});
            continue;
        }
        std::string sep = ", ";
        size_t at = list.at(m).begin + 1;
        if (!members.empty()) {
            // The layout of the last member: the spaces (and line break) before its key.
            const size_t key_at = text.rfind('"', text.rfind(':', members.back().second.begin) - 1);
            const size_t q = text.rfind('"', key_at - 1);
            size_t ws = q;
            while (ws > 0 && std::isspace(static_cast<unsigned char>(text[ws - 1]))) --ws;
            const std::string before = text.substr(ws, q - ws);
            sep = "," + (before.empty() ? std::string(" ") : before);
            at = members.back().second.end;
        } else {
            sep = "";
        }
        out.push_back({at, 0, sep + json(key).dump() + ": " + value.dump()});
    }
    std::sort(out.begin(), out.end(),
              [](const Replace& a, const Replace& b) { return a.at > b.at; });
    std::string result = text;
    for (const Replace& r : out) result.replace(r.at, r.length, r.with);
    return result;
}

std::vector<std::string> split_lines(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

}  // namespace

TuneSession::SaveDraft TuneSession::draft_save(const std::vector<BlendSettings>& blends,
                                               const std::vector<ShotKey>& keys,
                                               const std::string& name) const {
    SaveDraft d;
    d.blends = blends;
    d.keys = keys;
    d.file = file_shot_->file;
    if (!name.empty()) {
        // Save as: a bare name beside the shot file, under the output rules (docs/shot-file.md).
        if (name.find('/') != std::string::npos || name == "." || name == "..")
            throw Error("save as",
                        "a bare file name in the shot's folder, not a path: " + echoed(name));
        check_output_name(name, {".json"}, "save as");
        d.file = (fs::path(file_shot_->file).parent_path() / name).string();
        ShotFiles files = shot_files(*file_shot_, frame_);
        files.outputs.push_back({"save as", d.file, name});
        check_distinct_files(files.outputs, files.inputs);
        std::error_code ec;
        if (fs::exists(d.file, ec))
            throw Error("save as", echoed(name) + " exists: Save as writes a new shot file");
    }
    const std::string before =
        read_regular_file(file_shot_->file, kJsonFileMaxBytes, "a shot file");
    nlohmann::ordered_json j;
    try {
        j = nlohmann::ordered_json::parse(before);
    } catch (const nlohmann::json::exception&) {
        throw Error(file_shot_->file, "is no longer valid JSON: it changed since tune read it");
    }
    if (!j.contains("blends") || !j["blends"].is_array() || j["blends"].size() != blends.size())
        throw Error(file_shot_->file, "its blends changed since tune read it");
    std::vector<std::tuple<size_t, std::string, json>> edits;
    for (size_t m = 0; m < blends.size(); ++m) {
        const json now = blend_settings_json(blends[m]), was = blend_settings_json(saved_[m]);
        for (const auto& [key, value] : now.items()) {
            if (keyed_edit(m, key, blends[m], keys, edits, d.changed)) continue;
            if (value == was.at(key)) continue;
            edits.emplace_back(m, key, value);
            d.changed.push_back("blends[" + std::to_string(m) + "]." + key + ": " +
                                was.at(key).dump() + " -> " + value.dump());
        }
    }
    for (const auto& [m, key, value] : edits) j["blends"][m][key] = value;
    // The file's own bytes with only the changed values edited; should that not read back as
    // the intended JSON (it always should), the whole file laid out again instead.
    d.text = edit_blend_keys(before, edits);
    try {
        if (nlohmann::ordered_json::parse(d.text) != j) d.text = j.dump(json_indent(before)) + "\n";
    } catch (const nlohmann::json::exception&) {
        d.text = j.dump(json_indent(before)) + "\n";
    }
    // The shot's own parser has the last word on what is written.
    const Shot check = parse_shot(json::parse(d.text), d.file, frame_);
    validate_shot(check, options().allow_inconsistent);
    // Every frame of the range, its keys evaluated, as composite checks them before a run.
    validate_shot_frames(check, frames(), options().allow_inconsistent);
    d.diff = line_diff(before, d.text);
    return d;
}

void TuneSession::save(const SaveDraft& draft) {
    write_text_file(draft.file, draft.text);
    saved_ = draft.blends;
    file_shot_->file = draft.file;
    file_shot_->blends = draft.blends;
    std::vector<ShotKey> keys = draft.keys;
    for (const ShotKey& k : file_shot_->keys)
        if (k.owner == KeyOwner::Rig) keys.push_back(k);
    file_shot_->keys = keys;
}

// blends[m].key when it is keyed in the file or by the page: its edit when its keys changed
// (the keys, or the number when the page no longer keys it); false when it is keyed by neither.
bool TuneSession::keyed_edit(size_t m, const std::string& key, const BlendSettings& blend,
                             const std::vector<ShotKey>& keys,
                             std::vector<std::tuple<size_t, std::string, json>>& edits,
                             std::vector<std::string>& changed) const {
    const ShotKey* now = find_key(keys, KeyOwner::Blend, m, key);
    const ShotKey* was = find_key(file_shot_->keys, KeyOwner::Blend, m, key);
    if (!now && !was) return false;
    if (now && was && now->curve == was->curve) return true;
    const json value = now ? json(key_curve_json(now->curve)) : blend_settings_json(blend).at(key);
    const json old = was ? json(key_curve_json(was->curve))
                         : blend_settings_json(saved_.at(m)).at(key);
    edits.emplace_back(m, key, value);
    changed.push_back("blends[" + std::to_string(m) + "]." + key + ": " + old.dump() + " -> " +
                      value.dump());
    return true;
}

std::string line_diff(const std::string& before, const std::string& after) {
    const std::vector<std::string> a = split_lines(before), b = split_lines(after);
    // Longest common subsequence of lines; shot files are a few hundred lines at most.
    if (a.size() * b.size() > size_t(4) << 20) return "(too long to compare)\n";
    std::vector<std::vector<int>> l(a.size() + 1, std::vector<int>(b.size() + 1, 0));
    for (size_t i = a.size(); i-- > 0;)
        for (size_t k = b.size(); k-- > 0;)
            l[i][k] = a[i] == b[k] ? l[i + 1][k + 1] + 1 : std::max(l[i + 1][k], l[i][k + 1]);
    std::string out;
    size_t i = 0, k = 0;
    bool in_change = false;
    while (i < a.size() || k < b.size()) {
        if (i < a.size() && k < b.size() && a[i] == b[k]) {
            in_change = false;
            ++i, ++k;
            continue;
        }
        if (!in_change) {
            out += "@@ line " + std::to_string(i + 1) + "\n";
            if (i > 0) out += "  " + a[i - 1] + "\n";
            in_change = true;
        }
        if (k >= b.size() || (i < a.size() && l[i + 1][k] >= l[i][k + 1]))
            out += "- " + a[i++] + "\n";
        else
            out += "+ " + b[k++] + "\n";
    }
    return out;
}

}  // namespace multirig
