// Each CLI command lives in its own cli/cmd_<name>.cpp and registers itself here, so that adding
// a command never touches main.cpp. A command's callback throws multirig::Error for bad input;
// main() prints "multirig: <message>" and exits with 2.
#pragma once

#include <CLI/CLI.hpp>

namespace multirig::cli {

using CommandSetup = void (*)(CLI::App& app);

struct CommandRegistration {
    CommandRegistration(const char* name, CommandSetup setup);
};

/// Prints a warning line "multirig: warning: <text>" on stderr.
void warn(const std::string& text);

/// The one place the CLI resolves `--threads` (`option` names it in errors): N > 0 as given, 0 the
/// process's CPU allowance (affinity mask and cgroup quota, base/threads.h). As the application it
/// also sizes OpenEXR's global pool (used by the C++ writers) to that count, once. Returns it.
int use_threads(int requested, const char* option = "--threads");

}  // namespace multirig::cli

#define MULTIRIG_REGISTER_COMMAND(name, setup) \
    static const ::multirig::cli::CommandRegistration multirig_command_##name(#name, setup)
