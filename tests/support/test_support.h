// Helpers shared by the tests: temporary folders, the shipped data, running the CLI.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace multirig::test {

/// The peak memory a refused bad input may cost a CLI process (the hostile-input tests): a
/// refusal takes a few MiB beside the process's own. Under AddressSanitizer the process starts
/// larger (its shadow memory and allocator, and it maps the libraries' too: cpp-httplib's OpenSSL
/// and brotli since the CLI links `multirig tune`), 101-118 MiB measured, so it gets 160 MiB; a
/// file that made the process allocate its declared size would still take gigabytes.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr double kRefusalMaxMiB = 160.0;
#else
inline constexpr double kRefusalMaxMiB = 100.0;
#endif

/// tests/data of the project: real files from outside the project (tests/data/README.md).
/// A test that needs one of them fails, naming it, when it is missing: it never skips.
std::filesystem::path data_dir();

/// A fresh empty folder, removed when the object goes away.
class TempDir {
  public:
    TempDir();
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const std::filesystem::path& path() const { return path_; }
    std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

  private:
    std::filesystem::path path_;
};

struct RunResult {
    int exit_code = -1;
    std::string out;  ///< stdout
    std::string err;  ///< stderr
};

/// Runs the built `multirig` CLI with the given argument string (shell-quoted by the caller),
/// with a timeout in seconds (the run is killed and exit_code is 124 past it).
RunResult run_cli(const std::string& args, int timeout_seconds = 60);

/// Runs any shell command the same way (for oiiotool and the like).
RunResult run_shell(const std::string& command, int timeout_seconds = 60);

/// True when `program` is on PATH.
bool have_program(const std::string& program);

/// Files in a folder (names only), sorted.
std::vector<std::string> list_dir(const std::filesystem::path& dir);

/// A shot of the demo's castle rigs (fg: interaxial 0.2, convergence 10; bg: 1.0, 30) over the
/// renders `multirig render --scene castle` wrote into `renders` (<rig>.<eye>.exr, the name as
/// given: relative names are the shot's), blended over [20, 60), with `output`.
nlohmann::json castle_shot(const std::string& renders, const nlohmann::json& output);

}  // namespace multirig::test
