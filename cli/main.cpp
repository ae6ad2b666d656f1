// multirig: the command-line tool. Thin: parses arguments and calls the library.
#include <ImfThreading.h>
#include <malloc.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "command.h"
#include "multirig/base/error.h"
#include "multirig/base/threads.h"
#include "multirig/io/output_file.h"
#include "multirig/render/deep_renderer.h"

namespace multirig::cli {
namespace {
std::vector<std::pair<std::string, CommandSetup>>& registry() {
    static std::vector<std::pair<std::string, CommandSetup>> r;
    return r;
}
}  // namespace

CommandRegistration::CommandRegistration(const char* name, CommandSetup setup) {
    registry().emplace_back(name, setup);
}

namespace {
CancelFlag stop_signal{0};

// The second signal's line, written by the handler itself: write(2) is async-signal-safe, a
// stream is not, so each signal's line is a constant of its own.
template <size_t N>
void say_in_handler(const char (&line)[N]) {
    const ssize_t written = write(STDERR_FILENO, line, N - 1);
    (void)written;  // nothing more can be done from a handler
}

void say_stopped_at_once(int signal) {
    if (signal == SIGINT)
        say_in_handler("multirig: stopped at once by a second signal (SIGINT); the unfinished "
                       "output's temporary files are removed\n");
    else if (signal == SIGHUP)
        say_in_handler("multirig: stopped at once by a second signal (SIGHUP); the unfinished "
                       "output's temporary files are removed\n");
    else
        say_in_handler("multirig: stopped at once by a second signal (SIGTERM); the unfinished "
                       "output's temporary files are removed\n");
}

extern "C" void on_stop_signal(int signal) {
    if (stop_signal.exchange(signal) != 0) {  // the second: now, but never leaving temporaries
        remove_temporaries_now();
        say_stopped_at_once(signal);
        _exit(128 + signal);
    }
}

// SIGHUP too: a closed terminal or ssh session stops the job as cleanly as Ctrl-C. A signal the
// caller ignores (nohup's SIGHUP, a background job's SIGINT) stays ignored.
void handle_stop_signals(void (*handler)(int)) {
    for (const int signal : {SIGINT, SIGTERM, SIGHUP}) {
        struct sigaction old {};
        if (sigaction(signal, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
        struct sigaction sa {};
        sa.sa_handler = handler;
        sigemptyset(&sa.sa_mask);
        sigaction(signal, &sa, nullptr);
    }
}
}  // namespace

const CancelFlag* stop_on_signals() {
    handle_stop_signals(on_stop_signal);
    return &stop_signal;
}

const CLI::Validator& not_empty() {
    static const CLI::Validator v(
        [](const std::string& value) { return value.empty() ? "must not be empty" : ""; }, "",
        "NOT EMPTY");
    return v;
}

const CLI::Validator& seed_range() {
    static const CLI::Validator v = CLI::Range(0LL, kMaxSeed);
    return v;
}

void warn(const std::string& text) { std::cerr << "multirig: warning: " << text << "\n"; }

std::shared_ptr<const DisplayTransform> open_display(const std::string& ocio_option,
                                                     const DisplaySettings& shot) {
    return std::make_shared<const DisplayTransform>(
        DisplayTransform::open(choose_display_settings(ocio_option, shot, std::getenv("OCIO"))));
}

void add_ocio_option(CLI::App* command, std::string& config) {
    command->add_option("--ocio", config,
                        "OpenColorIO config of the previews (else the shot's output.ocio, "
                        "else $OCIO; none: sRGB)");
}

int use_threads(int requested, const char* option) {
    if (requested < 0) throw Error(option, "must be >= 0 (0: the CPUs this process may use)");
    const int threads = resolve_threads(requested);
    Imf::setGlobalThreadCount(threads);
    return threads;
}

namespace {

// A frame allocates its block buffers (rows of samples, decoded chunks, flat rows: MBs each) and
// frees them once per block of rows. glibc's defaults give such buffers back to the kernel on
// free (mmap/munmap, heap trimming), so every block faults its pages in and zeroes them again:
// half of a whole castle composite's time at one thread (perf: memset + page faults, 2048x858).
// Kept in the heap instead, the next block reuses them: 2x faster at the same peak RSS. The CLI is
// the application, so it may set this; the library never does.
void keep_freed_memory() {
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
}

// The commands `app` offers, at the deepest level the arguments reached ("farm": submit, status).
std::string command_choices(CLI::App& app) {
    CLI::App* level = &app;
    for (bool deeper = true; deeper;) {
        deeper = false;
        for (CLI::App* sub : level->get_subcommands())
            if (sub->parsed()) level = sub, deeper = true;
    }
    std::string names;
    for (const CLI::App* sub : level->get_subcommands({}))
        names.append(names.empty() ? "" : ", ").append(sub->get_name());
    const std::string where = level == &app ? "command" : level->get_name() + ": command";
    return where + ": give one of " + names + " (" +
           (level == &app ? "multirig" : "multirig " + level->get_name()) + " --help)";
}

// CLI11's message as the one line every bad input gets, `<option>: <problem>` (its own text
// puts the option anywhere, and a missing option adds a second line pointing at --help).
std::string parse_error_line(const CLI::ParseError& e, CLI::App& app) {
    std::string text = e.what();
    std::replace(text.begin(), text.end(), '\n', ' ');
    auto strip = [&](const std::string& prefix) {
        if (text.rfind(prefix, 0) != 0) return false;
        text.erase(0, prefix.size());
        return true;
    };
    auto cut_at = [&](const std::string& mid, std::string& before) {
        const size_t k = text.find(mid);
        if (k == std::string::npos) return false;
        before = text.substr(0, k);
        text.erase(0, k + mid.size());
        return true;
    };
    std::string name;
    if (text == "A subcommand is required") return command_choices(app);
    if (strip("Could not convert: ") && cut_at(" = ", name))
        return name + ": '" + text + "' is not a value it takes (--help)";
    if (strip("The value ") && cut_at(" is not an allowed value for ", name))
        return text + ": '" + name + "' is not a value it takes (--help)";
    if (strip("The following argument was not expected: ") ||
        strip("The following arguments were not expected: "))
        return text + ": not an argument of this command (--help)";
    if (cut_at(" is required", name)) return name + ": is required (--help)";
    if (cut_at(" excludes ", name)) return name + ": cannot be given with " + text;
    if (cut_at(" requires ", name)) return name + ": needs " + text;
    return text;
}

}  // namespace

}  // namespace multirig::cli

int main(int argc, char** argv) {
    using namespace multirig;
    cli::keep_freed_memory();
    // Until a command takes the signals as stop requests (stop_on_signals), they end the process
    // as by default, its temporary files removed first.
    cli::handle_stop_signals(remove_temporaries_and_die);
    CLI::App app{"multirig: seamless stereo compositing of deep images from several camera rigs",
                 "multirig"};
    app.set_version_flag("--version", std::string(MULTIRIG_VERSION));
    app.require_subcommand(1);
    auto commands = cli::registry();
    std::sort(commands.begin(), commands.end());
    for (auto& [name, setup] : commands) setup(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::Success& e) {
        return app.exit(e);
    } catch (const cli::ExitWith& e) {
        return e.code;
    } catch (const CLI::ParseError& e) {
        std::cerr << "multirig: " << cli::parse_error_line(e, app) << "\n";
        return 2;
    } catch (const Error& e) {
        std::cerr << "multirig: " << e.what() << "\n";
        return 2;
    } catch (const Cancelled& c) {
        const int r = c.reason();
        std::cerr << "multirig: stopped by "
                  << (r == SIGINT ? "SIGINT" : r == SIGHUP ? "SIGHUP" : "SIGTERM")
                  << "; the unfinished output's temporary files are removed\n";
        return 128 + c.reason();
    } catch (const std::bad_alloc&) {
        std::cerr << "multirig: out of memory; try fewer --threads or a lower --max-memory\n";
        return 2;
    } catch (const std::filesystem::filesystem_error& e) {
        // Before system_error, its base. As every other message: "<file>: <problem>" (not
        // "filesystem error: status: ...").
        std::cerr << "multirig: " << printable(e.path1().string()) << ": " << e.code().message()
                  << "\n";
        return 2;
    } catch (const std::system_error& e) {
        // A thread that could not start (EAGAIN: address space or process limits, `ulimit`).
        if (e.code() != std::errc::resource_unavailable_try_again) {
            std::cerr << "multirig: " << e.what() << "\n";
            return 2;
        }
        std::cerr << "multirig: cannot start a thread (" << e.what()
                  << "): the process's memory or thread limit is too low; try fewer --threads\n";
        return 2;
    } catch (const std::exception& e) {
        // TBB reports a worker thread it could not start in words of its own.
        if (std::string_view(e.what()).rfind("pthread_create", 0) == 0) {
            std::cerr
                << "multirig: cannot start a thread (" << e.what()
                << "): the process's memory or thread limit is too low; try fewer --threads\n";
            return 2;
        }
        std::cerr << "multirig: " << e.what() << "\n";
        return 2;
    }
    return 0;
}
