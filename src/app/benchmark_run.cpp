#include "multirig/app/benchmark_run.h"

#include <ImfCompositeDeepScanLine.h>
#include <ImfDeepScanLineInputFile.h>
#include <ImfFrameBuffer.h>
#include <sys/resource.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>

#include "multirig/base/echoed.h"
#include "multirig/base/error.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/io/exr_reader.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/compositor.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/shot.h"

namespace multirig {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

uint64_t peak_rss_bytes() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return uint64_t(u.ru_maxrss) * 1024;  // Linux: kilobytes
}

const char* const kInputs[2][2] = {{"fg.left.exr", "fg.right.exr"}, {"bg.left.exr", "bg.right.exr"}};

std::string input(const std::string& dir, int rig, int eye) {
    return (fs::path(dir) / kInputs[rig][eye]).string();
}

// The shot of a render folder: the built-in scenes' rigs (docs/scenes.md: fg b 0.2 zc 10,
// bg b 1.0 zc 30) and blend [20, 60), camera from the headers, flat outputs to `scratch`.
std::string write_shot(const std::string& dir, const std::string& scratch, const std::string& tag,
                       const std::string& blend) {
    fs::create_directories(scratch);
    nlohmann::json j;
    j["rigs"] = nlohmann::json::array();
    const char* names[2] = {"fg", "bg"};
    const double b[2] = {0.2, 1.0}, zc[2] = {10.0, 30.0};
    for (int k = 0; k < 2; ++k)
        j["rigs"].push_back({{"name", names[k]},
                             {"interaxial", b[k]},
                             {"convergence", zc[k]},
                             {"left", fs::absolute(input(dir, k, 0)).string()},
                             {"right", fs::absolute(input(dir, k, 1)).string()}});
    nlohmann::json bl = {{"start", 20.0}, {"end", 60.0}};
    if (!blend.empty()) {
        const BlendVariant v = parse_blend_variant(blend, "bench: blend");
        bl["resample"] = to_string(v.resample);
        bl["visibility"] = v.visibility;
    }
    j["blends"] = nlohmann::json::array({bl});
    const fs::path out = fs::absolute(fs::path(scratch));
    j["output"] = {{"left", (out / (tag + ".left.exr")).string()},
                   {"right", (out / (tag + ".right.exr")).string()}};
    const std::string file = (out / (tag + ".shot.json")).string();
    write_text_file(file, j.dump(2) + "\n");  // exclusive temporary, renamed (output_file.h)
    return file;
}

nlohmann::json run_engine(const BenchConfig& c) {
    const std::string shot_file = write_shot(c.dir, c.scratch, "engine", c.blend);
    const Shot shot = load_shot(shot_file, 0);
    const Camera cam = *shot.camera;
    std::vector<Rig> rigs;
    for (const ShotRig& r : shot.rigs) rigs.push_back(r.rig);
    const auto t_read = Clock::now();
    std::vector<std::array<DeepRows, 2>> rows(2);
    for (int k = 0; k < 2; ++k)
        for (int e = 0; e < 2; ++e) rows[size_t(k)][size_t(e)] = read_deep_exr(input(c.dir, k, e));
    const double read_s = since(t_read);
    std::vector<std::array<const DeepRows*, 2>> inputs;
    for (auto& r : rows) inputs.push_back({&r[0], &r[1]});
    CompositorOptions o;
    o.engine = c.engine;
    o.engine_options.quadtree_depth = c.quadtree_depth;
    o.threads = c.threads;
    Compositor comp(cam, rigs, shot.blends, o);
    CompositeStats stats;
    std::array<Compositor::EyeRows, 2> out;
    double checksum = 0;
    const auto t0 = Clock::now();
    for (int y = 0; y < cam.height; y += 16) {
        const int y1 = std::min(cam.height, y + 16);
        comp.composite_rows(inputs, y, y1, out, stats);
        // Keep the result observable (alpha of one pixel per block).
        checksum += out[0].flat.channels.back().values.empty() ? 0.0
                                                                : out[0].flat.channels[0].values[0];
    }
    const double seconds = since(t0);
    nlohmann::json j;
    j["seconds"] = seconds;
    j["read_seconds"] = read_s;
    j["stats"] = stats.to_json();
    j["checksum"] = checksum;
    return j;
}

nlohmann::json run_frame_config(const BenchConfig& c) {
    const std::string shot_file =
        write_shot(c.dir, c.scratch, std::string("frame-") + to_string(c.engine), c.blend);
    const auto t0 = Clock::now();
    const Shot shot = load_shot(shot_file, 0);
    FrameJobOptions o;
    o.engine = c.engine;
    o.threads = c.threads;
    o.engine_options.quadtree_depth = c.quadtree_depth;
    const FrameResult r = run_frame(shot, 0, o);
    nlohmann::json j;
    j["seconds"] = since(t0);
    j["stats"] = r.stats.to_json();
    j["written"] = r.written;
    return j;
}


nlohmann::json run_openexr(const BenchConfig& c, bool per_eye) {
    const auto t0 = Clock::now();
    double checksum = 0;
    try {
        if (per_eye) {
            for (int e = 0; e < 2; ++e)
                checksum += composite_deep_scanline({input(c.dir, 0, e), input(c.dir, 1, e)});
        } else {
            for (int k = 0; k < 2; ++k)
                for (int e = 0; e < 2; ++e) checksum += composite_deep_scanline({input(c.dir, k, e)});
        }
    } catch (const std::exception& ex) {
        throw Error(c.dir, std::string("CompositeDeepScanLine: ") + ex.what());
    }
    nlohmann::json j;
    j["seconds"] = since(t0);
    j["checksum"] = checksum;
    return j;
}

nlohmann::json run_oiiotool(const BenchConfig& c) {
    fs::create_directories(c.scratch);
    double total = 0;
    nlohmann::json each = nlohmann::json::array();
    for (int k = 0; k < 2; ++k)
        for (int e = 0; e < 2; ++e) {
            const std::string out =
                (fs::path(c.scratch) / (std::string("oiio.") + kInputs[k][e])).string();
            const std::string cmd = "oiiotool --threads " + std::to_string(std::max(c.threads, 0)) +
                                    " '" + input(c.dir, k, e) + "' --flatten -o '" + out + "'";
            const auto t0 = Clock::now();
            const int rc = std::system(cmd.c_str());
            const double s = since(t0);
            if (rc != 0) throw Error(input(c.dir, k, e), "oiiotool failed: " + cmd);
            total += s;
            each.push_back(s);
        }
    nlohmann::json j;
    j["seconds"] = total;
    j["each"] = each;
    return j;
}

}  // namespace

double composite_deep_scanline(const std::vector<std::string>& sources) {
    std::vector<std::unique_ptr<Imf::DeepScanLineInputFile>> files;
    Imf::CompositeDeepScanLine comp;
    for (const auto& p : sources) {
        files.push_back(std::make_unique<Imf::DeepScanLineInputFile>(p.c_str()));
        comp.addSource(files.back().get());
    }
    const Imath::Box2i dw = comp.dataWindow();
    const size_t w = size_t(dw.max.x - dw.min.x + 1), h = size_t(dw.max.y - dw.min.y + 1);
    std::vector<std::vector<float>> planes(4, std::vector<float>(w * h));
    Imf::FrameBuffer fb;
    const char* names[] = {"R", "G", "B", "A"};
    for (int ch = 0; ch < 4; ++ch) {
        char* base = reinterpret_cast<char*>(planes[size_t(ch)].data()) -
                     (ptrdiff_t(dw.min.x) + ptrdiff_t(dw.min.y) * ptrdiff_t(w)) *
                         ptrdiff_t(sizeof(float));
        fb.insert(names[ch], Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * w));
    }
    comp.setFrameBuffer(fb);
    comp.readPixels(dw.min.y, dw.max.y);
    return double(planes[3][w * h / 2]);
}

nlohmann::json BenchConfig::to_json() const {
    return {{"kind", kind},       {"dir", dir},
            {"scratch", scratch}, {"engine", multirig::to_string(engine)},
            {"threads", threads}, {"quadtree_depth", quadtree_depth},
            {"blend", blend}};
}

BlendVariant parse_blend_variant(const std::string& text, const std::string& where) {
    const size_t slash = text.find('/');
    const std::string v = slash == std::string::npos ? "" : text.substr(slash + 1);
    if (slash == std::string::npos || (v != "true" && v != "false"))
        throw Error(where, echoed(text) + " must be RESAMPLE/VISIBILITY, e.g. nearest/false");
    return {parse_resample(text.substr(0, slash), where), v == "true"};
}

BenchConfig BenchConfig::from_json(const nlohmann::json& j) {
    BenchConfig c;
    c.kind = j.at("kind").get<std::string>();
    c.dir = j.at("dir").get<std::string>();
    c.scratch = j.at("scratch").get<std::string>();
    c.engine = parse_engine_kind(j.at("engine").get<std::string>());
    c.threads = j.at("threads").get<int>();
    c.quadtree_depth = j.at("quadtree_depth").get<int>();
    c.blend = j.value("blend", "");
    if (!c.blend.empty()) parse_blend_variant(c.blend, "bench --child: blend");
    return c;
}

nlohmann::json run_bench_config(const BenchConfig& c) {
    nlohmann::json j;
    if (c.kind == "engine")
        j = run_engine(c);
    else if (c.kind == "frame")
        j = run_frame_config(c);
    else if (c.kind == "openexr")
        j = run_openexr(c, false);
    else if (c.kind == "openexr-eye")
        j = run_openexr(c, true);
    else if (c.kind == "oiiotool")
        j = run_oiiotool(c);
    else
        throw Error("bench", "unknown configuration kind '" + c.kind + "'");
    j["config"] = c.to_json();
    j["peak_rss_bytes"] = peak_rss_bytes();
    return j;
}

namespace {

nlohmann::json run_child(const BenchPlan& plan, const BenchConfig& c, std::ostream& out) {
    const std::string cmd = "'" + plan.executable + "' bench --child '" + c.to_json().dump() + "'";
    out << "  running " << c.kind << " " << (c.kind == "engine" || c.kind == "frame"
                                                  ? std::string(to_string(c.engine)) + " "
                                                  : std::string())
        << "threads " << c.threads << " on " << c.dir << " ..." << std::flush;
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) throw Error("bench", "cannot run " + cmd);
    std::string text, last;
    char buf[4096];
    while (fgets(buf, sizeof buf, p)) text += buf;
    const int rc = pclose(p);
    std::istringstream lines(text);
    for (std::string l; std::getline(lines, l);)
        if (!l.empty() && l[0] == '{') last = l;
    if (rc != 0 || last.empty()) {
        out << " failed\n";
        return {{"config", c.to_json()}, {"error", "child failed (exit " + std::to_string(rc) + ")"}};
    }
    nlohmann::json j = nlohmann::json::parse(last);
    out << " " << std::fixed << std::setprecision(3) << j["seconds"].get<double>() << " s, peak "
        << (j["peak_rss_bytes"].get<double>() / (1 << 20)) << " MiB\n";
    return j;
}

std::string label(const BenchConfig& c) {
    const std::string variant = c.blend.empty() ? "" : "[" + c.blend + "]";
    if (c.kind == "engine" && c.engine == EngineKind::Quadtree && c.quadtree_depth == 1)
        return "engine:quadtree@depth1" + variant;
    if (c.kind == "engine" || c.kind == "frame")
        return c.kind + ":" + to_string(c.engine) + variant;
    return c.kind;
}

// The engine and frame configurations again for each blend variant.
void add_blend_variants(const BenchPlan& plan, std::vector<BenchConfig>& configs) {
    const size_t n = configs.size();
    for (const std::string& v : plan.blend_variants)
        for (size_t i = 0; i < n; ++i) {
            if (configs[i].kind != "engine" && configs[i].kind != "frame") continue;
            BenchConfig c = configs[i];
            c.blend = v;
            configs.push_back(c);
        }
}

// The configurations measured on `dir` at one thread count, in the order they run.
std::vector<BenchConfig> configs_at(const BenchPlan& plan, const std::string& dir, int threads) {
    std::vector<BenchConfig> configs;
    const bool last = threads == plan.threads.back();
    auto wanted = [&](EngineKind e) {
        return last || plan.slow_engines_every_thread_count ||
               (e != EngineKind::Reference && e != EngineKind::March);
    };
    for (EngineKind e : plan.engines) {
        if (!wanted(e)) continue;
        BenchConfig c;
        c.kind = "engine";
        c.engine = e;
        configs.push_back(c);
        if (e == EngineKind::Quadtree && plan.quadtree_depth1) {
            c.quadtree_depth = 1;
            configs.push_back(c);
        }
    }
    for (EngineKind e : plan.frame_engines) {
        if (!wanted(e)) continue;
        BenchConfig c;
        c.kind = "frame";
        c.engine = e;
        configs.push_back(c);
    }
    add_blend_variants(plan, configs);
    for (const char* kind : {"openexr", "openexr-eye"}) {
        BenchConfig c;
        c.kind = kind;
        configs.push_back(c);
    }
    if (plan.oiiotool) {
        BenchConfig c;
        c.kind = "oiiotool";
        configs.push_back(c);
    }
    const std::string name = fs::path(dir).filename().string();
    for (BenchConfig& c : configs) {
        c.dir = dir;
        c.threads = threads;
        if (c.quadtree_depth != 1) c.quadtree_depth = plan.quadtree_depth;
        c.scratch = (fs::path(plan.scratch) / name).string();
    }
    return configs;
}

// The children's results on one render folder.
struct FolderResults {
    std::map<std::string, std::map<int, nlohmann::json>> by_label;  // [label][threads]
    std::vector<std::string> order;                                 // labels, first run first

    const nlohmann::json* find(const std::string& l, int t) const {
        auto it = by_label.find(l);
        if (it == by_label.end()) return nullptr;
        auto jt = it->second.find(t);
        return jt == it->second.end() ? nullptr : &jt->second;
    }
    /// The measured seconds, 0 when the configuration did not run (or failed).
    double seconds(const std::string& l, int t) const {
        const nlohmann::json* j = find(l, t);
        return j && j->contains("seconds") ? (*j)["seconds"].get<double>() : 0.0;
    }
};

FolderResults run_folder(const BenchPlan& plan, const std::string& dir, nlohmann::json& runs,
                         std::ostream& out) {
    const std::string name = fs::path(dir).filename().string();
    FolderResults r;
    for (int threads : plan.threads)
        for (const BenchConfig& c : configs_at(plan, dir, threads)) {
            nlohmann::json j = run_child(plan, c, out);
            j["scene"] = name;
            runs.push_back(j);
            const std::string l = label(c);
            if (!r.by_label.count(l)) r.order.push_back(l);
            r.by_label[l][threads] = j;
        }
    return r;
}

// Seconds per thread count, peak memory and speed-up of every configuration.
void print_seconds_table(const BenchPlan& plan, const FolderResults& r, std::ostream& out) {
    const int tmax = plan.threads.back(), tmin = plan.threads.front();
    out << "\n" << std::left << std::setw(40) << "configuration";
    for (int t : plan.threads) out << std::right << std::setw(12) << ("s @" + std::to_string(t));
    out << std::setw(14) << "peak MiB" << std::setw(14) << "speed-up"
        << "\n";
    for (const std::string& l : r.order) {
        out << std::left << std::setw(40) << l;
        for (int t : plan.threads)
            out << std::right << std::setw(12) << std::setprecision(3) << r.seconds(l, t);
        const nlohmann::json* j = r.find(l, tmax);
        out << std::setw(14) << std::setprecision(1)
            << (j && j->contains("peak_rss_bytes")
                    ? (*j)["peak_rss_bytes"].get<double>() / (1 << 20)
                    : 0.0);
        const double a = r.seconds(l, tmin), b = r.seconds(l, tmax);
        out << std::setw(14) << std::setprecision(2) << (b > 0 ? a / b : 0.0) << "\n";
    }
}

// The ratios of design.md 8, printed and returned.
nlohmann::json print_ratios(const BenchPlan& plan, const FolderResults& r, std::ostream& out) {
    nlohmann::json ratios;
    auto ratio = [&](const std::string& what, const std::string& num, const std::string& den,
                     int t) {
        const double n = r.seconds(num, t), d = r.seconds(den, t);
        if (n > 0 && d > 0) {
            ratios[what + " @" + std::to_string(t)] = n / d;
            out << "  " << std::left << std::setw(72)
                << (what + " (threads " + std::to_string(t) + ")") << std::right
                << std::setprecision(2) << n / d << "\n";
        }
    };
    out << "\nratios (time / time; > 1 means the second is faster):\n";
    for (int t : plan.threads) {
        ratio("march / quadtree", "engine:march", "engine:quadtree", t);
        ratio("quadtree depth 1 / quadtree (the tree's own saving)", "engine:quadtree@depth1",
              "engine:quadtree", t);
        ratio("quadtree / splat", "engine:quadtree", "engine:splat", t);
        ratio("march / splat", "engine:march", "engine:splat", t);
        ratio("quadtree / auto", "engine:quadtree", "engine:auto", t);
        ratio("reference / splat", "engine:reference", "engine:splat", t);
        ratio("whole composite auto / CompositeDeepScanLine x4", "frame:auto", "openexr", t);
        ratio("whole composite auto / CompositeDeepScanLine per eye", "frame:auto", "openexr-eye",
              t);
        ratio("whole composite auto / oiiotool --flatten x4", "frame:auto", "oiiotool", t);
        ratio("whole composite quadtree / whole composite auto", "frame:quadtree", "frame:auto", t);
        ratio("whole composite auto / its engine-only composite", "frame:auto", "engine:auto", t);
        for (const std::string& v : plan.blend_variants) {
            ratio("engine auto [" + v + "] / engine auto [defaults]", "engine:auto[" + v + "]",
                  "engine:auto", t);
            ratio("whole composite auto [" + v + "] / auto [defaults]", "frame:auto[" + v + "]",
                  "frame:auto", t);
        }
    }
    const int tmax = plan.threads.back(), tmin = plan.threads.front();
    for (const std::string& l : r.order) {
        const double a = r.seconds(l, tmin), b = r.seconds(l, tmax);
        if (a > 0 && b > 0 && tmin != tmax)
            ratios[l + " threads " + std::to_string(tmin) + "/" + std::to_string(tmax)] = a / b;
    }
    return ratios;
}

// The paper's statistics (section 5) beside ours, from the quadtree and march engine runs at the
// last thread count; returns them (null when either did not run).
nlohmann::json print_paper_statistics(const BenchPlan& plan, const std::string& name,
                                      const FolderResults& r, std::ostream& out) {
    const int tmax = plan.threads.back();
    auto stats_of = [&](const std::string& l) -> nlohmann::json {
        const nlohmann::json* j = r.find(l, tmax);
        return j && j->contains("stats") ? (*j)["stats"] : nlohmann::json();
    };
    const nlohmann::json q = stats_of("engine:quadtree"), m = stats_of("engine:march");
    if (q.is_null() || m.is_null()) return nullptr;
    out << "\nstatistics (paper, section 5, beside " << name << "):\n";
    auto row = [&](const std::string& what, const std::string& paper, const std::string& ours) {
        out << "  " << std::left << std::setw(50) << what << std::setw(22) << paper << ours << "\n";
    };
    auto num = [&](double v) {
        std::ostringstream o;
        o << std::fixed << std::setprecision(3) << v;
        return o.str();
    };
    auto tests = [&](const nlohmann::json& e, const char* mean, const char* max) {
        return num(e.value(mean, 0.0)) + " (max " + std::to_string(e.value(max, 0)) + ")";
    };
    row("", "paper", "multirig");
    row("rays opaque before za", "30%",
        num(100 * q.value("fraction_opaque_before_blend", 0.0)) + "%");
    row("of the rest: blend contributed nothing", "about half",
        num(100 * q.value("fraction_blend_empty_of_rest", 0.0)) + "%");
    row("intersection tests per ray, quadtree (mean)", "3 (depth 7)",
        tests(q["engine"], "tests_per_ray_mean", "tests_per_ray_max"));
    row("intersection tests per ray, march (mean)", "-",
        tests(m["engine"], "tests_per_ray_mean", "tests_per_ray_max"));
    row("deep pixels crossed per ray (mean, max)", "up to 20",
        num(m["engine"].value("pixels_per_ray_mean", 0.0)) + ", max " +
            std::to_string(m["engine"].value("pixels_per_ray_max", 0)));
    const double sq = r.seconds("engine:quadtree", tmax), sm = r.seconds("engine:march", tmax);
    row("speed-up quadtree vs march", "2x", sq > 0 ? num(sm / sq) + "x" : "-");
    if (q.contains("quadtree")) {
        row("quadtree leaves (empty) / trees", "-",
            std::to_string(q["quadtree"].value("leaves", 0)) + " (" +
                std::to_string(q["quadtree"].value("empty_leaves", 0)) + ") / " +
                std::to_string(q["quadtree"].value("trees", 0)));
        row("quadtree depth histogram", "-", q["quadtree"]["depth_histogram"].dump());
    }
    return {{"quadtree", q}, {"march", m}};
}

// The cost per blend hit of every engine-kind configuration at the last thread count: CPU
// nanoseconds of the engine (finding hits) and of the compositing after it (weights, mixing,
// "over", output; it also holds the straight segments), per hit returned.
nlohmann::json print_hit_costs(const BenchPlan& plan, const FolderResults& r, std::ostream& out) {
    const int tmax = plan.threads.back();
    nlohmann::json costs;
    out << "\ncost per blend hit (CPU ns, threads " << tmax << "):\n  " << std::left
        << std::setw(36) << "configuration" << std::right << std::setw(14) << "hits"
        << std::setw(10) << "volume" << std::setw(12) << "engine" << std::setw(12) << "composite\n";
    for (const std::string& l : r.order) {
        const nlohmann::json* j = r.find(l, tmax);
        if (l.rfind("engine:", 0) != 0 || !j || !j->contains("stats")) continue;
        const nlohmann::json& st = (*j)["stats"];
        const double hits = st["engine"].value("hits", 0.0);
        if (!(hits > 0)) continue;
        const double volume = st["engine"].value("volume_hits", 0.0) / hits;
        const double engine_ns = 1e9 * st["seconds"].value("engine", 0.0) / hits;
        const double composite_ns = 1e9 * st["seconds"].value("composite", 0.0) / hits;
        costs[l] = {{"hits", hits},
                    {"volume_fraction", volume},
                    {"engine_ns_per_hit", engine_ns},
                    {"composite_ns_per_hit", composite_ns}};
        out << "  " << std::left << std::setw(36) << l << std::right << std::setw(14)
            << std::setprecision(0) << hits << std::setw(9) << std::setprecision(0) << 100 * volume
            << "%" << std::setw(12) << std::setprecision(1) << engine_ns << std::setw(12)
            << composite_ns << "\n";
    }
    return costs;
}

// Peak memory of the whole composite on a small and a tall render folder.
nlohmann::json measure_memory(const BenchPlan& plan, std::ostream& out) {
    out << "== peak memory, whole composite (auto), " << plan.memory_small << " vs "
        << plan.memory_tall << "\n";
    nlohmann::json mem;
    double peaks[2] = {0, 0};
    const std::string dirs[2] = {plan.memory_small, plan.memory_tall};
    for (int k = 0; k < 2; ++k) {
        BenchConfig c;
        c.kind = "frame";
        c.engine = EngineKind::Auto;
        c.dir = dirs[k];
        c.threads = plan.threads.back();
        c.scratch = (fs::path(plan.scratch) / ("memory" + std::to_string(k))).string();
        nlohmann::json j = run_child(plan, c, out);
        mem[k == 0 ? "small" : "tall"] = j;
        if (j.contains("peak_rss_bytes")) peaks[k] = j["peak_rss_bytes"].get<double>();
    }
    if (peaks[0] > 0) {
        mem["ratio_tall_over_small"] = peaks[1] / peaks[0];
        out << "  peak tall / peak small = " << std::setprecision(3) << peaks[1] / peaks[0]
            << " (target <= 1.2)\n";
    }
    return mem;
}

}  // namespace

nlohmann::json run_benchmark(const BenchPlan& plan, std::ostream& out) {
    nlohmann::json all;
    all["runs"] = nlohmann::json::array();
    for (const std::string& dir : plan.dirs) {
        const std::string name = fs::path(dir).filename().string();
        out << "== " << dir << "\n";
        const FolderResults r = run_folder(plan, dir, all["runs"], out);
        print_seconds_table(plan, r, out);
        all["ratios"][name] = print_ratios(plan, r, out);
        all["hit_costs"][name] = print_hit_costs(plan, r, out);
        nlohmann::json stats = print_paper_statistics(plan, name, r, out);
        if (!stats.is_null()) all["statistics"][name] = std::move(stats);
        out << "\n";
    }
    if (!plan.memory_small.empty() && !plan.memory_tall.empty())
        all["memory"] = measure_memory(plan, out);
    return all;
}

}  // namespace multirig
