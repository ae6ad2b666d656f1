// multirig tune SHOT.json [--frames A-B] [--frame N] [--port P] [--bind ADDR] [--threads N]
//                [--ocio CONFIG]
// Reads the frame once (the others of the range when the page asks), serves the tune page
// (app/tune/tune_server.h) until SIGINT or SIGTERM.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

#include "command.h"
#include "multirig/app/tune/tune_server.h"
#include "multirig/base/error.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/shot.h"

namespace multirig::cli {
namespace {

struct TuneArgs {
    std::string shot, ocio, frames;
    std::optional<int> frame;
    TuneServerOptions server;
    int threads = 0;
};

double peak_mib() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_maxrss) / 1024;  // Linux: kilobytes
}

// The range the page moves over and the frame it opens at: --frames (default: --frame alone),
// --frame (default: the range's first).
std::pair<std::vector<int>, int> tune_frames(const TuneArgs& a, const Shot& shot) {
    if (a.frames.empty() && !a.frame && shot.has_frame_patterns())
        throw Error(a.shot, "file names hold a frame pattern: give --frames A-B or --frame N");
    std::vector<int> frames = a.frames.empty() ? std::vector<int>{a.frame.value_or(0)}
                                               : parse_frame_range(a.frames, "--frames");
    std::sort(frames.begin(), frames.end());
    const int frame = a.frame.value_or(frames.front());
    if (!std::binary_search(frames.begin(), frames.end(), frame))
        throw Error("--frame", std::to_string(frame) + " is not in --frames " + a.frames);
    return {frames, frame};
}

void run(const TuneArgs& a) {
    FrameJobOptions o;
    o.threads = use_threads(a.threads);
    const CancelFlag* stop = stop_on_signals();
    o.cancel = stop;
    const Shot shot = load_shot(a.shot);  // names and ocio only: the session loads it at the frame
    const auto [frames, frame] = tune_frames(a, shot);
    if (!loopback_address(a.server.bind))
        warn("tune: serving on " + a.server.bind +
             ", not loopback: whoever reaches it with the URL's token can drive it");
    TuneServer server(a.server);  // a port in use is said before the frame is read
    const auto t0 = std::chrono::steady_clock::now();
    o.display = open_display(a.ocio, shot.output.ocio);
    TuneSession session(a.shot, frames, frame, o);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    server.attach(session);
    std::fprintf(stderr,
                 "multirig: tune: frame %d of %zu read and composited in %.2f s (%dx%d, %d "
                 "threads), peak memory %.0f MiB\n",
                 frame, frames.size(), seconds, session.width(), session.height(), o.threads, peak_mib());
    std::printf("multirig: tune: %s\n", server.url().c_str());
    std::fflush(stdout);
    // Ctrl-C or SIGTERM sets the flag; the watcher stops the server, which then returns.
    std::thread watcher([&] {
        while (!stop->load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
        server.stop();
    });
    server.serve();
    watcher.join();
    std::fprintf(stderr, "multirig: tune: stopped\n");
}

void setup(CLI::App& app) {
    auto args = std::make_shared<TuneArgs>();
    CLI::App* cmd = app.add_subcommand(
        "tune", "Tune a shot's blends live in a browser (a loopback server, docs/tune.md)");
    cmd->add_option("shot", args->shot, "Shot file (JSON, docs/shot-file.md)")
        ->required()
        ->check(not_empty());
    cmd->add_option("--frames", args->frames,
                    "The frames the page moves over: A-B, A or A-BxSTEP (default: --frame)")
        ->check(not_empty());
    cmd->add_option("--frame", args->frame,
                    "The frame the page opens at (default: the first of --frames)")
        ->check(not_empty());
    cmd->add_option("--port", args->server.port, "Port (default: a free one)")
        ->check(not_empty())
        ->check(CLI::Range(0, 65535));
    cmd->add_option("--bind", args->server.bind,
                    "Address to listen on (default 127.0.0.1; another one warns)")
        ->check(not_empty());
    cmd->add_option("--threads", args->threads,
                    "Threads (0: the CPUs this process may use: affinity mask, cgroup quota)")
        ->check(not_empty());
    add_ocio_option(cmd, args->ocio);
    cmd->callback([args] { run(*args); });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(tune, setup);

}  // namespace multirig::cli
