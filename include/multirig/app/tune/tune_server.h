// The HTTP server of `multirig tune` (docs/tune.md): the page built into the binary
// (tune_page.h) and its API over one TuneSession (tune_session.h), on cpp-httplib.
//
// Safe on a shared workstation:
// - it binds to loopback (127.0.0.1) unless told otherwise (the CLI warns then);
// - every request, the page's own files included, carries the run's token (128 random bits, 32
//   hex digits; `?token=` or the X-Multirig-Token header), compared in constant time: 401;
// - a request whose Host is not the server's own (an IP literal, localhost, or with a bind
//   address other than loopback the machine's name, at the server's port), or whose Origin is
//   present and not http://<such a host>, is refused (403): no DNS rebinding, no other web page
//   driving it;
// - bodies are capped (kTuneMaxBody, 413); values go through the shot's own parser; no request
//   names a file path (Save as takes a bare name, checked by the output rules);
// - at most one composite runs at a time; a newer render request cancels the one in flight
//   (CancelFlag) and one that is no longer the newest when its turn comes is answered 409 at
//   once, so dragging a slider never queues work; cached images are bounded (tune_session.h);
// - idle and half-open connections hold no thread and are closed when they send no whole
//   request in time, at most 256 held (http_gate.h): they cannot starve the page.
//
// The API (JSON unless said; every error a JSON {"error": message} or {"refusals": [...]}):
//   GET  /, /tune.css, /tune.js, /tune_keys.js, /tune_qc.js   the page
//   GET  /api/state                 TuneSession::state() (with the blend-key table the page
//                                   builds its controls from) and the frame job's state
//   Values are {blends, frame}: the frame (of the range; default the current one) they are for.
//   POST /api/check     {blends, frame}   {"refusals": [{field, message}], "analysis": analyze's
//        JSON, "frame", "rigs": the frame's rigs}
//   POST /api/render?view=V&step=S&format=F   {blends, frame}
//        the view (tune_session.h) of a composite of every S-th row (S: a number, or "auto",
//        the session's preview step), each S columns averaged: bytes, F = png (zlib level 1,
//        the default) or rgba (raw 8-bit RGBA); its X-Multirig-Meta header holds {gen, frame, view, step,
//        width, height, frame_width, frame_height, composite_ms, encode_ms, last_send: {gen, step,
//        ms} (the last image whose sending finished), parallax_max, warnings, qc, histogram (the
//        frame's, with a full frame)}; a frame not kept is read first (tune_frames.h); 422 with the
//        refusals for a refused value, 409 when superseded or cancelled, 503 while the frame job
//        runs
//   GET  /api/raw?eye=left|right    the last whole-frame composite of the page's values: the
//        flat channels as float32, one after another (X-Multirig-Channels names them)
//   POST /api/save      {blends, confirm}          a draft {file, diff, changed}; confirmed,
//        written
//   POST /api/save-as   {blends, name, confirm}    the same, to a new file beside the shot
//   POST /api/composite-frame                      starts the frame job (frame_job.h, stamped)
//   GET  /api/job                   {state: idle|running|done|failed, done, total, message}
//   POST /api/qc        {blends, frame, keys}   the QC chart's points (tune_qc.h): each frame's
//        QC (this session's composites, else its current stamp) and the blends at it
//   POST /api/qc-measure {blends, frame, keys}  every frame of the chart composited in whole
//        with these values first (their QC measured), then the same; 409 when a newer change
//        cancels it
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "multirig/app/http_gate.h"
#include "multirig/app/tune/tune_session.h"

namespace multirig {

/// The largest request body the server reads (64 KiB; the page's values are < 2 KiB).
inline constexpr size_t kTuneMaxBody = size_t(64) << 10;

struct TuneServerOptions {
    std::string bind = "127.0.0.1";  ///< the address to listen on
    int port = 0;                    ///< 0: a free port
    /// Idle and half-open connections: closed when they have sent no whole request in 2 s (5 s
    /// between a connection's requests), at most 256 held (http_gate.h).
    HttpGateOptions connections;
};

/// 128 random bits (std::random_device: the kernel's), as 32 hex digits.
std::string random_token();
/// a == b without a time that depends on where they differ.
bool same_token(std::string_view a, std::string_view b);
/// Whether `host` (a Host header: "name:port", "[v6]:port") names this server at `port`: an IP
/// literal or "localhost", or (`any_name`: a bind address other than loopback) `machine`.
bool tune_host_allowed(std::string_view host, int port, bool any_name, std::string_view machine);
/// Whether `address` is a loopback address (127.0.0.0/8, ::1, "localhost").
bool loopback_address(const std::string& address);

class TuneServer {
  public:
    /// Binds (Error("--port" / "--bind", ...) when it cannot); does not serve yet. The CLI
    /// binds first, so that a port in use is said before the frame is read, then attaches the
    /// session.
    explicit TuneServer(const TuneServerOptions& options, std::string token = random_token());
    TuneServer(TuneSession& session, const TuneServerOptions& options,
               std::string token = random_token());
    /// The session the API serves; before serve().
    ~TuneServer();
    TuneServer(const TuneServer&) = delete;
    TuneServer& operator=(const TuneServer&) = delete;

    int port() const;
    const std::string& token() const;
    /// http://<host>:<port>/?token=<token> (host: 127.0.0.1 for a loopback bind).
    std::string url() const;
    void attach(TuneSession& session);
    /// Serves until stop() (from another thread or a signal's watcher).
    void serve();
    void stop();
    /// Connections held now, waiting for a request or being served (http_gate.h).
    size_t connections_held() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace multirig
