#include "multirig/app/tune/tune_server.h"

#include <arpa/inet.h>
#include <httplib.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <optional>
#include <random>
#include <thread>

#include "multirig/app/http_gate.h"
#include "multirig/app/tune/tune_page.h"
#include "multirig/base/error.h"
#include "multirig/base/json.h"
#include "multirig/io/png_writer.h"
#include "multirig/pipeline/frame_job.h"

namespace multirig {

using nlohmann::json;

std::string random_token() {
    std::random_device rd;
    std::string out;
    for (int k = 0; k < 4; ++k) {
        char hex[9];
        std::snprintf(hex, sizeof hex, "%08x", unsigned(rd()));
        out += hex;
    }
    return out;
}

bool same_token(std::string_view a, std::string_view b) {
    // Every byte of the longer compared (the length is no secret: 32 hex digits).
    size_t diff = a.size() ^ b.size();
    for (size_t k = 0; k < std::max(a.size(), b.size()); ++k)
        diff |= size_t((k < a.size() ? uint8_t(a[k]) : 0) ^ (k < b.size() ? uint8_t(b[k]) : 0));
    return diff == 0;
}

namespace {

// The stereo QC figures the page shows beside the image (stereo_qc.h), without the histogram:
// the page draws its own depth histogram, and the reply carries these in a header.
json qc_figures(const FrameResult& result) {
    if (!result.qc) return nullptr;
    json qc = result.qc->to_json();
    qc.erase("histogram");
    return qc;
}

bool ip_literal(const std::string& text) {
    unsigned char buf[16];
    return inet_pton(AF_INET, text.c_str(), buf) == 1 ||
           inet_pton(AF_INET6, text.c_str(), buf) == 1;
}

std::string machine_name() {
    char name[256] = "";
    if (gethostname(name, sizeof name - 1) != 0) return "";
    return name;
}

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void send_json(httplib::Response& res, const json& j, int status = 200) {
    res.status = status;
    res.set_content(j.dump(), "application/json");
}
void send_error(httplib::Response& res, int status, const std::string& message) {
    send_json(res, {{"error", message}}, status);
}

json refusals_json(const TuneCheck& c) {
    json r = json::array();
    for (const TuneRefusal& f : c.refusals)
        r.push_back({{"field", f.field}, {"message", f.message}});
    json blends = json::array();
    for (const BlendSettings& b : c.blends) blends.push_back(blend_settings_json(b));
    // The values at the frame (keys evaluated) and the keys' curves for the page's strip.
    return {{"refusals", r},   {"analysis", c.analysis}, {"frame", c.frame},
            {"rigs", c.rigs},  {"blends", blends},       {"curves", c.curves}};
}

// The request's JSON body, or Error("request body", ...).
json body_json(const httplib::Request& req) { return parse_json_text(req.body, "request body"); }

int step_param(const httplib::Request& req, int automatic) {
    if (!req.has_param("step")) return 1;
    const std::string s = req.get_param_value("step");
    if (s == "auto") return automatic;
    if (s.empty() || s.size() > 2 || s.find_first_not_of("0123456789") != std::string::npos)
        throw Error("step", "must be auto or a number 1-64, not " + printable(s.substr(0, 16)));
    const int n = std::stoi(s);
    if (n < 1 || n > 64) throw Error("step", "must be auto or a number 1-64, not " + s);
    return n;
}

// A connection's stream for httplib's request code: first the bytes the gate has read (the
// head), then the socket, each wait bounded by httplib's timeouts.
class GateStream final : public httplib::Stream {
  public:
    GateStream(int sock, std::string received, time_t read_s, time_t write_s)
        : sock_(sock), received_(std::move(received)), read_ms_(int(read_s * 1000)),
          write_ms_(int(write_s * 1000)) {}

    bool is_readable() const override { return offset_ < received_.size() || ready(POLLIN, read_ms_); }
    bool is_writable() const override { return ready(POLLOUT, write_ms_); }
    ssize_t read(char* ptr, size_t size) override {
        if (offset_ < received_.size()) {
            const size_t n = std::min(size, received_.size() - offset_);
            std::memcpy(ptr, received_.data() + offset_, n);
            offset_ += n;
            return ssize_t(n);
        }
        if (!ready(POLLIN, read_ms_)) return -1;
        return retried([&] { return recv(sock_, ptr, size, 0); });
    }
    ssize_t write(const char* ptr, size_t size) override {
        if (!ready(POLLOUT, write_ms_)) return -1;
        return retried([&] { return send(sock_, ptr, size, MSG_NOSIGNAL); });
    }
    void get_remote_ip_and_port(std::string& ip, int& port) const override {
        address(getpeername, ip, port);
    }
    void get_local_ip_and_port(std::string& ip, int& port) const override {
        address(getsockname, ip, port);
    }
    socket_t socket() const override { return sock_; }

  private:
    bool ready(short events, int ms) const {
        pollfd p{sock_, events, 0};
        int n;
        while ((n = poll(&p, 1, ms)) < 0 && errno == EINTR) {
        }
        return n > 0 && (p.revents & events);
    }
    template <typename Call>
    static ssize_t retried(Call call) {
        ssize_t n;
        while ((n = call()) < 0 && errno == EINTR) {
        }
        return n;
    }
    void address(int (*get)(int, sockaddr*, socklen_t*), std::string& ip, int& port) const {
        sockaddr_storage a{};
        socklen_t size = sizeof a;
        char host[NI_MAXHOST] = "", serv[NI_MAXSERV] = "";
        if (get(sock_, reinterpret_cast<sockaddr*>(&a), &size) == 0 &&
            getnameinfo(reinterpret_cast<sockaddr*>(&a), size, host, sizeof host, serv,
                        sizeof serv, NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
            ip = host;
            port = std::atoi(serv);
        }
    }

    int sock_;
    std::string received_;
    size_t offset_ = 0;
    int read_ms_, write_ms_;
};

// httplib's accept loop hands each connection straight to the gate (no thread of its own).
class RunAtOnce final : public httplib::TaskQueue {
  public:
    void enqueue(std::function<void()> fn) override { fn(); }
    void shutdown() override {}
};

const char* content_type(std::string_view name) {
    if (name.ends_with(".css")) return "text/css; charset=utf-8";
    if (name.ends_with(".js")) return "text/javascript; charset=utf-8";
    return "text/html; charset=utf-8";
}

}  // namespace

bool loopback_address(const std::string& address) {
    if (address == "localhost" || address == "::1") return true;
    in_addr a{};
    return inet_pton(AF_INET, address.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
}

// httplib's server with its connections held by an HttpGate (http_gate.h): httplib accepts
// (listen_after_bind, stop) and answers (process_request), but none of its threads waits on a
// connection that has not sent a whole request, so idle connections cannot starve the page.
class GatedHttpServer final : public httplib::Server {
  public:
    explicit GatedHttpServer(const HttpGateOptions& options)
        : gate_(options, [this](int sock, std::string received, int served) {
              return serve(sock, std::move(received), served);
          }) {
        new_task_queue = [] { return new RunAtOnce; };
    }
    void stop_gate() { gate_.stop(); }
    // httplib listens with a backlog of 5: a burst of connections past that has its SYNs
    // dropped, and a real request's connect waits a second for the retry. Listening again on
    // the bound socket sets the kernel's own maximum.
    void widen_backlog() { ::listen(svr_sock_, SOMAXCONN); }
    size_t held() const { return gate_.held(); }

  private:
    bool process_and_close_socket(socket_t sock) override {
        gate_.admit(sock);
        return true;
    }
    bool serve(int sock, std::string received, int served_before) {
        GateStream stream(sock, std::move(received), read_timeout_sec_, write_timeout_sec_);
        const bool last = size_t(served_before) + 1 >= keep_alive_max_count_;
        bool closed = false;
        const bool ok = process_request(stream, last, closed, nullptr);
        return ok && !closed && !last;
    }

    HttpGate gate_;
};

bool tune_host_allowed(std::string_view host, int port, bool any_name, std::string_view machine) {
    std::string suffix(1, ':');  // (not ":" + to_string: GCC 12's false -Wrestrict)
    suffix += std::to_string(port);
    if (host.size() <= suffix.size() || !host.ends_with(suffix)) return false;
    std::string name(host.substr(0, host.size() - suffix.size()));
    if (name.size() > 2 && name.front() == '[' && name.back() == ']')
        name = name.substr(1, name.size() - 2);
    if (name == "localhost" || ip_literal(name)) return true;
    return any_name && !machine.empty() && name == machine;
}

namespace {
// What a render request asks for.
struct RenderRequest {
    TuneView view = TuneView::Anaglyph;
    std::string format;  // png or rgba
    int step = 1;
    Clock::time_point t0;  // its arrival
};

// A composite for the page, with its generation and time.
struct RenderedFrame {
    uint64_t gen = 0;
    int frame = 0;
    std::shared_ptr<const FrameImages> images, hard;  // hard: Difference's hard cut
    double composite_ms = 0;
};
}  // namespace

struct TuneServer::Impl {
    TuneSession* session = nullptr;  // attach(): before serve()
    TuneServerOptions options;
    std::string token, machine;
    bool any_name = false;
    int port = 0;
    GatedHttpServer http;
    std::atomic<bool> serving{false}, stopping{false};

    std::mutex state_mutex;      // check, state, save: the session's quick calls
    std::mutex composite_mutex;  // one composite at a time
    std::atomic<uint64_t> generation{0};
    std::mutex flight_mutex;
    CancelFlag* in_flight = nullptr;             // the running composite's flag
    std::shared_ptr<const FrameImages> current;  // the last whole frame of the page's values
    std::mutex send_mutex;
    json last_send{{"gen", 0}, {"step", 0}, {"ms", 0.0}};  // the last image's sending, finished

    // The frame job (Composite frame).
    std::thread job;
    std::atomic<bool> job_running{false};
    std::atomic<int> job_done{0}, job_total{0};
    std::mutex job_mutex;
    json job_state{{"state", "idle"}};

    Impl(const TuneServerOptions& o, std::string t)
        : options(o), token(std::move(t)), http(o.connections) {}
    ~Impl() {
        if (job.joinable()) job.join();
    }

    bool allowed(const httplib::Request& req, httplib::Response& res) const;
    void configure_http();
    void routes();
    // The endpoints.
    void get_page_file(const char* name, httplib::Response& res) const;
    void get_state(httplib::Response& res);
    void post_check(const httplib::Request& req, httplib::Response& res);
    void post_render(const httplib::Request& req, httplib::Response& res);
    void get_raw(const httplib::Request& req, httplib::Response& res);
    void post_save(const httplib::Request& req, httplib::Response& res, bool as);
    void post_composite_frame(httplib::Response& res);
    void post_qc(const httplib::Request& req, httplib::Response& res);
    void post_qc_measure(const httplib::Request& req, httplib::Response& res);
    // post_render's steps.
    std::optional<RenderedFrame> composite_newest(const TuneCheck& check, TuneView view,
                                                  int step, httplib::Response& res);
    void send_image(const RenderRequest& request, const RenderedFrame& frame,
                    httplib::Response& res);
    json job_json() {
        std::lock_guard lock(job_mutex);
        json j = job_state;
        j["done"] = job_done.load();
        j["total"] = job_total.load();
        return j;
    }
};

bool TuneServer::Impl::allowed(const httplib::Request& req, httplib::Response& res) const {
    const std::string host = req.get_header_value("Host");
    if (!tune_host_allowed(host, port, any_name, machine)) {
        send_error(res, 403, "Host " + printable(host.substr(0, 64)) + " is not this server");
        return false;
    }
    if (req.has_header("Origin")) {
        const std::string origin = req.get_header_value("Origin");
        if (origin.rfind("http://", 0) != 0 ||
            !tune_host_allowed(std::string_view(origin).substr(7), port, any_name, machine)) {
            send_error(res, 403, "Origin " + printable(origin.substr(0, 64)) + " is not this page");
            return false;
        }
    }
    const std::string given = req.has_header("X-Multirig-Token")
                                  ? req.get_header_value("X-Multirig-Token")
                                  : req.get_param_value("token");
    if (!same_token(given, token)) {
        send_error(res, 401, "missing or wrong token: open the URL multirig tune printed");
        return false;
    }
    return true;
}

// httplib's limits, the reply headers, the token check before routing, errors as JSON.
void TuneServer::Impl::configure_http() {
    http.set_payload_max_length(kTuneMaxBody);
    http.set_read_timeout(5);
    http.set_write_timeout(10);
    http.set_keep_alive_timeout(int(options.connections.keep_alive_seconds));
    // The gate keeps an idle connection without a thread: the page's may serve many requests.
    http.set_keep_alive_max_count(1000);
    // The headers and the body leave in separate writes: without this, delayed ACKs hold the
    // body back ~40 ms (measured in the browser).
    http.set_tcp_nodelay(true);
    // SO_REUSEADDR only: httplib's default adds SO_REUSEPORT, with which a second server (a
    // second `multirig tune --port P`) binds the same port and takes part of its connections.
    http.set_socket_options([](socket_t sock) {
        int yes = 1;
        setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });
    http.set_default_headers({
        {"Cache-Control", "no-store"},
        {"X-Content-Type-Options", "nosniff"},
        {"X-Frame-Options", "DENY"},
        {"Referrer-Policy", "no-referrer"},
        // The page fetches nothing but this server.
        {"Content-Security-Policy",
         "default-src 'self'; img-src 'self' blob: data:; connect-src 'self'; "
         "frame-ancestors 'none'"},
    });
    http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
        return allowed(req, res) ? httplib::Server::HandlerResponse::Unhandled
                                 : httplib::Server::HandlerResponse::Handled;
    });
    http.set_exception_handler(
        [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
            try {
                std::rethrow_exception(ep);
            } catch (const Error& e) {
                send_error(res, 400, e.what());
            } catch (const Cancelled&) {
                send_error(res, 503, "stopping");
            } catch (const std::bad_alloc&) {
                send_error(res, 503, "out of memory");
            } catch (const std::exception& e) {
                send_error(res, 500, e.what());
            }
        });
}

// One handler per endpoint (tune_server.h lists them).
void TuneServer::Impl::routes() {
    configure_http();
    for (const char* name : {"index.html", "tune.css", "tune.js", "tune_keys.js", "tune_qc.js"}) {
        std::string path(1, '/');
        if (std::string_view(name) != "index.html") path += name;
        http.Get(path, [this, name](const httplib::Request&, httplib::Response& res) {
            get_page_file(name, res);
        });
    }
    using Req = const httplib::Request&;
    using Res = httplib::Response&;
    http.Get("/api/state", [this](Req, Res res) { get_state(res); });
    http.Post("/api/check", [this](Req req, Res res) { post_check(req, res); });
    http.Post("/api/render", [this](Req req, Res res) { post_render(req, res); });
    http.Get("/api/raw", [this](Req req, Res res) { get_raw(req, res); });
    http.Post("/api/save", [this](Req req, Res res) { post_save(req, res, false); });
    http.Post("/api/save-as", [this](Req req, Res res) { post_save(req, res, true); });
    http.Post("/api/composite-frame", [this](Req, Res res) { post_composite_frame(res); });
    http.Get("/api/job", [this](Req, Res res) { send_json(res, job_json()); });
    http.Post("/api/qc", [this](Req req, Res res) { post_qc(req, res); });
    http.Post("/api/qc-measure", [this](Req req, Res res) { post_qc_measure(req, res); });
}

void TuneServer::Impl::get_page_file(const char* name, httplib::Response& res) const {
    std::string bytes(*tune_page_asset(name));
    // The page's own links carry the token (every request needs it).
    for (size_t k; (k = bytes.find("__MULTIRIG_TOKEN__")) != std::string::npos;)
        bytes.replace(k, 18, token);
    res.set_content(bytes, content_type(name));
}

void TuneServer::Impl::get_state(httplib::Response& res) {
    json j;
    {
        std::lock_guard lock(state_mutex);
        j = session->state();
    }
    j["job"] = job_json();
    j["max_body"] = kTuneMaxBody;
    send_json(res, j);
}

void TuneServer::Impl::post_check(const httplib::Request& req, httplib::Response& res) {
    const json values = body_json(req);
    std::lock_guard lock(state_mutex);
    send_json(res, refusals_json(session->check(values)));
}

void TuneServer::Impl::get_raw(const httplib::Request& req, httplib::Response& res) {
    const std::string eye = req.get_param_value("eye");
    if (eye != "left" && eye != "right") throw Error("eye", "must be left or right");
    std::lock_guard lock(composite_mutex);
    if (!current) throw Error("raw", "no whole frame composited yet: render step 1 first");
    const FlatImage& img = current->eyes[eye == "left" ? 0 : 1];
    std::string bytes, names;
    for (const FlatChannel& c : img.channels) {
        names += (names.empty() ? "" : ",") + c.spec.name;
        bytes.append(reinterpret_cast<const char*>(c.values.data()),
                     c.values.size() * sizeof(float));
    }
    res.set_header("X-Multirig-Channels", names);
    res.set_content(bytes, "application/octet-stream");
}

void TuneServer::Impl::post_render(const httplib::Request& req, httplib::Response& res) {
    RenderRequest r;
    r.t0 = Clock::now();
    r.view = parse_tune_view(req.has_param("view") ? req.get_param_value("view") : "anaglyph",
                             "view");
    r.format = req.has_param("format") ? req.get_param_value("format") : "png";
    if (r.format != "rgba" && r.format != "png") throw Error("format", "must be rgba or png");
    const json values = body_json(req);
    TuneCheck check;
    {
        std::lock_guard lock(state_mutex);
        check = session->check(values);
        r.step = step_param(req, session->preview_step());
    }
    if (!check.ok()) return send_json(res, refusals_json(check), 422);
    if (job_running) return send_error(res, 503, "busy: the frame job is compositing");
    if (const auto frame = composite_newest(check, r.view, r.step, res))
        send_image(r, *frame, res);
}

// The composite of the newest values: a newer change cancels the one in flight, and one
// superseded while it waited is not run (409 for either).
// A frame not kept is read first (tune_frames.h), under the same flag: a newer change cancels
// the wait as well.
std::optional<RenderedFrame> TuneServer::Impl::composite_newest(const TuneCheck& check,
                                                                TuneView view, int step,
                                                                httplib::Response& res) {
    const std::vector<BlendSettings>& blends = check.blends;
    RenderedFrame out;
    out.frame = check.frame;
    out.gen = ++generation;
    {
        std::lock_guard lock(flight_mutex);
        if (in_flight) in_flight->store(1);
    }
    std::unique_lock lock(composite_mutex);
    if (out.gen != generation) {
        send_json(res, {{"superseded", true}}, 409);
        return std::nullopt;
    }
    CancelFlag mine{0};
    {
        std::lock_guard f(flight_mutex);
        in_flight = &mine;
    }
    const RowSubset rows{step, 0};
    bool cancelled = false;
    const auto tc = Clock::now();
    try {
        out.images = session->composite(out.frame, blends, rows, &mine);
        if (view == TuneView::Difference)
            out.hard = session->composite(out.frame, TuneSession::hard_cut(blends), rows, &mine);
        if (rows.all()) current = out.images;
    } catch (const Cancelled&) {
        cancelled = true;
    }
    out.composite_ms = ms_since(tc);
    {
        std::lock_guard f(flight_mutex);
        in_flight = nullptr;
    }
    if (!cancelled) return out;
    send_json(res, {{"cancelled", true}}, 409);
    return std::nullopt;
}

// The view, encoded (raw RGBA leaves as it is), with the server's split in X-Multirig-Meta.
void TuneServer::Impl::send_image(const RenderRequest& r, const RenderedFrame& frame,
                                  httplib::Response& res) {
    const auto te = Clock::now();
    auto img =
        std::make_shared<TuneImage>(session->view(r.view, *frame.images, frame.hard.get(), r.step));
    const bool png = r.format == "png";
    auto body = std::make_shared<std::string>(
        png ? encode_png(img->rgba.data(), img->width, img->height, 4, 1) : std::string());
    const char* bytes = png ? body->data() : reinterpret_cast<const char*>(img->rgba.data());
    const size_t size = png ? body->size() : img->rgba.size();
    const double encode_ms = ms_since(te);
    const FrameResult& result = frame.images->result;
    const json meta{{"gen", frame.gen},
                    {"frame", frame.frame},
                    // The frame's depth histogram comes with its whole frames.
                    {"histogram", r.step == 1 ? session->histogram(frame.frame) : nullptr},
                    {"view", to_string(r.view)},
                    {"format", r.format},
                    {"step", r.step},
                    {"width", img->width},
                    {"height", img->height},
                    {"frame_width", session->width()},
                    {"frame_height", session->height()},
                    {"composite_ms", frame.composite_ms},
                    {"encode_ms", encode_ms},
                    {"server_ms", ms_since(r.t0)},
                    {"last_send",
                     [this] {
                         std::lock_guard s(send_mutex);
                         return last_send;
                     }()},
                    {"parallax_max", img->parallax_max},
                    {"warnings", result.warnings},
                    {"rays", result.stats.rays},
                    // The stereo QC of the whole frame (docs/qc.md); a preview's rows are a part.
                    {"qc", r.step == 1 ? qc_figures(result) : nullptr}};
    res.set_header("X-Multirig-Meta", meta.dump());
    auto sent = std::make_shared<Clock::time_point>();
    const uint64_t gen = frame.gen;
    const int step = r.step;
    res.set_content_provider(
        size, png ? "image/png" : "application/octet-stream",
        [img, body, bytes, sent](size_t offset, size_t length, httplib::DataSink& sink) {
            if (offset == 0) *sent = Clock::now();
            return sink.write(bytes + offset, length);
        },
        [this, sent, gen, step](bool) {
            std::lock_guard s(send_mutex);
            last_send = {{"gen", gen}, {"step", step}, {"ms", ms_since(*sent)}};
        });
}

void TuneServer::Impl::post_save(const httplib::Request& req, httplib::Response& res, bool as) {
    const json values = body_json(req);
    std::lock_guard lock(state_mutex);
    const TuneCheck check = session->check(values);
    if (!check.ok()) return send_json(res, refusals_json(check), 422);
    std::string name;
    if (as) {
        if (!values.contains("name") || !values["name"].is_string() ||
            values["name"].get<std::string>().empty())
            throw Error("save as", "give the new file's name");
        name = values["name"].get<std::string>();
    }
    const TuneSession::SaveDraft d = session->draft_save(check.blends, check.keys, name);
    const bool confirm = values.value("confirm", false);
    if (confirm) session->save(d);
    send_json(res, {{"file", d.file},
                    {"diff", d.diff},
                    {"changed", d.changed},
                    {"saved", confirm},
                    {"state", session->state()}});
}

// The QC chart's points for the page's values (tune_qc.h): nothing composited.
void TuneServer::Impl::post_qc(const httplib::Request& req, httplib::Response& res) {
    const json values = body_json(req);
    std::lock_guard lock(state_mutex);
    const TuneCheck check = session->check(values);
    if (!check.ok()) return send_json(res, refusals_json(check), 422);
    send_json(res, tune_qc_json(session->qc_frames(check.blends, check.keys), session->shot().qc));
}

// Every frame of the chart composited in whole with the page's values (their QC measured), one
// after another as renders are: a newer change cancels it (409). Then the frame shown is the
// current one again (its neighbours are what the loader keeps).
void TuneServer::Impl::post_qc_measure(const httplib::Request& req, httplib::Response& res) {
    json values = body_json(req);
    std::vector<int> frames;
    TuneCheck shown;
    {
        std::lock_guard lock(state_mutex);
        shown = session->check(values);
        frames = session->qc_chart_frames();
    }
    if (!shown.ok()) return send_json(res, refusals_json(shown), 422);
    if (job_running) return send_error(res, 503, "busy: the frame job is compositing");
    for (const int frame : frames) {
        values["frame"] = frame;
        TuneCheck at;
        {
            std::lock_guard lock(state_mutex);
            at = session->check(values);
        }
        if (at.ok() && !composite_newest(at, TuneView::Left, 1, res)) return;
    }
    std::lock_guard lock(state_mutex);
    session->focus(shown.frame);
    send_json(res, tune_qc_json(session->qc_frames(shown.blends, shown.keys), session->shot().qc));
}

void TuneServer::Impl::post_composite_frame(httplib::Response& res) {
    if (job_running.exchange(true)) return send_error(res, 409, "the frame job is running");
    if (job.joinable()) job.join();
    std::string file;
    {
        std::lock_guard lock(state_mutex);
        file = session->shot().file;
    }
    {
        std::lock_guard lock(job_mutex);
        job_state = {{"state", "running"}, {"shot", file}};
    }
    job_done = 0;
    job_total = session->height();
    const int frame = session->frame();  // the frame shown when it was asked for
    job = std::thread([this, file, frame] {
        json out;
        try {
            // The shot as saved: the stamp records its file (frame_stamp.h).
            std::lock_guard lock(composite_mutex);
            const Shot shot = load_shot(file, frame);
            FrameJobOptions o = session->options();
            o.stamp = true;
            o.progress = [this](int done, int total) { job_done = done, job_total = total; };
            const FrameResult r = run_frame(shot, frame, o);
            out = {{"state", "done"},
                   {"written", r.written},
                   {"warnings", r.warnings},
                   {"seconds", r.seconds}};
        } catch (const std::exception& e) {
            out = {{"state", "failed"}, {"message", e.what()}};
        }
        {
            std::lock_guard lock(job_mutex);
            job_state = out;
        }
        job_running = false;
    });
    send_json(res, job_json(), 202);
}

TuneServer::TuneServer(TuneSession& session, const TuneServerOptions& options, std::string token)
    : TuneServer(options, std::move(token)) {
    attach(session);
}

void TuneServer::attach(TuneSession& session) { impl_->session = &session; }

TuneServer::TuneServer(const TuneServerOptions& options, std::string token)
    : impl_(std::make_unique<Impl>(options, std::move(token))) {
    Impl& m = *impl_;
    m.any_name = !loopback_address(options.bind);
    m.machine = machine_name();
    if (options.port < 0 || options.port > 65535)
        throw Error("--port", "must be in 0-65535 (0: a free port)");
    m.routes();
    if (options.port == 0) {
        m.port = m.http.bind_to_any_port(options.bind);
        if (m.port <= 0)
            throw Error("--bind", "cannot listen on " + printable(options.bind) +
                                      ": not an address of this machine");
    } else {
        if (!m.http.bind_to_port(options.bind, options.port))
            throw Error("--port", "cannot listen on " + printable(options.bind) + ":" +
                                      std::to_string(options.port) + " (in use?)");
        m.port = options.port;
    }
    m.http.widen_backlog();
}

TuneServer::~TuneServer() { stop(); }

int TuneServer::port() const { return impl_->port; }
const std::string& TuneServer::token() const { return impl_->token; }

std::string TuneServer::url() const {
    const std::string& b = impl_->options.bind;
    std::string host = loopback_address(b) || b == "0.0.0.0" || b == "::" ? "127.0.0.1" : b;
    if (host.find(':') != std::string::npos) host = "[" + host + "]";
    return "http://" + host + ":" + std::to_string(impl_->port) + "/?token=" + impl_->token;
}

void TuneServer::serve() {
    if (!impl_->session) throw std::logic_error("TuneServer::serve before attach");
    impl_->serving = true;
    if (!impl_->stopping) impl_->http.listen_after_bind();
    impl_->serving = false;
}

void TuneServer::stop() {
    // httplib's stop() does nothing before its accept loop runs: wait for it, if serve() began.
    impl_->stopping = true;
    while (impl_->serving && !impl_->http.is_running())
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    impl_->http.stop();
    impl_->http.stop_gate();
}

size_t TuneServer::connections_held() const { return impl_->http.held(); }

}  // namespace multirig
