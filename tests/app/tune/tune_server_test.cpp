// The tune server over HTTP on loopback (app/tune_server.h): the token, Host and Origin checks,
// the body cap, malformed JSON, every refused value (the shot parser's own message, by field),
// a loop of 1,000 random and hostile requests (it keeps serving, its
// memory stays bounded), Save and Save as (other keys and their order kept, the output rules),
// and the same pixels (50 concurrent clients: python/tests/test_tune.py): after values changed
// through the API, its full image is `multirig composite`'s flat output of the saved shot, with
// and without output.floating_window (a width, "auto"), and a preview has the full frame's masks.
// Idle and half-open connections (http_gate.h): 100 of them do not keep a request waiting, they
// are closed when they send no whole request, their number is bounded, keep-alive still serves.
#include "multirig/app/tune/tune_server.h"

#include <Imath/half.h>
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "multirig/io/flat_exr_reader.h"
#include "multirig/io/png_reader.h"
#include "support/frame_sequence.h"
#include "support/test_support.h"

namespace multirig {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::run_cli;
using test::TempDir;

// The shot file of the tests, its keys in an order of its own (Save keeps it).
const char* kShot = R"({
  "rigs": [
    {"name": "fg", "interaxial": 0.2, "convergence": 10.0,
     "left": "r/fg.left.exr", "right": "r/fg.right.exr"},
    {"name": "bg", "interaxial": 1.0, "convergence": 30.0,
     "left": "r/bg.left.exr", "right": "r/bg.right.exr"}
  ],
  "output": {"left": "comp/left.exr", "right": "comp/right.exr", "preview": "comp/preview"},
  "blends": [{"start": 20.0, "end": 60.0, "shape": "bezier"}],
  "engine": "auto"
}
)";

// One castle render for every test; each test gets its own shot file, session and server.
class TuneServerTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        renders_ = new TempDir;
        const auto r = run_cli("render --scene castle --size 96x40 --spp 1 -o " +
                               (renders_->path() / "r").string());
        ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    static void TearDownTestSuite() {
        delete renders_;
        renders_ = nullptr;
    }

    void SetUp() override {
        fs::create_directory_symlink(renders_->path() / "r", dir_ / "r");
        shot_ = (dir_ / "shot.json").string();
        std::ofstream(shot_) << kShot;
        open();
    }
    void TearDown() override {
        server_->stop();
        serving_.join();
    }
    // A session and a server of the shot file as it is.
    void open() {
        FrameJobOptions o;
        o.threads = 2;
        session_ = std::make_unique<TuneSession>(shot_, 0, o);
        server_ = std::make_unique<TuneServer>(*session_, options_);
        serving_ = std::thread([this] { server_->serve(); });
        client_ = client();
    }
    // Saves `values` and runs `multirig composite` on the shot file: each eye's /api/raw (the
    // last full frame) must be its flat EXR, channel for channel (the file's half channels
    // narrowed).
    void expect_raw_is_the_clis(json values);
    // Serves the test's shot with output.floating_window `window` instead.
    void reopen_with_window(const json& window) {
        TearDown();
        json shot = json::parse(kShot);
        shot["output"]["floating_window"] = window;
        std::ofstream(shot_) << shot.dump(2);
        open();
    }

    std::unique_ptr<httplib::Client> client() const {
        auto c = std::make_unique<httplib::Client>("127.0.0.1", server_->port());
        c->set_connection_timeout(10);
        c->set_read_timeout(30);
        c->set_default_headers({{"X-Multirig-Token", server_->token()}});
        return c;
    }
    httplib::Result post(const std::string& path, const json& body) const {
        return client_->Post(path.c_str(), body.dump(), "application/json");
    }
    json values() const {
        json b = json::array();
        for (const BlendSettings& s : session_->saved()) b.push_back(blend_settings_json(s));
        return {{"blends", b}};
    }
    json with(const std::string& key, const json& value) const {
        json v = values();
        v["blends"][0][key] = value;
        return v;
    }

    static TempDir* renders_;
    TuneServerOptions options_;  // a derived fixture's own, before SetUp
    TempDir dir_;
    std::string shot_;
    std::unique_ptr<TuneSession> session_;
    std::unique_ptr<TuneServer> server_;
    std::thread serving_;
    std::unique_ptr<httplib::Client> client_;
};
TempDir* TuneServerTest::renders_ = nullptr;

size_t rss_bytes() {
    std::ifstream statm("/proc/self/statm");
    size_t pages = 0, resident = 0;
    statm >> pages >> resident;
    return resident * size_t(sysconf(_SC_PAGESIZE));
}

TEST(TuneSecurity, TokensCompareWhole) {
    const std::string t = random_token();
    EXPECT_EQ(t.size(), 32u);
    EXPECT_NE(t, random_token());
    EXPECT_TRUE(same_token(t, t));
    EXPECT_FALSE(same_token(t, t.substr(0, 31)));
    EXPECT_FALSE(same_token(t, t + "0"));
    EXPECT_FALSE(same_token(t, ""));
    std::string other = t;
    other[31] = other[31] == '0' ? '1' : '0';
    EXPECT_FALSE(same_token(t, other));
}

TEST(TuneSecurity, OnlyItsOwnHost) {
    EXPECT_TRUE(tune_host_allowed("127.0.0.1:8080", 8080, false, "box"));
    EXPECT_TRUE(tune_host_allowed("localhost:8080", 8080, false, "box"));
    EXPECT_TRUE(tune_host_allowed("[::1]:8080", 8080, false, "box"));
    EXPECT_FALSE(tune_host_allowed("127.0.0.1:8081", 8080, false, "box"));
    EXPECT_FALSE(tune_host_allowed("127.0.0.1", 8080, false, "box"));
    EXPECT_FALSE(tune_host_allowed("evil.example:8080", 8080, false, "box"));
    EXPECT_FALSE(tune_host_allowed("box:8080", 8080, false, "box"));  // loopback: no names
    EXPECT_TRUE(tune_host_allowed("box:8080", 8080, true, "box"));
    EXPECT_TRUE(loopback_address("127.0.0.1"));
    EXPECT_TRUE(loopback_address("::1"));
    EXPECT_FALSE(loopback_address("0.0.0.0"));
    EXPECT_FALSE(loopback_address("192.168.1.2"));
}

TEST_F(TuneServerTest, EveryRequestNeedsTheToken) {
    httplib::Client bare("127.0.0.1", server_->port());
    for (const char* path : {"/", "/tune.js", "/tune.css", "/api/state", "/api/job"}) {
        auto r = bare.Get(path);
        ASSERT_TRUE(r) << path;
        EXPECT_EQ(r->status, 401) << path;
        r = bare.Get((std::string(path) + "?token=" + std::string(32, '0')).c_str());
        EXPECT_EQ(r->status, 401) << path;
        r = bare.Get((std::string(path) + "?token=" + server_->token()).c_str());
        EXPECT_EQ(r->status, 200) << path;
    }
    auto r = bare.Post("/api/check", values().dump(), "application/json");
    EXPECT_EQ(r->status, 401);
    // The page links its own files with the token.
    r = client_->Get("/");
    EXPECT_NE(r->body.find("tune.js?token=" + server_->token()), std::string::npos);
    EXPECT_EQ(r->get_header_value("Content-Security-Policy").find("default-src 'self'"), 0u);
}

TEST_F(TuneServerTest, ForeignHostOrOriginIsRefused) {
    const std::string own = "127.0.0.1:" + std::to_string(server_->port());
    auto r =
        client_->Get("/api/state", {{"Host", "evil.example:" + std::to_string(server_->port())}});
    EXPECT_EQ(r->status, 403);
    r = client_->Get("/api/state", {{"Origin", "http://evil.example"}});
    EXPECT_EQ(r->status, 403);
    r = client_->Get("/api/state", {{"Origin", "null"}});
    EXPECT_EQ(r->status, 403);
    r = client_->Post("/api/check", {{"Origin", "https://" + own}}, values().dump(),
                      "application/json");
    EXPECT_EQ(r->status, 403);
    r = client_->Post("/api/check", {{"Origin", "http://" + own}}, values().dump(),
                      "application/json");
    EXPECT_EQ(r->status, 200);
}

TEST_F(TuneServerTest, HugeBodyAndMalformedJsonAreRefusedAndItKeepsServing) {
    auto r = client_->Post("/api/check", std::string(kTuneMaxBody + 1, ' '), "application/json");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 413);
    for (const char* bad : {"{", "[1,2", "{\"blends\": [", "\xff\xfe", "nul", ""}) {
        r = client_->Post("/api/check", bad, "application/json");
        ASSERT_TRUE(r);
        EXPECT_EQ(r->status, 400) << bad;
        EXPECT_NE(json::parse(r->body).at("error").get<std::string>().find("request body"),
                  std::string::npos)
            << r->body;
    }
    r = client_->Get("/api/state");
    EXPECT_EQ(r->status, 200);
}

TEST_F(TuneServerTest, EveryRefusedValueNamesItsControlWithTheParsersMessage) {
    struct Case {
        json values;
        std::string field, message;
    };
    json two = values();
    two["blends"].push_back(two["blends"][0]);
    json inconsistent = with("start", 2.0);
    inconsistent["blends"][0]["end"] = 3.0;
    const std::vector<Case> cases = {
        {with("start", 70.0), "blends[0]", "start (70) must be less than end (60)"},
        {with("start", 0.0), "blends[0].start", "must be > 0"},
        {with("start", "20"), "blends[0].start", ""},
        {with("end", nullptr), "blends[0].end", ""},
        {with("tension", 0.0), "blends[0].tension", "must be in (0, 1]"},
        {with("tension", 1.5), "blends[0].tension", "must be in (0, 1]"},
        {with("tension", 1.0), "blends[0].tension", "reverses depth"},
        {with("ratio", 0.0), "blends[0].ratio", ""},
        {with("ratio", 1e9), "blends[0].ratio", ""},
        {with("shape", "spline"), "blends[0].shape", "must be one of linear, bezier, hard"},
        {with("weights", "cubic"), "blends[0].weights", "must be one of linear, smooth"},
        {with("alpha", "over"), "blends[0].alpha", "must be one of mix, paper"},
        {with("resample", "cubic"), "blends[0].resample", "must be one of linear, nearest"},
        {with("visibility", "yes"), "blends[0].visibility", ""},
        {with("colour", 1), "blends[0].colour", "unknown key"},
        {inconsistent, "blends[0]", "px"},
        {two, "blends", "one blend per pair of rigs"},
        {json::array(), "blends", ""},
        {json{{"blends", 1}}, "blends", ""},
    };
    for (const Case& c : cases) {
        auto r = post("/api/check", c.values);
        ASSERT_TRUE(r);
        ASSERT_EQ(r->status, 200) << r->body;
        const json j = json::parse(r->body);
        ASSERT_EQ(j["refusals"].size(), 1u) << c.values.dump() << " " << j["refusals"].dump();
        EXPECT_EQ(j["refusals"][0]["field"], c.field) << j["refusals"].dump();
        const std::string message = j["refusals"][0]["message"];
        EXPECT_EQ(message.rfind(shot_, 0), 0u) << message;  // the parser's "<file>: <path>: ..."
        EXPECT_NE(message.find(c.message), std::string::npos) << message;
        // The same through the shot parser's own errors: the render is refused, never failed.
        r = post("/api/render?step=1", c.values);
        ASSERT_TRUE(r);
        EXPECT_EQ(r->status, 422) << c.values.dump();
        EXPECT_EQ(json::parse(r->body)["refusals"][0]["message"], message);
    }
    // A tension that reverses depth says which tensions do not.
    const json j = json::parse(post("/api/check", with("tension", 1.0))->body);
    EXPECT_NE(j["refusals"][0]["message"].get<std::string>().find("keeps it monotone"),
              std::string::npos);
    EXPECT_FALSE(j["analysis"]["blends"][0]["monotone"].get<bool>());  // the plot shows why
    // Bad parameters of a render.
    for (const char* q : {"view=top", "step=0", "step=65", "step=x", "format=jpeg"}) {
        auto r = post(std::string("/api/render?") + q, values());
        EXPECT_EQ(r->status, 400) << q;
    }
    EXPECT_EQ(client_->Get("/api/state")->status, 200);
}

TEST_F(TuneServerTest, RendersEveryViewAsRgbaOrPngWithTheServersSplit) {
    const int W = session_->width(), H = session_->height();
    for (const char* view : {"anaglyph", "sbs", "left", "right", "difference", "parallax"}) {
        for (const char* step : {"1", "4"}) {
            for (const char* format : {"rgba", "png"}) {
                const std::string path =
                    std::string("/api/render?view=") + view + "&step=" + step + "&format=" + format;
                auto r = post(path, with("start", 25.0));
                ASSERT_TRUE(r);
                ASSERT_EQ(r->status, 200) << path << " " << r->body;
                const json meta = json::parse(r->get_header_value("X-Multirig-Meta"));
                const int k = std::stoi(step);
                const int w = (std::string(view) == "sbs" ? 2 : 1) * ((W + k - 1) / k);
                EXPECT_EQ(meta["width"], w) << path;
                EXPECT_EQ(meta["height"], (H + k - 1) / k) << path;
                for (const char* key : {"composite_ms", "encode_ms"})
                    EXPECT_TRUE(meta[key].is_number()) << key;
                EXPECT_TRUE(meta["last_send"]["ms"].is_number());
                // The full frame carries its stereo QC (docs/qc.md), a preview's part of the rows
                // none.
                if (k == 1) {
                    ASSERT_TRUE(meta["qc"].is_object()) << path;
                    EXPECT_EQ(meta["qc"]["width"], W);
                    EXPECT_TRUE(meta["qc"]["parallax_px"]["min"].is_number());
                    EXPECT_FALSE(meta["qc"].contains("histogram"));
                } else {
                    EXPECT_TRUE(meta["qc"].is_null()) << path;
                }
                if (std::string(format) == "rgba")
                    EXPECT_EQ(r->body.size(), size_t(meta["width"]) * size_t(meta["height"]) * 4);
                else
                    EXPECT_EQ(r->body.substr(1, 3), "PNG");
                if (std::string(view) == "parallax") {
                    EXPECT_GT(meta["parallax_max"], 0.0);
                }
            }
        }
    }
    // The views differ: a changed value changes the image.
    const auto a = post("/api/render?view=left&step=1", with("start", 25.0))->body;
    const auto b = post("/api/render?view=left&step=1", with("start", 40.0))->body;
    EXPECT_NE(a, b);
}

TEST_F(TuneServerTest, PreviewRowsAreTheFullFramesRows) {
    std::vector<BlendSettings> blends = session_->saved();
    blends[0].start = 30;
    const auto full = session_->composite(blends, {}, nullptr);
    const auto part = session_->composite(blends, RowSubset{3, 0}, nullptr);
    const FlatImage &f = full->eyes[1], &p = part->eyes[1];
    ASSERT_EQ(f.channels.size(), p.channels.size());
    ASSERT_EQ(p.data_window.height(), (session_->height() + 2) / 3);
    for (size_t c = 0; c < f.channels.size(); ++c)
        for (int y = 0; y < session_->height(); y += 3)
            for (int x = 0; x < session_->width(); ++x)
                ASSERT_EQ(f.at(int(c), x, y), p.at(int(c), x, y / 3)) << f.channels[c].spec.name;
    // A set flag stops a composite, and the session composites after it.
    CancelFlag stop{1};
    blends[0].start = 31;
    EXPECT_THROW(session_->composite(blends, {}, &stop), Cancelled);
    EXPECT_NO_THROW(session_->composite(blends, {}, nullptr));
}

TEST_F(TuneServerTest, ThousandHostileRequestsLeaveItServingInBoundedMemory) {
    std::mt19937_64 rng(33);
    auto pick = [&](int n) { return int(rng() % uint64_t(n)); };
    const std::vector<std::string> paths = {"/",
                                            "/tune.js",
                                            "/api/state",
                                            "/api/check",
                                            "/api/render",
                                            "/api/raw?eye=left",
                                            "/api/raw?eye=../../etc/passwd",
                                            "/api/save",
                                            "/api/save-as",
                                            "/api/job",
                                            "/../shot.json",
                                            "/api/render?view=sbs&step=auto&format=png",
                                            "/api/render?step=99999999999999",
                                            "/%00",
                                            "/api/render?view=%ff"};
    auto random_value = [&]() -> json {
        switch (pick(9)) {
            case 0:
                return 1e308;
            case 1:
                return -1.0;
            case 2:
                return "x";
            case 3:
                return nullptr;
            case 4:
                return json::array({1, 2});
            case 5:
                return std::nan("");
            case 6:
                return 20.0 + pick(40);
            case 7:
                return json::object({{"a", 1}});
            default:
                return true;
        }
    };
    size_t rss_after_warmup = 0;
    int served = 0;
    for (int k = 0; k < 1000; ++k) {
        if (k == 100) rss_after_warmup = rss_bytes();
        auto c = client();
        httplib::Headers headers;
        if (pick(4) == 0) headers.emplace("X-Multirig-Token", random_token());
        if (pick(8) == 0) headers.emplace("Origin", "http://evil.example");
        if (pick(8) == 0)
            headers.emplace("Host", "rebind.example:" + std::to_string(server_->port()));
        std::string body;
        switch (pick(5)) {
            case 0: {
                json v = values();
                for (int n = pick(4); n >= 0; --n) {
                    const char* keys[] = {"start",      "end",     "shape",  "ratio",
                                          "tension",    "weights", "alpha",  "resample",
                                          "visibility", "name",    "confirm"};
                    v["blends"][0][keys[pick(11)]] = random_value();
                }
                if (pick(3) == 0) v["name"] = pick(2) ? "../escape.json" : "/etc/passwd";
                body = v.dump(-1, ' ', false, json::error_handler_t::replace);
                break;
            }
            case 1:
                body.resize(size_t(pick(70000)));
                for (char& ch : body) ch = char(rng());
                break;
            case 2:
                body = std::string(size_t(pick(3000)), '[');
                break;
            case 3:
                body = "{\"blends\": [" + std::string(size_t(pick(1000)), '{');
                break;
            default:
                body = values().dump();
        }
        const std::string& path = paths[size_t(pick(int(paths.size())))];
        auto r = pick(3) == 0 ? c->Get(path.c_str(), headers)
                              : c->Post(path.c_str(), headers, body, "application/json");
        if (r) {
            ++served;
            EXPECT_LT(r->status, 500) << path << " " << r->body.substr(0, 200);
        }
    }
    EXPECT_EQ(served, 1000);
    // Still serving, the shot file untouched, nothing written beside it.
    EXPECT_EQ(client_->Get("/api/state")->status, 200);
    EXPECT_EQ(test::file_bytes(shot_), kShot);
    EXPECT_FALSE(fs::exists(dir_ / "escape.json"));
    EXPECT_FALSE(fs::exists(dir_.path().parent_path() / "escape.json"));
    // Memory: what 900 more requests add is bounded (no cache or queue grows with them). Under
    // AddressSanitizer freed memory waits in its quarantine (256 MiB by default) before reuse.
#if defined(__SANITIZE_ADDRESS__)
    constexpr size_t kGrowth = size_t(64 + 256) << 20;
#else
    constexpr size_t kGrowth = size_t(64) << 20;
#endif
    EXPECT_LT(rss_bytes(), rss_after_warmup + kGrowth);
}

TEST_F(TuneServerTest, SaveWritesOnlyTheChangedKeysKeepingTheRest) {
    json v = with("start", 25.0);
    v["blends"][0]["weights"] = "smooth";
    auto r = post("/api/save", v);  // a draft: nothing written yet
    ASSERT_EQ(r->status, 200) << r->body;
    json j = json::parse(r->body);
    EXPECT_FALSE(j["saved"].get<bool>());
    EXPECT_EQ(test::file_bytes(shot_), kShot);
    EXPECT_NE(j["diff"].get<std::string>().find("- "), std::string::npos);
    EXPECT_NE(j["diff"].get<std::string>().find("+ "), std::string::npos);
    EXPECT_EQ(j["changed"].size(), 2u) << j["changed"];
    v["confirm"] = true;
    r = post("/api/save", v);
    ASSERT_EQ(r->status, 200) << r->body;
    const std::string text = test::file_bytes(shot_);
    const auto saved = nlohmann::ordered_json::parse(text);
    std::vector<std::string> keys;
    for (const auto& [k, value] : saved.items()) keys.push_back(k);
    EXPECT_EQ(keys, (std::vector<std::string>{"rigs", "output", "blends", "engine"}));
    EXPECT_EQ(saved["blends"][0]["start"], 25.0);
    EXPECT_EQ(saved["blends"][0]["weights"], "smooth");
    EXPECT_EQ(saved["blends"][0]["shape"], "bezier");
    EXPECT_FALSE(saved["blends"][0].contains("tension"));  // unchanged: not written
    EXPECT_EQ(saved["rigs"], nlohmann::ordered_json::parse(kShot)["rigs"]);
    // Only the changed values' bytes: the file's layout stays.
    std::string expect = kShot;
    expect.replace(expect.find("20.0"), 4, "25.0");
    expect.replace(expect.find("\"bezier\"") + 8, 0, ", \"weights\": \"smooth\"");
    EXPECT_EQ(text, expect);
    EXPECT_EQ(load_shot(shot_).blends[0].start, 25.0);
    EXPECT_EQ(session_->saved()[0].weights, WeightCurve::Smooth);
    // Nothing changed since: an empty change.
    r = post("/api/save", v);
    EXPECT_TRUE(json::parse(r->body)["changed"].empty());
}

TEST_F(TuneServerTest, SaveAsTakesABareNewNameUnderTheOutputRules) {
    const json v = with("end", 70.0);
    for (const std::string name :
         {"../x.json", "/tmp/x.json", "sub/x.json", "x.txt", "", "shot.json", "..", "a\nb.json"}) {
        json w = v;
        w["name"] = name;
        w["confirm"] = true;
        auto r = post("/api/save-as", w);
        EXPECT_EQ(r->status, 400) << name << " " << r->body.substr(0, 300);
    }
    EXPECT_EQ(post("/api/save-as", v)->status, 400);  // no name
    json w = v;
    w["name"] = "shot_v2.json";
    w["confirm"] = true;
    auto r = post("/api/save-as", w);
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(test::file_bytes(shot_), kShot);  // the original is untouched
    EXPECT_EQ(load_shot((dir_ / "shot_v2.json").string()).blends[0].end, 70.0);
    EXPECT_EQ(session_->shot().file, (dir_ / "shot_v2.json").string());
    r = post("/api/save-as", w);  // now it exists
    EXPECT_EQ(r->status, 400);
}

TEST_F(TuneServerTest, CompositeFrameRunsTheFrameJobWithItsStamp) {
    auto r = post("/api/composite-frame", json::object());
    ASSERT_EQ(r->status, 202) << r->body;
    json job;
    for (int polls = 0; polls < 6000; ++polls) {  // the job's end, not a time limit
        job = json::parse(client_->Get("/api/job")->body);
        if (job["state"] != "running") break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_EQ(job["state"], "done") << job.dump();
    EXPECT_EQ(job["done"], session_->height());
    EXPECT_TRUE(fs::exists(dir_ / "comp" / "left.exr"));
    EXPECT_TRUE(fs::exists(dir_ / "comp" / "preview.anaglyph.png"));
    EXPECT_TRUE(fs::exists(dir_ / "shot.stamps" / "0000.json"));
    EXPECT_EQ(json::parse(client_->Get("/api/state")->body)["job"]["state"], "done");
}

TEST_F(TuneServerTest, FullImageIsTheCompositeOfTheSavedShotBitForBit) {
    json v = with("start", 24.0);
    v["blends"][0]["end"] = 52.0;
    v["blends"][0]["shape"] = "linear";
    v["blends"][0]["weights"] = "smooth";
    v["blends"][0]["resample"] = "nearest";
    const auto anaglyph = post("/api/render?step=1&view=anaglyph&format=rgba", v);
    ASSERT_EQ(anaglyph->status, 200);
    expect_raw_is_the_clis(v);
    // The page's anaglyph is the anaglyph preview composite writes.
    const Rgba8Image png = read_png((dir_ / "comp" / "preview.anaglyph.png").string());
    ASSERT_EQ(png.rgba.size(), anaglyph->body.size());
    EXPECT_TRUE(std::equal(png.rgba.begin(), png.rgba.end(),
                           reinterpret_cast<const unsigned char*>(anaglyph->body.data())));
}

// output.floating_window, a width or "auto" (measured for the values shown): the full image is
// the CLI's masked one, and a preview of the same values has the same masked columns.
TEST_F(TuneServerTest, FullImageHasTheCompositesFloatingWindowBitForBit) {
    for (const json& window : {json(7), json("auto")}) {
        SCOPED_TRACE(window.dump());
        reopen_with_window(window);
        json v = with("start", 24.0);
        v["blends"][0]["end"] = 52.0;
        v["blends"][0]["shape"] = "linear";
        const auto r = post("/api/render?step=1&view=left&format=rgba", v);
        ASSERT_EQ(r->status, 200) << r->body;
        const json masks =
            json::parse(r->get_header_value("X-Multirig-Meta"))["qc"]["floating_window"];
        const int left = masks.at("left_px"), right = masks.at("right_px");
        if (window.is_number()) {
            EXPECT_EQ(left, 7);
            EXPECT_EQ(right, 7);
        }
        EXPECT_GT(left + right, 0) << "the test needs a window to compare";
        expect_raw_is_the_clis(v);
        // A preview of these values: the full frame's rows, masks included.
        const auto full = session_->composite(session_->saved(), {}, nullptr);
        const auto part = session_->composite(session_->saved(), RowSubset{3, 1}, nullptr);
        for (size_t e = 0; e < 2; ++e) {
            const FlatImage &f = full->eyes[e], &p = part->eyes[e];
            ASSERT_EQ(f.channels.size(), p.channels.size());
            for (size_t c = 0; c < f.channels.size(); ++c)
                for (int y = 1; y < session_->height(); y += 3)
                    for (int x = 0; x < session_->width(); ++x)
                        ASSERT_EQ(f.at(int(c), x, y), p.at(int(c), x, y / 3))
                            << e << " " << f.channels[c].spec.name << " " << x << "," << y;
        }
        // A preview of values not composited in whole yet: the last full frame's masks (an
        // opaque black left edge in the left eye).
        std::vector<BlendSettings> moved = session_->saved();
        moved[0].start = 26;
        const auto preview = session_->composite(moved, RowSubset{3, 0}, nullptr);
        const FlatImage& ahead = preview->eyes[0];
        const int a = ahead.find("A"), red = ahead.find("R");
        for (int y = 0; y < ahead.data_window.height(); ++y)
            for (int x = 0; x < left; ++x) {
                ASSERT_EQ(ahead.at(a, x, y), 1.0f) << x << "," << y;
                ASSERT_EQ(ahead.at(red, x, y), 0.0f) << x << "," << y;
            }
    }
}

void TuneServerTest::expect_raw_is_the_clis(json v) {
    v["confirm"] = true;
    ASSERT_EQ(post("/api/save", v)->status, 200);
    const auto r = run_cli("composite " + shot_, 60);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const char* eye : {"left", "right"}) {
        const auto raw = client_->Get((std::string("/api/raw?eye=") + eye).c_str());
        ASSERT_EQ(raw->status, 200);
        const FlatImage file =
            read_flat_exr((dir_ / "comp" / (std::string(eye) + ".exr")).string());
        const size_t n = size_t(session_->width()) * size_t(session_->height());
        std::vector<std::string> names;
        std::stringstream list(raw->get_header_value("X-Multirig-Channels"));
        for (std::string name; std::getline(list, name, ',');) names.push_back(name);
        ASSERT_EQ(raw->body.size(), names.size() * n * sizeof(float));
        int compared = 0;
        for (size_t c = 0; c < names.size(); ++c) {
            const int fc = file.find(names[c]);
            if (fc < 0) continue;  // the session's parallax channel (the heat map)
            const auto& values = file.channels[size_t(fc)].values;
            ASSERT_EQ(values.size(), n);
            for (size_t i = 0; i < n; ++i) {
                float api;
                std::memcpy(&api, raw->body.data() + (c * n + i) * sizeof(float), sizeof api);
                // The file narrows a half channel; the session holds the float before it.
                const bool narrowed = file.channels[size_t(fc)].spec.type == SampleType::Half;
                const float expect = narrowed ? float(half(api)) : api;
                ASSERT_EQ(values[i], expect) << eye << " " << names[c] << " pixel " << i;
            }
            ++compared;
        }
        EXPECT_EQ(compared, int(file.channels.size())) << eye;
    }
}

}  // namespace
}  // namespace multirig

namespace multirig {
namespace {

// A loopback connection to `port`, or -1.
int connect_to(int port) {
    const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(uint16_t(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (fd >= 0 && connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) return fd;
    if (fd >= 0) close(fd);
    return -1;
}

bool send_all(int fd, const std::string& bytes) {
    return send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL) == ssize_t(bytes.size());
}

// Whether the server has closed `fd` (EOF or a reset), waiting up to `ms` for it.
bool closed_by_server(int fd, int ms) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, ms) <= 0) return false;
    char byte;
    return recv(fd, &byte, 1, MSG_PEEK | MSG_DONTWAIT) <= 0;
}

// Half of a request's head: the request line and one header, then nothing.
std::string half_head(int port) {
    return "GET /api/state HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n";
}

// Waits (bounded: a hang fails) until `done()` holds; whether it did.
template <typename Done>
bool eventually(Done done) {
    for (int k = 0; k < 30000; ++k) {
        if (done()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return done();
}

struct Sockets {
    std::vector<int> fds;
    ~Sockets() {
        for (const int fd : fds) close(fd);
    }
};

// One response on `fd`: its status, after reading its head and Content-Length bytes of body.
int read_response(int fd) {
    std::string got;
    char buf[4096];
    size_t head_end = std::string::npos;
    size_t length = 0;
    while (head_end == std::string::npos || got.size() < head_end + 4 + length) {
        pollfd p{fd, POLLIN, 0};
        if (poll(&p, 1, 30000) <= 0) return -1;
        const ssize_t n = recv(fd, buf, sizeof buf, 0);
        if (n <= 0) return -1;
        got.append(buf, size_t(n));
        if (head_end == std::string::npos && (head_end = got.find("\r\n\r\n")) != std::string::npos) {
            const size_t k = got.find("Content-Length: ");
            if (k != std::string::npos && k < head_end) length = std::stoul(got.substr(k + 16));
        }
    }
    return std::stoi(got.substr(9, 3));
}

// Half-open connections that never time out in the test: they are all still open when the
// request is answered, so it was not answered only after they were dropped.
class TuneIdleConnectionsTest : public TuneServerTest {
  protected:
    TuneIdleConnectionsTest() { options_.connections.head_seconds = 600; }
};

}  // namespace

TEST_F(TuneIdleConnectionsTest, HundredHalfOpenConnectionsDoNotKeepARequestWaiting) {
    Sockets idle;
    for (int k = 0; k < 100; ++k) {
        const int fd = connect_to(server_->port());
        ASSERT_GE(fd, 0);
        idle.fds.push_back(fd);
        ASSERT_TRUE(send_all(fd, half_head(server_->port())));
    }
    ASSERT_TRUE(eventually([&] { return server_->connections_held() >= 100; }))
        << server_->connections_held();
    const auto t0 = std::chrono::steady_clock::now();
    auto r = client()->Get("/api/state");
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    EXPECT_TRUE(json::parse(r->body).contains("saved")) << r->body;
    // Answered while every half-open connection was held, none closed to make room.
    for (const int fd : idle.fds) EXPECT_FALSE(closed_by_server(fd, 0));
    EXPECT_GE(server_->connections_held(), 100u);
    // The figure of docs/tune.md ("Idle connections"); no bound on it here (tests do not time).
    std::cout << "a request beside 100 half-open connections: " << ms << " ms\n";
}

TEST_F(TuneServerTest, ConnectionsWithoutAWholeRequestAreClosed) {
    TearDown();
    options_.connections.head_seconds = 0.5;
    open();
    Sockets idle;
    for (int k = 0; k < 20; ++k) {
        idle.fds.push_back(connect_to(server_->port()));
        ASSERT_GE(idle.fds.back(), 0);
        if (k % 2) {
            ASSERT_TRUE(send_all(idle.fds.back(), half_head(server_->port())));
        }
    }
    for (const int fd : idle.fds) EXPECT_TRUE(closed_by_server(fd, 30000));
    EXPECT_TRUE(eventually([&] { return server_->connections_held() == 0; }));
    EXPECT_EQ(client_->Get("/api/state")->status, 200);
}

TEST_F(TuneServerTest, HeldConnectionsAreBoundedInNumberAndMemory) {
    TearDown();
    options_.connections.max_connections = 32;
    options_.connections.head_seconds = 600;  // only the bound closes them
    open();
    const size_t rss_before = rss_bytes();
    Sockets idle;
    const std::string almost_a_head = half_head(server_->port()) + "X-Pad: " + std::string(12000, 'a');
    for (int k = 0; k < 300; ++k) {
        idle.fds.push_back(connect_to(server_->port()));
        ASSERT_GE(idle.fds.back(), 0);
        send_all(idle.fds.back(), almost_a_head);
        EXPECT_LE(server_->connections_held(), 32u);
    }
    ASSERT_TRUE(eventually([&] { return server_->connections_held() == 32; }))
        << server_->connections_held();
    // The newest 32 are held, every older one was closed to make room.
    auto closed = [&] {
        size_t n = 0;
        for (const int fd : idle.fds) n += closed_by_server(fd, 0) ? 1 : 0;
        return n;
    };
    EXPECT_TRUE(eventually([&] { return closed() == 300u - 32u; })) << closed();
    for (size_t k = 300 - 32; k < 300; ++k) EXPECT_FALSE(closed_by_server(idle.fds[k], 0)) << k;
    // 300 connections of 12 KB each: the gate holds 32 of them (~0.4 MB), not 300.
    EXPECT_LT(rss_bytes(), rss_before + (size_t(32) << 20));
    // A whole request still comes through, the idle connections making room for it.
    EXPECT_EQ(client()->Get("/api/state")->status, 200);
}

TEST_F(TuneServerTest, KeptAliveConnectionServesRequestAfterRequest) {
    const int fd = connect_to(server_->port());
    ASSERT_GE(fd, 0);
    Sockets one{{fd}};
    const std::string request = "GET /api/state HTTP/1.1\r\nHost: 127.0.0.1:" +
                                std::to_string(server_->port()) +
                                "\r\nX-Multirig-Token: " + server_->token() + "\r\n\r\n";
    for (int k = 0; k < 20; ++k) {
        ASSERT_TRUE(send_all(fd, request)) << k;
        ASSERT_EQ(read_response(fd), 200) << k;
        EXPECT_FALSE(closed_by_server(fd, 0)) << k;
    }
}

}  // namespace multirig
