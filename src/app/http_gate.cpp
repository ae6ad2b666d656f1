#include "multirig/app/http_gate.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <system_error>
#include <thread>
#include <vector>

namespace multirig {

namespace {

using Clock = std::chrono::steady_clock;

Clock::time_point after(double seconds) {
    return Clock::now() + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(seconds));
}

void close_connection(int fd) {
    shutdown(fd, SHUT_RDWR);
    close(fd);
}

// A connection the gate holds: waiting for its head, or ready to be served.
struct Connection {
    int fd = -1;
    Clock::time_point deadline;
    std::string received;
    int served = 0;
};

enum class Reading { Waiting, HeadComplete, Closed };

// Reads what `c` has sent, without blocking. The head is complete at its blank line.
Reading read_available(Connection& c, size_t max_head_bytes) {
    char buf[4096];
    for (;;) {
        const ssize_t n = recv(c.fd, buf, sizeof buf, MSG_DONTWAIT);
        if (n == 0) return Reading::Closed;
        if (n < 0) {
            if (errno == EINTR) continue;
            if (errno == EAGAIN || errno == EWOULDBLOCK) break;
            return Reading::Closed;
        }
        const size_t from = c.received.size() < 3 ? 0 : c.received.size() - 3;
        c.received.append(buf, size_t(n));
        if (c.received.find("\r\n\r\n", from) != std::string::npos) return Reading::HeadComplete;
        if (c.received.size() > max_head_bytes) return Reading::Closed;
    }
    return Reading::Waiting;
}

}  // namespace

struct HttpGate::Impl {
    HttpGateOptions options;
    HttpServeRequest serve;
    mutable std::mutex mutex;
    std::condition_variable ready_cv;
    std::vector<Connection> waiting;
    std::deque<Connection> ready;
    size_t serving = 0;
    bool stopping = false;
    int wake[2] = {-1, -1};  // a byte on wake[1] ends the poller's poll()
    std::thread poller;
    std::vector<std::thread> workers;

    size_t held_locked() const { return waiting.size() + ready.size() + serving; }
    void wake_poller() const {
        const char byte = 1;
        const ssize_t written = write(wake[1], &byte, 1);  // full: it is awake already
        (void)written;
    }
    void make_room_locked();
    void poll_loop();
    void poll_once();
    void sort_waiting_locked(const std::vector<pollfd>& fds);
    void work_loop();
};

// Past max_connections: the waiting connection nearest its deadline goes.
void HttpGate::Impl::make_room_locked() {
    while (held_locked() >= options.max_connections && !waiting.empty()) {
        auto nearest = std::min_element(waiting.begin(), waiting.end(),
                                        [](const Connection& a, const Connection& b) {
                                            return a.deadline < b.deadline;
                                        });
        close_connection(nearest->fd);
        waiting.erase(nearest);
    }
}

void HttpGate::Impl::poll_loop() {
    for (;;) {
        {
            std::lock_guard lock(mutex);
            if (stopping) return;
        }
        poll_once();
    }
}

// One poll() over the wake pipe and every waiting connection, until the nearest deadline.
void HttpGate::Impl::poll_once() {
    std::vector<pollfd> fds{{wake[0], POLLIN, 0}};
    Clock::time_point nearest = after(1);
    {
        std::lock_guard lock(mutex);
        for (const Connection& c : waiting) {
            fds.push_back({c.fd, POLLIN, 0});
            nearest = std::min(nearest, c.deadline);
        }
    }
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(nearest - Clock::now());
    poll(fds.data(), fds.size(), int(std::max<int64_t>(0, wait.count()) + 1));
    if (fds[0].revents & POLLIN) {
        char drain[64];
        while (read(wake[0], drain, sizeof drain) > 0) {
        }
    }
    std::lock_guard lock(mutex);
    sort_waiting_locked(fds);
}

// After a poll: reads the connections it found readable, hands on those whose head came,
// closes those that closed, overran or passed their deadline.
void HttpGate::Impl::sort_waiting_locked(const std::vector<pollfd>& fds) {
    const Clock::time_point now = Clock::now();
    bool handed = false;
    for (size_t i = 0; i < waiting.size();) {
        Connection& c = waiting[i];
        // A connection admitted after the poll began is not in `fds`: it waits for the next.
        const auto polled = std::find_if(fds.begin() + 1, fds.end(),
                                         [&](const pollfd& p) { return p.fd == c.fd; });
        Reading r = Reading::Waiting;
        if (polled != fds.end() && polled->revents != 0)
            r = read_available(c, options.max_head_bytes);
        if (r == Reading::Waiting && now >= c.deadline) r = Reading::Closed;
        if (r == Reading::Waiting) {
            ++i;
            continue;
        }
        if (r == Reading::HeadComplete) {
            ready.push_back(std::move(c));
            handed = true;
        } else {
            close_connection(c.fd);
        }
        waiting.erase(waiting.begin() + std::ptrdiff_t(i));
    }
    if (handed) ready_cv.notify_all();
}

void HttpGate::Impl::work_loop() {
    std::unique_lock lock(mutex);
    for (;;) {
        ready_cv.wait(lock, [&] { return stopping || !ready.empty(); });
        if (stopping) return;
        Connection c = std::move(ready.front());
        ready.pop_front();
        ++serving;
        lock.unlock();
        const bool keep = serve(c.fd, std::move(c.received), c.served);
        lock.lock();
        --serving;
        if (keep && !stopping) {
            waiting.push_back({c.fd, after(options.keep_alive_seconds), {}, c.served + 1});
            wake_poller();
        } else {
            close_connection(c.fd);
        }
    }
}

HttpGate::HttpGate(const HttpGateOptions& options, HttpServeRequest serve)
    : impl_(std::make_unique<Impl>()) {
    Impl& m = *impl_;
    m.options = options;
    m.serve = std::move(serve);
    if (pipe2(m.wake, O_NONBLOCK | O_CLOEXEC) != 0)
        throw std::system_error(errno, std::generic_category(), "pipe2");
    m.poller = std::thread([&m] { m.poll_loop(); });
    for (int i = 0; i < std::max(1, options.workers); ++i)
        m.workers.emplace_back([&m] { m.work_loop(); });
}

HttpGate::~HttpGate() {
    stop();
    close(impl_->wake[0]);
    close(impl_->wake[1]);
}

void HttpGate::admit(int socket) {
    std::lock_guard lock(impl_->mutex);
    if (impl_->stopping) {
        close_connection(socket);
        return;
    }
    impl_->make_room_locked();
    if (impl_->held_locked() >= impl_->options.max_connections) {
        close_connection(socket);  // every one held is being served
        return;
    }
    impl_->waiting.push_back({socket, after(impl_->options.head_seconds), {}, 0});
    impl_->wake_poller();
}

void HttpGate::stop() {
    Impl& m = *impl_;
    {
        std::lock_guard lock(m.mutex);
        if (m.stopping && !m.poller.joinable()) return;
        m.stopping = true;
    }
    m.wake_poller();
    m.ready_cv.notify_all();
    if (m.poller.joinable()) m.poller.join();
    for (std::thread& t : m.workers)
        if (t.joinable()) t.join();
    std::lock_guard lock(m.mutex);
    for (const Connection& c : m.waiting) close_connection(c.fd);
    for (const Connection& c : m.ready) close_connection(c.fd);
    m.waiting.clear();
    m.ready.clear();
}

size_t HttpGate::held() const {
    std::lock_guard lock(impl_->mutex);
    return impl_->held_locked();
}

}  // namespace multirig
