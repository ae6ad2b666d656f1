// Holds an HTTP server's connections until each has sent a whole request head, with no thread
// per connection, so that idle or half-open connections cannot starve the requests that came
// whole (a slowloris; the tune server's starvation, docs/tune.md "Idle connections").
//
// - One thread polls every waiting connection and reads what it sends; a connection whose head
//   (up to the blank line) has come is handed to one of a few worker threads, which serve its
//   request and hand it back to wait for the next one (keep-alive) or close it.
// - A connection that has not sent a whole head `head_seconds` after it was admitted, or the
//   next one `keep_alive_seconds` after its last request, is closed; so is one whose head
//   exceeds `max_head_bytes`.
// - At most `max_connections` are held, waiting or served. A new connection past that closes the
//   waiting one nearest its deadline (a fresh one with a whole request is served at once, so
//   only connections that send nothing are closed so); with none waiting, the new one is closed.
// - Memory: at most `max_connections` * `max_head_bytes` of received bytes.
//
// Sockets are plain file descriptors; the gate knows no HTTP beyond the blank line that ends a
// request head (the server's own code parses it). Thread safety: admit() from any thread.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>

namespace multirig {

struct HttpGateOptions {
    double head_seconds = 2;          ///< a new connection's time to send a whole request head
    double keep_alive_seconds = 5;    ///< a kept-alive connection's time to send its next head
    size_t max_connections = 256;     ///< held at once, waiting and served
    size_t max_head_bytes = 16 << 10; ///< a larger head is closed
    int workers = 8;                  ///< requests served at once
};

/// Serves one request whose head has come: `received` holds every byte read so far (the head,
/// perhaps some of the body); `served_before` counts the connection's earlier requests. Returns
/// whether the connection stays open for another request.
using HttpServeRequest =
    std::function<bool(int socket, std::string received, int served_before)>;

class HttpGate {
  public:
    /// Starts the polling and worker threads.
    HttpGate(const HttpGateOptions& options, HttpServeRequest serve);
    /// stop().
    ~HttpGate();
    HttpGate(const HttpGate&) = delete;
    HttpGate& operator=(const HttpGate&) = delete;

    /// Takes an accepted connection (the gate closes it).
    void admit(int socket);
    /// Closes every waiting connection, lets the requests being served finish, joins the
    /// threads. Idempotent; admit() afterwards closes the connection at once.
    void stop();
    /// Connections held now, waiting and served.
    size_t held() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace multirig
