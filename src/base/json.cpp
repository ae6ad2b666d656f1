#include "multirig/base/json.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "multirig/base/echoed.h"
#include "multirig/base/error.h"
#include "multirig/base/key_curve.h"
#include "multirig/base/regular_file.h"

namespace multirig {
using nlohmann::json;

std::string json_path(const std::string& where, const std::string& key) {
    if (where.empty()) return key;
    if (where.back() == ':') return where + " " + key;
    return where + "." + key;
}

namespace {
// Every exception of nlohmann's parser (a syntax error, out_of_range.406 for a number beyond
// double), without its "[json.exception.x.n] " prefix.
[[noreturn]] void throw_invalid_json(const std::string& file, const json::exception& e) {
    std::string what = e.what();
    if (what.rfind("[json.exception.", 0) == 0) what.erase(0, what.find("] ") + 2);
    // The parser quotes the token it stopped at, whole: a 5,000,000-digit number made a 5 MB line.
    if (what.size() > 160) what = what.substr(0, 160) + "...";
    throw Error(file, "invalid JSON: " + printable(what));
}

// nlohmann keeps the last of duplicate keys; a config that says a thing twice is refused instead.
// The parser's events are followed with a stack of open objects and arrays, to name the key's
// JSON path ("rigs[1].name").
constexpr size_t kMaxJsonDepth = 64;
// The longest list read: five times a value keyed on every frame (kKeysMax), fifty times Slurm's
// default largest job array. A hostile list of millions is refused as it is read, before it is
// held in memory (a million keys would hold 500 MB).
constexpr size_t kMaxJsonArray = 5 * kKeysMax;

class DuplicateKeyCheck {
public:
    explicit DuplicateKeyCheck(std::string file) : file_(std::move(file)) {}

    bool operator()(int /*depth*/, json::parse_event_t event, const json& parsed) {
        using E = json::parse_event_t;
        switch (event) {
            case E::object_start:
            case E::array_start:
                // Each level's path holds its parents': without a bound, 100,000 nested arrays
                // took minutes and gigabytes.
                if (open_.size() >= kMaxJsonDepth)
                    throw Error(file_, "nested deeper than " + std::to_string(kMaxJsonDepth) +
                                           " levels (no shot, scene or rigs file needs that)");
                open_.push_back({event == E::object_start, 0, {}, {}});
                break;
            case E::object_end:
            case E::array_end:
                open_.pop_back();
                next_element();
                break;
            case E::key: {
                Open& o = open_.back();
                o.key = parsed.get<std::string>();
                if (!o.keys.insert(o.key).second) throw Error(path(), "duplicate key");
                break;
            }
            case E::value: next_element(); break;
        }
        return true;
    }

private:
    // No path is kept per level: a list of 50,000 small arrays made 50,000 path strings, which
    // took the refusal of a million keys past its memory bound under AddressSanitizer.
    struct Open {
        bool object;
        size_t index;  // the current element of an array
        std::set<std::string> keys;
        std::string key;  // the current key of an object
    };
    // The JSON path of the current element or key of the first `levels` open levels.
    std::string path(size_t levels) const {
        std::string where = file_ + ":";
        for (size_t i = 0; i < levels; ++i) {
            const Open& o = open_[i];
            if (o.object) {
                where = json_path(where, printable(o.key));
                continue;
            }
            if (where.back() == ':') where += ' ';
            where.append("[").append(std::to_string(o.index)).append("]");
        }
        return where;
    }
    std::string path() const { return path(open_.size()); }
    void next_element() {
        if (open_.empty() || open_.back().object) return;
        if (++open_.back().index > kMaxJsonArray)
            throw Error(path(open_.size() - 1), "lists more than " +
                                                    std::to_string(kMaxJsonArray) +
                                                    " elements (no shot, scene or rigs file "
                                                    "needs that)");
    }
    std::string file_;
    std::vector<Open> open_;
};

// The one parse of every config (shot, scene, rigs): syntax errors name the file, duplicate keys
// their JSON path.
json parse_config(std::string_view text, const std::string& file) {
    try {
        return json::parse(text, DuplicateKeyCheck(file));
    } catch (const json::exception& e) {
        throw_invalid_json(file, e);
    }
}

}  // namespace

json load_json_file(const std::string& path) {
    // A FIFO or a device is refused before it is read (regular_file.h): it would hang the run.
    return parse_config(read_regular_file(path, kJsonFileMaxBytes, "a shot, scene or rigs file"),
                        path);
}

json parse_json_text(std::string_view text, std::string file) {
    if (!file.empty() && file.back() == ':') file.pop_back();
    return parse_config(text, file);
}

void json_check_keys(const json& j, const std::vector<std::string>& allowed,
                     const std::string& where) {
    if (!j.is_object()) throw Error(where, "must be a JSON object");
    for (auto it = j.begin(); it != j.end(); ++it) {
        bool known = false;
        for (const auto& a : allowed) known = known || a == it.key();
        if (!known) throw Error(json_path(where, printable(it.key())), "unknown key");
    }
}

double json_number(const json& j, const std::string& key, const std::string& where) {
    if (!j.is_object() || !j.contains(key)) throw Error(json_path(where, key), "missing");
    const json& v = j.at(key);
    if (!v.is_number()) throw Error(json_path(where, key), "must be a number");
    double d = v.get<double>();
    if (!std::isfinite(d)) throw Error(json_path(where, key), "must be finite");
    return d;
}

double json_number_or(const json& j, const std::string& key, double fallback,
                      const std::string& where) {
    if (!j.is_object() || !j.contains(key)) return fallback;
    return json_number(j, key, where);
}

bool json_bool_or(const json& j, const std::string& key, bool fallback, const std::string& where) {
    if (!j.is_object() || !j.contains(key)) return fallback;
    const json& v = j.at(key);
    if (!v.is_boolean()) throw Error(json_path(where, key), "must be true or false");
    return v.get<bool>();
}

std::string json_string(const json& j, const std::string& key, const std::string& where) {
    if (!j.is_object() || !j.contains(key)) throw Error(json_path(where, key), "missing");
    const json& v = j.at(key);
    if (!v.is_string()) throw Error(json_path(where, key), "must be a string");
    return v.get<std::string>();
}

std::string json_string_or(const json& j, const std::string& key, const std::string& fallback,
                           const std::string& where) {
    if (!j.is_object() || !j.contains(key)) return fallback;
    return json_string(j, key, where);
}

}  // namespace multirig
