// The JSON of every file the project reads (shots, scenes, rigs files, stamps, farm records):
// one parse with the caps that protect it (size, nesting depth, duplicate keys, numbers beyond a
// double) and errors that name the file and the JSON path; and the field helpers the readers
// share. Its home is base/, so that any layer reads JSON through it without a domain header.
#pragma once

#include <cstddef>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace multirig {

/// JSON paths in messages: "<file>: <path>", e.g. "shot.json: rigs[1].interaxial". A `where` that
/// ends with ':' is a file's root object; json_path() appends a key to a `where`.
std::string json_path(const std::string& where, const std::string& key);

/// The largest shot, scene or rigs file read (64 MiB; real ones are a few KiB).
inline constexpr size_t kJsonFileMaxBytes = size_t(64) << 20;

/// Reads and parses a JSON file; a missing file, a file over kJsonFileMaxBytes (refused before it
/// is read whole), a syntax error or a number beyond the range of double (1e999) is an Error
/// naming the file; a key given twice in one object is an Error naming its JSON path
/// ("shot.json: rigs[1].name: duplicate key").
nlohmann::json load_json_file(const std::string& path);
/// Parses JSON text, with the errors of load_json_file naming `file` (a trailing ':' is dropped).
nlohmann::json parse_json_text(std::string_view text, std::string file);

/// Field helpers shared by the config readers: each throws Error("<where>.<key>", ...).
double json_number(const nlohmann::json& j, const std::string& key, const std::string& where);
double json_number_or(const nlohmann::json& j, const std::string& key, double fallback,
                      const std::string& where);
bool json_bool_or(const nlohmann::json& j, const std::string& key, bool fallback,
                  const std::string& where);
std::string json_string(const nlohmann::json& j, const std::string& key, const std::string& where);
std::string json_string_or(const nlohmann::json& j, const std::string& key,
                           const std::string& fallback, const std::string& where);
/// Rejects keys not in `allowed` (a typo in a config must not be silently ignored).
void json_check_keys(const nlohmann::json& j, const std::vector<std::string>& allowed,
                     const std::string& where);

}  // namespace multirig
