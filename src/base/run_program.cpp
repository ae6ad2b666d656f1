#include "multirig/base/run_program.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <sstream>

#include "multirig/base/error.h"

extern char** environ;

namespace multirig {

bool program_on_path(const std::string& program) {
    if (program.empty()) return false;
    if (program.find('/') != std::string::npos) return access(program.c_str(), X_OK) == 0;
    const char* path = std::getenv("PATH");
    std::stringstream dirs(path ? path : "");
    for (std::string dir; std::getline(dirs, dir, ':');) {
        const std::string file = (dir.empty() ? "." : dir) + "/" + program;
        if (access(file.c_str(), X_OK) == 0) return true;
    }
    return false;
}

namespace {

// Closes both ends of a pipe on scope exit (error paths included).
struct Pipe {
    int fd[2] = {-1, -1};
    Pipe() {
        if (pipe2(fd, O_CLOEXEC) != 0) throw Error("", "cannot create a pipe");
    }
    ~Pipe() {
        for (int f : fd)
            if (f >= 0) close(f);
    }
    void close_end(int i) {
        if (fd[i] >= 0) close(fd[i]);
        fd[i] = -1;
    }
};

// Reads both pipes until they close or the deadline passes; false on timeout.
bool drain(Pipe& out, Pipe& err, ProgramRun& run, std::chrono::steady_clock::time_point deadline) {
    std::string* text[2] = {&run.out, &run.err};
    Pipe* pipes[2] = {&out, &err};
    char buf[4096];
    while (out.fd[0] >= 0 || err.fd[0] >= 0) {
        pollfd fds[2];
        int n = 0, which[2];
        for (int i = 0; i < 2; ++i)
            if (pipes[i]->fd[0] >= 0) {
                fds[n] = {pipes[i]->fd[0], POLLIN, 0};
                which[n++] = i;
            }
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) return false;
        if (poll(fds, nfds_t(n), int(left.count())) < 0 && errno != EINTR) return false;
        for (int k = 0; k < n; ++k) {
            if (!(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
            const ssize_t got = read(fds[k].fd, buf, sizeof buf);
            if (got > 0)
                text[which[k]]->append(buf, size_t(got));
            else if (got == 0 || errno != EINTR)
                pipes[which[k]]->close_end(0);
        }
    }
    return true;
}

}  // namespace

ProgramRun run_program(const std::vector<std::string>& argv, int timeout_seconds) {
    if (argv.empty() || !program_on_path(argv[0]))
        throw Error(argv.empty() ? "" : argv[0], "not found on PATH");
    Pipe out, err;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&actions, out.fd[1], 1);
    posix_spawn_file_actions_adddup2(&actions, err.fd[1], 2);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawnp(&pid, argv[0].c_str(), &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) throw Error(argv[0], "cannot be started");
    out.close_end(1);
    err.close_end(1);

    ProgramRun run;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_seconds);
    const bool finished = drain(out, err, run, deadline);
    if (!finished) kill(pid, SIGKILL);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (!finished)
        run.exit_code = 124;
    else if (WIFEXITED(status))
        run.exit_code = WEXITSTATUS(status);
    else if (WIFSIGNALED(status))
        run.exit_code = 128 + WTERMSIG(status);
    return run;
}

}  // namespace multirig
