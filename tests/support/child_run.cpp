#include "support/child_run.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>

namespace multirig::test {

namespace {
pid_t start_child(std::vector<std::string>& args, int err_pipe[2]) {
    const pid_t pid = fork();
    if (pid == 0) {
        std::vector<char*> argv;
        for (auto& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        dup2(err_pipe[1], 2);
        const int null = open("/dev/null", O_WRONLY);
        dup2(null, 1);
        close(err_pipe[0]);
        execv(argv[0], argv.data());
        _exit(127);
    }
    close(err_pipe[1]);
    return pid;
}
}  // namespace

ChildRun run_measured(std::vector<std::string> args, int timeout, int signal, double signal_after) {
    args.insert(args.begin(), MULTIRIG_CLI);
    int err_pipe[2];
    if (pipe(err_pipe) != 0) return {};
    const auto t0 = std::chrono::steady_clock::now();
    const pid_t pid = start_child(args, err_pipe);
    ChildRun run;
    char buf[4096];
    bool killed = false, signalled = signal <= 0;
    for (;;) {
        const double now = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (!signalled && now >= signal_after) {
            kill(pid, signal);
            signalled = true;
        }
        const double left = (signalled ? timeout : std::min<double>(timeout, signal_after)) - now;
        if (now >= timeout) {
            kill(pid, SIGKILL);
            killed = true;
            break;
        }
        pollfd fd{err_pipe[0], POLLIN, 0};
        if (poll(&fd, 1, int(left * 1000) + 1) <= 0) continue;
        const ssize_t n = read(err_pipe[0], buf, sizeof buf);
        if (n <= 0) break;
        run.err.append(buf, size_t(n));
    }
    close(err_pipe[0]);
    int status = 0;
    rusage usage{};
    wait4(pid, &status, 0, &usage);
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    run.exit_code = killed ? 124 : WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    run.peak_mib = double(usage.ru_maxrss) / 1024.0;  // Linux: KiB
    return run;
}

}  // namespace multirig::test
