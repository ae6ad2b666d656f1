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

}  // namespace multirig::cli

#define MULTIRIG_REGISTER_COMMAND(name, setup) \
    static const ::multirig::cli::CommandRegistration multirig_command_##name(#name, setup)
