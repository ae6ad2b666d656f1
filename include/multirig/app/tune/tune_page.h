// The page of `multirig tune` (src/app/tune/page/: index.html, tune.css, tune.js, tune_keys.js,
// tune_qc.js), built into the binary at build time (cmake/embed_files.cmake), so that it works
// offline and fetches nothing: the server (tune_server.h) serves these bytes and nothing else.
#pragma once

#include <optional>
#include <string_view>

namespace multirig {

/// The bytes of the page's file `name` ("index.html", "tune.css", "tune.js",
/// "tune_keys.js", "tune_qc.js"), or nullopt.
std::optional<std::string_view> tune_page_asset(std::string_view name);

}  // namespace multirig
