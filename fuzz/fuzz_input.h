// Shared by the libFuzzer harnesses (fuzz/*_fuzzer.cpp): how an input reaches the library and
// which outcomes are findings.
//
// - The library's public entry points for files take a path, so an input is written to one file
//   per process, in a folder under $TMPDIR (scripts/fuzz.sh points TMPDIR at its scratch folder),
//   removed at exit.
// - multirig::Error is the expected refusal of a bad input. Any other exception is a finding: it
//   is printed with its type and the process aborts, so libFuzzer saves the input as a crash.
//   Crashes, sanitizer reports, leaks, allocations above -malloc_limit_mb and timeouts are
//   reported by libFuzzer itself.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>
#include <typeinfo>

#include "multirig/base/error.h"

namespace multirig::fuzz {

/// Writes the input to `<scratch>/<name>` and returns that path (the same path on every call).
inline const std::string& write_input(const std::string& name, const uint8_t* data, size_t size) {
    namespace fs = std::filesystem;
    static const fs::path folder = [] {
        fs::path p = fs::temp_directory_path() / ("multirig-fuzz-" + std::to_string(getpid()));
        fs::create_directories(p);
        std::atexit([] {
            std::error_code ec;
            fs::remove_all(folder, ec);
        });
        return p;
    }();
    static std::string path;
    path = (folder / name).string();
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f || (size && std::fwrite(data, 1, size, f) != size) || std::fclose(f) != 0) {
        std::perror(path.c_str());  // the harness's own failure, not a finding about the input
        std::exit(1);
    }
    return path;
}

/// Runs `fn`; multirig::Error is a refusal (returns false), success returns true, any other
/// exception aborts with its type and message.
template <typename Fn>
bool refuses_or_runs(Fn&& fn) {
    try {
        fn();
        return true;
    } catch (const Error&) {
        return false;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "FINDING: exception other than multirig::Error: %s: %s\n",
                     typeid(e).name(), e.what());
        std::abort();
    } catch (...) {
        std::fprintf(stderr, "FINDING: exception of an unknown type\n");
        std::abort();
    }
}

inline std::string_view as_text(const uint8_t* data, size_t size) {
    return {reinterpret_cast<const char*>(data), size};
}

}  // namespace multirig::fuzz
