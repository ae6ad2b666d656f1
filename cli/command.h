// Each CLI command lives in its own cli/cmd_<name>.cpp and registers itself here, so that adding
// a command never touches main.cpp. A command's callback throws multirig::Error for bad input;
// main() prints "multirig: <message>" and exits with 2.
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include "multirig/base/cancel.h"
#include "multirig/io/display_transform.h"

namespace multirig::cli {

using CommandSetup = void (*)(CLI::App& app);

struct CommandRegistration {
    CommandRegistration(const char* name, CommandSetup setup);
};

/// Thrown by a command whose work is done to end the process with `code` (a verdict, as
/// `multirig qc` gives 1 for a shot outside its limits); main() prints nothing for it.
struct ExitWith {
    int code = 0;
};

/// Prints a warning line "multirig: warning: <text>" on stderr.
void warn(const std::string& text);

/// The flag a command's job checks between blocks of rows (base/cancel.h). A command that passes
/// it on calls this first: from then on SIGINT and SIGTERM set it (to the signal's number)
/// instead of ending the process, and main() reports the Cancelled job in one line and exits
/// 128 + the signal (130, 143). A second signal ends the process at once, after unlinking every
/// temporary file (io/output_file.h). Commands that do not call it end on the signal, their
/// temporaries removed first. Signals the caller ignores (nohup) stay ignored.
const CancelFlag* stop_on_signals();

/// A validator for options whose value may not be empty (`--stats ''`, `--threads ''` would
/// otherwise mean "not given" or 0).
const CLI::Validator& not_empty();

/// `--seed`: 0..kMaxSeed (render/deep_renderer.h), the rule Python's render(seed=) has too.
const CLI::Validator& seed_range();

/// The one place the CLI resolves `--threads` (`option` names it in errors): N > 0 as given, 0 the
/// process's CPU allowance (affinity mask and cgroup quota, base/threads.h). As the application it
/// also sizes OpenEXR's global pool (used by the C++ writers) to that count, once. Returns it.
int use_threads(int requested, const char* option = "--threads");

/// The previews' display transform of a run, opened once (io/display_transform.h): `--ocio`,
/// else the shot's output.ocio config, else $OCIO; the shot's display, view and colour space.
std::shared_ptr<const DisplayTransform> open_display(const std::string& ocio_option,
                                                     const DisplaySettings& shot);

/// Adds `--ocio CONFIG` (the previews' OpenColorIO config) to a command.
void add_ocio_option(CLI::App* command, std::string& config);

}  // namespace multirig::cli

#define MULTIRIG_REGISTER_COMMAND(name, setup) \
    static const ::multirig::cli::CommandRegistration multirig_command_##name(#name, setup)
