// multirig: the command-line tool. Thin: parses arguments and calls the library.
#include <ImfThreading.h>
#include <malloc.h>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <string>
#include <system_error>
#include <vector>

#include "command.h"
#include "multirig/base/error.h"
#include "multirig/base/threads.h"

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

extern "C" void on_stop_signal(int signal) {
    if (stop_signal.exchange(signal) != 0) _exit(128 + signal);  // the second: now
}
}  // namespace

const CancelFlag* stop_on_signals() {
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    // SIGHUP too: a closed terminal or ssh session stops the job as cleanly as Ctrl-C.
    for (const int signal : {SIGINT, SIGTERM, SIGHUP}) sigaction(signal, &sa, nullptr);
    return &stop_signal;
}

void warn(const std::string& text) { std::cerr << "multirig: warning: " << text << "\n"; }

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

}  // namespace

}  // namespace multirig::cli

int main(int argc, char** argv) {
    using namespace multirig;
    cli::keep_freed_memory();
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
    } catch (const CLI::ParseError& e) {
        app.exit(e);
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
        std::cerr << "multirig: " << e.what() << "\n";
        return 2;
    }
    return 0;
}
