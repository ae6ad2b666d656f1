#include "support/child_run.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <system_error>

namespace multirig::test {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

pid_t start_child(std::vector<std::string>& args, int err_pipe[2], const char* cwd = nullptr) {
    const pid_t pid = fork();
    if (pid == 0) {
        if (cwd && chdir(cwd) != 0) _exit(127);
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

// The end of a run: its exit status, time and peak memory.
void finish_child(pid_t pid, bool killed, Clock::time_point t0, ChildRun& run) {
    int status = 0;
    rusage usage{};
    wait4(pid, &status, 0, &usage);
    run.seconds = seconds_since(t0);
    run.exit_code = killed ? 124 : WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    run.peak_mib = double(usage.ru_maxrss) / 1024.0;  // Linux: KiB
}

// Appends what stderr has within `wait_ms`; false at its end.
bool read_err(int fd, int wait_ms, std::string& err) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, wait_ms) <= 0) return true;
    char buf[4096];
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n <= 0) return false;
    err.append(buf, size_t(n));
    return true;
}

void send_together(pid_t pid, const std::vector<int>& signals) {
    kill(pid, SIGSTOP);
    siginfo_t info{};
    waitid(P_PID, pid_t(pid), &info, WSTOPPED | WEXITED | WNOWAIT);  // stopped (or gone), unreaped
    for (const int s : signals) kill(pid, s);
    kill(pid, SIGCONT);
}

// `signals`: sent together once `cwd` holds a temporary (run_signalled_while_writing).
ChildRun run_child(std::vector<std::string> args, const char* cwd, const std::vector<int>* signals,
                   int timeout) {
    args.insert(args.begin(), MULTIRIG_CLI);
    int err_pipe[2];
    if (pipe(err_pipe) != 0) return {};
    const auto t0 = Clock::now();
    const pid_t pid = start_child(args, err_pipe, cwd);
    ChildRun run;
    bool killed = false;
    const bool watch = signals != nullptr;
    for (bool open = true; open;) {
        if (seconds_since(t0) >= timeout) {
            kill(pid, SIGKILL);
            killed = true;
            break;
        }
        open = read_err(err_pipe[0], watch && !run.signalled ? 2 : 100, run.err);
        if (open && watch && !run.signalled && holds_temporary(cwd, pid)) {
            send_together(pid, *signals);
            run.signalled = true;
        }
    }
    close(err_pipe[0]);
    finish_child(pid, killed, t0, run);
    return run;
}
}  // namespace

bool holds_temporary(const std::filesystem::path& dir, int pid) {
    const std::string of_pid = "-" + std::to_string(pid) + "-";
    std::error_code ec;  // files come and go while it looks
    for (auto it = std::filesystem::recursive_directory_iterator(dir, ec);
         !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
        const std::string name = it->path().filename().string();
        const size_t tmp = name.find(".tmp-");
        if (name.rfind(".", 0) == 0 && tmp != std::string::npos &&
            name.find(of_pid, tmp) != std::string::npos)
            return true;
    }
    return false;
}

ChildRun run_signalled_while_writing(std::vector<std::string> args, const std::filesystem::path& cwd,
                                     const std::vector<int>& signals, int timeout) {
    return run_child(std::move(args), cwd.c_str(), &signals, timeout);
}

ChildRun run_measured(std::vector<std::string> args, int timeout) {
    return run_child(std::move(args), nullptr, nullptr, timeout);
}

}  // namespace multirig::test
