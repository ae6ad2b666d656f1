// Errors that reach the user: a bad file, a bad config value, inconsistent rigs.
//
// The library never exits and never prints; it throws multirig::Error, whose message is
// "<where>: <what is wrong>" (where = a file name or a JSON path such as "rigs[1].interaxial").
// The CLI catches it, prints "multirig: <message>" on one line and exits with code 2.
// Internal invariants use assert(); they are bugs, not user errors.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace multirig {

/// Bytes from a file, safe to print: every byte outside printable ASCII becomes \xNN, so that no
/// control character (a terminal escape) in a name or attribute reaches the user's terminal.
std::string printable(std::string_view bytes);

/// A number for a message, compact (printf's %g: "1e+308", "0.25", "56.25"), never 310 digits.
std::string format_number(double v);

class Error : public std::runtime_error {
public:
    Error(std::string where, std::string what)
        : std::runtime_error(message(where, what)),
          where_(std::move(where)),
          what_(std::move(what)) {}

    /// The file name or config path the error is about (may be empty).
    const std::string& where() const { return where_; }
    /// What is wrong, without the location.
    const std::string& problem() const { return what_; }

private:
    static std::string message(std::string where, const std::string& what) {
        if (!where.empty() && where.back() == ':') where.pop_back();  // a file's root object
        return where.empty() ? what : where + ": " + what;
    }
    std::string where_;
    std::string what_;
};

}  // namespace multirig
