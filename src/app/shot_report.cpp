#include "multirig/app/shot_report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "multirig/app/analysis_report.h"
#include "multirig/app/farm_job.h"
#include "multirig/app/qc_chart.h"
#include "multirig/app/svg_plot.h"
#include "multirig/base/error.h"
#include "multirig/base/utc_time.h"
#include "multirig/io/flat_exr_reader.h"
#include "multirig/io/output_file.h"
#include "multirig/io/png_reader.h"
#include "multirig/io/png_writer.h"
#include "multirig/pipeline/frame_outputs.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/stereo_preview.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string esc(const std::string& s) {
    std::string o;
    for (char c : s) {
        switch (c) {
            case '&':
                o += "&amp;";
                break;
            case '<':
                o += "&lt;";
                break;
            case '>':
                o += "&gt;";
                break;
            case '"':
                o += "&quot;";
                break;
            case '\'':
                o += "&#39;";
                break;
            default:
                o += c;
        }
    }
    return o;
}

std::string num(double v, const char* f = "%.2f") {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

std::string percent(double fraction) { return num(100 * fraction, "%.1f") + "&nbsp;%"; }

// ---- Thumbnails --------------------------------------------------------------------------

bool newer_than(const fs::path& thumb, const std::vector<fs::path>& sources) {
    std::error_code ec;
    if (!fs::exists(thumb, ec)) return false;
    for (const fs::path& p : sources)
        if (fs::last_write_time(thumb, ec) < fs::last_write_time(p, ec) || ec) return false;
    return true;
}

// Eye `image` box-filtered by `factor` in linear light: its R, G, B, A (missing G/B = R,
// missing A = 1), over the data window.
FlatImage reduce_linear(const FlatImage& image, int factor) {
    const int w = std::max(1, image.data_window.width() / factor);
    const int h = std::max(1, image.data_window.height() / factor);
    const Bounds box{0, 0, w, h};
    FlatImage out = make_flat_image(box, box,
                                    {{"R", SampleType::Float},
                                     {"G", SampleType::Float},
                                     {"B", SampleType::Float},
                                     {"A", SampleType::Float}});
    const int r = image.find("R"), g = image.find("G"), b = image.find("B"), a = image.find("A");
    const int from[4] = {r, g >= 0 ? g : r, b >= 0 ? b : r, a};
    const Bounds& d = image.data_window;
    for (int c = 0; c < 4; ++c)
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                double sum = 0;
                for (int dy = 0; dy < factor; ++dy)
                    for (int dx = 0; dx < factor; ++dx) {
                        const int sx = std::min(d.x1 - 1, d.x0 + x * factor + dx);
                        const int sy = std::min(d.y1 - 1, d.y0 + y * factor + dy);
                        sum += from[c] >= 0 ? image.at(from[c], sx, sy) : 1.0;
                    }
                out.at(c, x, y) = float(sum / (factor * factor));
            }
    return out;
}

// From the frame's flat EXRs: reduced in linear light, then shown through the shot's display
// transform, as its previews were. False when they cannot be read.
bool thumbs_from_linear(const std::array<std::string, 2>& flat, const DisplayTransform& display,
                        const fs::path& prefix, int width) {
    std::array<FlatImage, 2> eyes;
    try {
        for (size_t e = 0; e < 2; ++e) eyes[e] = read_flat_exr(flat[e]);
    } catch (const std::exception&) {
        return false;
    }
    if (eyes[0].data_window != eyes[1].data_window) return false;
    const int factor = std::max(1, (eyes[0].data_window.width() + width - 1) / width);
    write_stereo_previews(prefix.string(), reduce_linear(eyes[0], factor),
                          reduce_linear(eyes[1], factor), display);
    return true;
}

// From a preview PNG alone (no flat EXR, or another transform than the shot's): every
// factor-th pixel of its display-referred codes, which are not linear and are not averaged.
bool thumb_from_png(const fs::path& preview, const fs::path& thumb, int width) {
    Rgba8Image src;
    try {
        src = read_png(preview.string());
    } catch (const std::exception&) {
        return false;
    }
    const int factor = std::max(1, (src.width + width - 1) / width);
    const int w = std::max(1, src.width / factor), h = std::max(1, src.height / factor);
    PngWriter out(thumb.string(), w, h, false);
    std::vector<float> rgb(size_t(w) * 3);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            const uint8_t* p = src.pixel(x * factor, y * factor);
            for (int c = 0; c < 3; ++c) rgb[size_t(x) * 3 + size_t(c)] = p[c] / 255.0f;
        }
        out.write_display_row(rgb.data(), nullptr);
    }
    out.finish();
    return true;
}

struct Thumb {
    std::string src, href;  // relative to the report folder
};

// The frame's previews' thumbnails, made when its stamp lists the previews (thumbs/####.*.png,
// kept while newer than what they are made from): from the frame's linear flat EXRs when it
// wrote both eyes and its previews went through the shot's own display transform, else from the
// preview PNGs themselves.
std::map<std::string, Thumb> frame_thumbs(const Shot& shot, const FrameStatus& f,
                                          const fs::path& dir) {
    std::map<std::string, Thumb> thumbs;
    if (!f.stamp.is_object()) return thumbs;
    const OutputPlan plan = plan_outputs(shot, f.frame);
    if (plan.preview.empty()) return thumbs;
    std::set<std::string> written;
    for (const auto& out : f.stamp.value("outputs", json::array()))
        if (out.is_object()) written.insert(out.value("path", ""));
    const std::array<std::string, 2> kinds = {"anaglyph", "sbs"};
    const std::array<fs::path, 2> png = {StereoPreviewWriter::anaglyph_path(plan.preview),
                                         StereoPreviewWriter::sbs_path(plan.preview)};
    if (!written.count(png[0].string()) || !written.count(png[1].string())) return thumbs;
    const fs::path prefix = dir / "thumbs" / expand_frame("####", f.frame);
    const std::array<fs::path, 2> thumb = {StereoPreviewWriter::anaglyph_path(prefix.string()),
                                           StereoPreviewWriter::sbs_path(prefix.string())};
    constexpr int kEyeWidth = 240;
    const DisplayTransform display = DisplayTransform::open(shot.output.ocio);
    const bool linear = !plan.flat[0].empty() && !plan.flat[1].empty() &&
                        f.stamp.value("display", "") == display.description();
    const std::vector<fs::path> sources = linear ? std::vector<fs::path>{plan.flat[0], plan.flat[1]}
                                                 : std::vector<fs::path>{png[0], png[1]};
    if (!newer_than(thumb[0], sources) || !newer_than(thumb[1], sources)) {
        if (linear && !thumbs_from_linear(plan.flat, display, prefix, kEyeWidth)) return thumbs;
        for (size_t k = 0; k < 2 && !linear; ++k)
            if (!thumb_from_png(png[k], thumb[k], kEyeWidth * int(k + 1))) return thumbs;
    }
    for (size_t k = 0; k < 2; ++k) {
        std::error_code ec;
        const fs::path href = fs::relative(fs::absolute(png[k]), fs::absolute(dir), ec);
        thumbs[kinds[k]] = {fs::relative(thumb[k], dir).string(),
                            ec ? png[k].string() : href.string()};
    }
    return thumbs;
}

// The stereo QC a frame's stamp holds (docs/qc.md), or none (not written, written before the QC,
// damaged).
std::optional<FrameQc> stamp_qc(const FrameStatus& f) {
    if (!f.stamp.is_object() || !f.stamp.contains("qc")) return std::nullopt;
    try {
        return frame_qc_from_json(f.stamp["qc"], "qc");
    } catch (const Error&) {
        return std::nullopt;
    }
}

// ---- Sections ----------------------------------------------------------------------------

const char* kStyle = R"(
body{font:14px/1.45 system-ui,-apple-system,"Segoe UI",sans-serif;margin:0;background:#eceef1;color:#1d2330}
header{background:#1d2330;color:#f4f5f7;padding:18px 28px}
header h1{margin:0 0 4px;font-size:22px}header .sub{color:#aab2c0;font-size:13px}
main{padding:18px 28px;max-width:1500px}
section{background:#fff;border-radius:6px;padding:14px 18px;margin:0 0 18px;box-shadow:0 1px 2px #0002}
h2{font-size:16px;margin:0 0 10px}
table{border-collapse:collapse}th,td{padding:5px 9px;border-bottom:1px solid #e2e5ea;text-align:left;vertical-align:top}
th{background:#f5f6f8;font-weight:600;font-size:12px}th .paper{display:block;font-weight:400;color:#6b7380}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
.cards{display:flex;gap:12px;flex-wrap:wrap}.card{background:#f5f6f8;border-radius:6px;padding:8px 14px;min-width:110px}
.card b{display:block;font-size:22px}.card span{color:#6b7380;font-size:12px}
.badge{display:inline-block;padding:1px 8px;border-radius:10px;font-size:12px;font-weight:600;color:#fff}
.done{background:#2e7d32}.running{background:#1565c0}.queued{background:#6d6f73}.failed{background:#c62828}
.stale{background:#ef6c00}.missing{background:#9e9e9e}
.small{color:#6b7380;font-size:12px}.warn{color:#b45309}.bad{color:#c62828;font-weight:600}.ok{color:#2e7d32}
img.thumb{display:block;width:200px;height:auto;border:1px solid #ccd}img.thumb.sbs{width:320px}
.noimg{width:200px;color:#6b7380;font-size:12px}
#frame-table th{font-size:11px;max-width:110px}#frame-table td.num{font-size:13px}
)";

std::string summary_section(const Shot& shot, const ShotStatus& st) {
    std::ostringstream s;
    double total = 0, longest = 0;
    int longest_frame = 0, done = 0;
    std::set<std::string> hosts, versions;
    size_t warnings = 0;
    for (const auto& f : st.frames) {
        if (!f.stamp.is_object()) continue;
        const double secs = f.stamp.value("seconds", 0.0);
        if (f.state == FrameState::Done) ++done, total += secs;
        if (secs > longest) longest = secs, longest_frame = f.frame;
        hosts.insert(f.stamp.value("host", ""));
        versions.insert(f.stamp.value("key", json::object()).value("version", ""));
        warnings += f.stamp.value("warnings", json::array()).size();
    }
    s << "<section id='summary'><h2>Summary</h2><div class='cards'>";
    auto card = [&](const std::string& big, const std::string& label, const std::string& cls = "") {
        s << "<div class='card'><b class='" << cls << "'>" << big << "</b><span>" << label
          << "</span></div>";
    };
    card(std::to_string(done) + " / " + std::to_string(st.frames.size()), "frames done",
         done == int(st.frames.size()) ? "ok" : "bad");
    for (FrameState x : {FrameState::Failed, FrameState::Missing, FrameState::Stale,
                         FrameState::Running, FrameState::Queued})
        if (size_t n = st.frames_in({x}).size())
            card(std::to_string(n), std::string("frames ") + to_string(x), "bad");
    card(num(total, "%.1f") + "&nbsp;s", "compute time (frames done)");
    if (done) card(num(total / done) + "&nbsp;s", "mean per frame");
    if (longest > 0)
        card(num(longest) + "&nbsp;s", "longest (frame " + std::to_string(longest_frame) + ")");
    card(std::to_string(warnings), "warnings", warnings ? "warn" : "ok");
    s << "</div><p class='small'>Hosts: ";
    for (const auto& h : hosts) s << esc(h) << " ";
    s << "&middot; written by multirig ";
    for (const auto& v : versions) s << esc(v) << " ";
    s << "&middot; engine " << esc(to_string(shot.engine));
    // Where task states came from matters only while some frame is not done.
    if (done != int(st.frames.size()) && !st.scheduler.empty())
        s << " &middot; task states from " << esc(st.scheduler)
          << (st.scheduler_note.empty() ? "" : " (" + esc(st.scheduler_note) + ")");
    s << "</p></section>\n";
    return s.str();
}

// The depth chart over the frames and the frames outside the limits (docs/qc.md).
// A value of a frame's stamp ("rigs" of frame_rigs.h), NaN when absent.
double stamp_value(const FrameStatus& f, const std::string& pointer) {
    if (!f.stamp.is_object()) return std::nan("");
    const json v = f.stamp.value(json::json_pointer("/rigs" + pointer), json());
    return v.is_number() ? v.get<double>() : std::nan("");
}

// A keyed shot's blend intervals and rigs over the frames, from the frames' stamps (their values
// as composited), beside the QC chart: where the depth budget breaks, and what the keys did there.
std::string keyed_chart(const Shot& shot, const ShotStatus& st) {
    std::vector<double> xs;
    std::vector<std::vector<double>> series(2 * shot.blends.size() + shot.rigs.size());
    for (const FrameStatus& f : st.frames) {
        if (std::isnan(stamp_value(f, "/blends/0/start"))) continue;
        xs.push_back(f.frame);
        for (size_t m = 0; m < shot.blends.size(); ++m) {
            series[2 * m].push_back(stamp_value(f, "/blends/" + std::to_string(m) + "/start"));
            series[2 * m + 1].push_back(stamp_value(f, "/blends/" + std::to_string(m) + "/end"));
        }
        for (size_t k = 0; k < shot.rigs.size(); ++k)
            series[2 * shot.blends.size() + k].push_back(
                stamp_value(f, "/rigs/" + std::to_string(k) + "/interaxial"));
    }
    if (xs.empty()) return "<p class='small'>No frame stamp holds its values yet.</p>";
    const size_t nb = 2 * shot.blends.size();
    const double x0 = xs.front(), x1 = std::max(xs.back(), x0 + 1);
    const std::span<const std::vector<double>> all(series);
    const auto [z0, z1] = padded_range(all.first(nb), 0.1);
    const auto [b0, b1] = padded_range(all.subspan(nb), 0.1);
    std::ostringstream s;
    s << "<svg class='keyed-blend' xmlns='http://www.w3.org/2000/svg' width='760' height='560' "
         "font-family='sans-serif'>\n";
    const Plot z{70, 30, 620, 200, x0, x1, z0, z1}, b{70, 310, 620, 180, x0, x1, b0, b1};
    plot_frame(s, z, "blend intervals over the frames (keyed)", "frame", "z");
    for (size_t m = 0; m < shot.blends.size(); ++m) {
        polyline(s, z, xs, series[2 * m], "#2a6", 2, "blend-start");
        polyline(s, z, xs, series[2 * m + 1], "#26a", 2, "blend-end");
    }
    plot_frame(s, b, "rigs' interaxial over the frames", "frame", "b");
    const char* colours[] = {"#a62", "#62a", "#2a6", "#26a"};
    for (size_t k = 0; k < shot.rigs.size(); ++k)
        polyline(s, b, xs, series[nb + k], colours[k % 4], 2, "rig-interaxial");
    s << "</svg>\n";
    return s.str();
}

std::string qc_section(const Shot& shot, const ShotStatus& st) {
    std::vector<std::pair<int, FrameQc>> frames;
    std::vector<int> outside, violations;
    for (const auto& f : st.frames)
        if (std::optional<FrameQc> q = stamp_qc(f)) {
            if (!q->within_limits()) outside.push_back(f.frame);
            if (!q->window_ok) violations.push_back(f.frame);
            frames.emplace_back(f.frame, std::move(*q));
        }
    const auto links = [](const std::vector<int>& list) {
        std::string s;
        for (int f : list)
            s += "<a href='#frame-" + std::to_string(f) + "'>" + std::to_string(f) + "</a> ";
        return s.empty() ? std::string("none") : s;
    };
    std::ostringstream s;
    s << "<section id='qc'><h2>Stereo QC</h2><p>Limits " << esc(shot.qc.to_string()) << " &middot; "
      << frames.size() << " frames measured &middot; <span class='"
      << (outside.empty() ? "ok'>every frame within the limits" : "bad'>outside the limits: ")
      << "</span>" << (outside.empty() ? "" : links(outside))
      << " &middot; window violations: " << links(violations) << "</p>"
      << qc_depth_chart_svg(frames, shot.qc)
      << (shot.keys.empty() ? std::string() : keyed_chart(shot, st))
      << "<p class='small'>Parallax p = x<sub>R</sub> &minus; x<sub>L</sub> of what each pixel "
         "shows "
         "(its first sample reaching alpha 0.5), in % of the width: negative in front of the "
         "screen. The green band is the limits, the pale one the excursions allowed briefly; "
         "docs/qc.md says how to read it.</p></section>\n";
    return s.str();
}

// A frame's QC cell: its histogram and figures.
std::string qc_cell(const FrameStatus& f) {
    const std::optional<FrameQc> q = stamp_qc(f);
    if (!q) return "<td class='small'>no QC in its stamp</td>";
    std::ostringstream s;
    s << "<td class='qc'>" << qc_histogram_svg(*q) << "<div class='small'>" << num(q->pct.min)
      << " .. " << num(q->pct.max) << "&nbsp;% (0.1 / 99.9: " << num(q->pct.p001) << " / "
      << num(q->pct.p999) << ")<br>" << num(q->px.min) << " .. " << num(q->px.max)
      << "&nbsp;px, outside " << percent(q->outside_share());
    for (const WindowViolation& v : q->window_violations)
        s << "<br><span class='" << (v.severity == "low" ? "warn" : "bad qc-violation") << "'>"
          << esc(v.edge) << " edge " << num(v.worst_px) << "&nbsp;px"
          << (v.window_px > 0 ? ", window " + std::to_string(v.window_px) + "&nbsp;px" : "")
          << "</span>";
    s << "</div><span class='" << (q->within_limits() ? "ok'>within" : "bad'>outside")
      << "</span></td>";
    return s.str();
}

// Each frame's camera and rigs as it was composited (its stamp's "rigs", frame_rigs.h): renders
// from a depth script change them over the shot.
std::string frame_rigs_table(const ShotStatus& status) {
    std::ostringstream s;
    bool any = false;
    for (const FrameStatus& f : status.frames) {
        if (!f.stamp.is_object() || !f.stamp.contains("rigs") || !f.stamp["rigs"].is_object())
            continue;
        const json& r = f.stamp["rigs"];
        if (!any)
            s << "<table id='frame-rig-table'><tr><th>frame</th><th>focal (px)</th>"
                 "<th>rigs: interaxial / HIT (px), from</th></tr>";
        any = true;
        s << "<tr><td class='num'>" << f.frame << "</td><td class='num'>"
          << num(r.value(json::json_pointer("/camera/focal_px"), 0.0), "%.1f") << "</td><td class='small'>";
        for (const json& rig : r.value("rigs", json::array()))
            if (rig.is_object())
                s << esc(rig.value("name", "?")) << ": " << num(rig.value("interaxial", 0.0), "%.4g")
                  << " / " << num(rig.value("hit_px", 0.0), "%.3f") << " ("
                  << esc(rig.value("source", "")) << ")<br>";
        s << "</td></tr>";
    }
    if (any) s << "</table>";
    return s.str();
}

std::string rigs_section(const Shot& shot, const ShotStatus& status) {
    const Camera& cam = *shot.camera;
    const fs::path base = fs::path(shot.file).parent_path();
    std::ostringstream s;
    s << "<section id='rigs'><h2>Camera and rigs</h2><p>" << cam.width << "&times;" << cam.height
      << " pixels, focal length " << num(cam.focal_px, "%.1f") << " px, principal point ("
      << num(cam.cx, "%.1f") << ", " << num(cam.cy, "%.1f") << "), depth "
      << (shot.depth == DepthKind::Planar ? "planar" : "radial (converted on read)") << ".</p>"
      << "<table id='rig-table'><tr><th>rig (near to far)</th><th>interaxial</th>"
         "<th>convergence z</th><th>HIT (px)</th><th>clipping planes [near, far)<span "
         "class='paper'>what its renders should hold (design.md 2)</span></th>"
         "<th>left renders</th><th>right renders</th></tr>";
    const std::vector<ClipPlanes> planes = clip_planes_of_blends(shot.blends);
    const auto plane = [](double z) { return std::isfinite(z) ? num(z, "%.4g") : "&infin;"; };
    for (size_t k = 0; k < shot.rigs.size(); ++k) {
        const ShotRig& r = shot.rigs[k];
        const double zc = r.rig.convergence(cam);
        s << "<tr><td><b>" << esc(r.rig.name) << "</b></td><td class='num'>"
          << num(r.rig.interaxial, "%.4g") << "</td><td class='num'>"
          << (std::isfinite(zc) ? num(zc, "%.4g") : "&infin;") << "</td><td class='num'>"
          << num(r.rig.hit_px, "%.3f") << "</td><td class='num'>[" << plane(planes.at(k).near)
          << ", " << plane(planes.at(k).far) << ")</td>";
        for (const auto& eye : r.eyes) {
            s << "<td class='small'>";
            for (const auto& p : eye.passes)
                s << esc(fs::path(p).lexically_relative(base).string())
                  << (eye.view.empty() ? "" : " (view " + esc(eye.view) + ")") << "<br>";
            s << "</td>";
        }
        s << "</tr>";
    }
    s << "</table>" << frame_rigs_table(status) << "</section>\n";
    return s.str();
}

std::string blends_section(const Shot& shot, const json& analysis) {
    std::ostringstream s;
    s << "<section id='blends'><h2>Blend intervals and parallax</h2>"
         "<table id='blend-table'><tr><th>blend</th><th>interval [z<sub>a</sub>, "
         "z<sub>b</sub>)</th>"
         "<th>shape</th><th>ratio / tension</th><th>weights / alpha</th>"
         "<th>disparity-consistent<span class='paper'>p<sub>near</sub>(z<sub>a</sub>) &lt; "
         "p<sub>far</sub>(z<sub>b</sub>)</span></th>"
         "<th>parallax monotone</th><th>C1 at the ends</th></tr>";
    const json& blends = analysis.at("blends");
    for (size_t m = 0; m < shot.blends.size() && m < blends.size(); ++m) {
        const BlendSettings& b = shot.blends[m];
        const json& a = blends[m];
        const bool c1 =
            a.value("slope_jump_start", 1.0) < 1e-6 && a.value("slope_jump_end", 1.0) < 1e-6;
        s << "<tr><td>" << esc(a.value("near", "")) << " &rarr; " << esc(a.value("far", ""))
          << "</td><td class='num'>[" << num(b.start, "%.4g") << ", " << num(b.end, "%.4g")
          << ")</td><td>" << to_string(b.shape) << "</td><td class='num'>" << num(b.ratio, "%.3g")
          << " / " << num(b.tension, "%.3g") << "</td><td>" << to_string(b.weights) << " / "
          << to_string(b.alpha) << "</td><td class='"
          << (a.value("consistent", false) ? "ok" : "bad") << "'>"
          << (a.value("consistent", false) ? "yes" : "NO") << " ("
          << num(a.value("p_near_start", 0.0), "%.2f") << " &lt; "
          << num(a.value("p_far_end", 0.0), "%.2f") << " px)</td><td class='"
          << (a.value("monotone", false) ? "ok'>yes" : "bad'>NO: depth reversal") << "</td><td>"
          << (b.shape == RayShape::Hard ? "hard cut"
              : c1                      ? "yes"
                                        : "no")
          << "</td></tr>";
    }
    s << "</table><p><img id='parallax-plot' src='parallax.svg' alt='parallax of the "
         "composite'></p>"
         "<p class='small'>Parallax p = x<sub>R</sub> &minus; x<sub>L</sub> in pixels: negative in "
         "front of the convergence plane. The composite's p<sub>c</sub> (red) must rise with depth "
         "from the near rig's curve to the far rig's.</p></section>\n";
    return s.str();
}

// Wall time per frame as bars (done green, others a grey tick on the axis).
std::string timing_svg(const ShotStatus& st) {
    const int W = 900, H = 240, L = 56, R = 16, T = 26, B = 40;
    const double pw = W - L - R, ph = H - T - B;
    double max_s = 0;
    for (const auto& f : st.frames)
        if (f.stamp.is_object()) max_s = std::max(max_s, f.stamp.value("seconds", 0.0));
    // Axis top: 1, 2 or 5 times a power of ten.
    double top = 1;
    if (max_s > 0) {
        const double p = std::pow(10.0, std::floor(std::log10(max_s)));
        top = max_s <= p ? p : max_s <= 2 * p ? 2 * p : max_s <= 5 * p ? 5 * p : 10 * p;
    }
    const size_t n = std::max<size_t>(1, st.frames.size());
    const double bw = pw / double(n);
    std::ostringstream s;
    s << "<svg id='timing-plot' xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='"
      << H
      << "' font-family='sans-serif' font-size='11'><rect width='100%' height='100%' fill='white'/>"
      << "<text x='" << L << "' y='16' font-size='13'>time per frame (wall seconds)</text>";
    // Ticks at round values: 5 steps of a top of 1 or 5 (x 10^n), 4 of a top of 2.
    const int steps =
        std::abs(top / std::pow(10.0, std::floor(std::log10(top))) - 2) < 1e-9 ? 4 : 5;
    for (int k = 0; k <= steps; ++k) {
        const double v = top * k / steps, y = T + ph - ph * k / steps;
        s << "<line x1='" << L << "' x2='" << L + pw << "' y1='" << y << "' y2='" << y
          << "' stroke='#e3e6eb'/><text x='" << L - 6 << "' y='" << y + 4 << "' text-anchor='end'>"
          << num(v, "%.3g") << "</text>";
    }
    const size_t label_every = (n + 14) / 15;
    for (size_t i = 0; i < st.frames.size(); ++i) {
        const FrameStatus& f = st.frames[i];
        const double x = L + bw * double(i);
        const double secs = f.stamp.is_object() ? f.stamp.value("seconds", 0.0) : 0.0;
        if (f.state == FrameState::Done) {
            const double h = std::max(1.0, ph * secs / top);
            s << "<rect x='" << num(x + bw * 0.1) << "' y='" << num(T + ph - h) << "' width='"
              << num(std::max(1.0, bw * 0.8)) << "' height='" << num(h)
              << "' fill='#2e7d32'><title>frame " << f.frame << ": " << num(secs)
              << " s</title></rect>";
        } else {
            s << "<rect x='" << num(x + bw * 0.1) << "' y='" << T + ph - 4 << "' width='"
              << num(std::max(1.0, bw * 0.8)) << "' height='4' fill='#c62828'><title>frame "
              << f.frame << ": " << to_string(f.state) << "</title></rect>";
        }
        if (i % label_every == 0)
            s << "<text x='" << num(x + bw / 2) << "' y='" << T + ph + 14
              << "' text-anchor='middle'>" << f.frame << "</text>";
    }
    s << "<line x1='" << L << "' x2='" << L + pw << "' y1='" << T + ph << "' y2='" << T + ph
      << "' stroke='#888'/><text x='" << L + pw / 2 << "' y='" << H - 6
      << "' text-anchor='middle'>frame (red: not done)</text></svg>";
    return s.str();
}

std::string image_cell(const std::map<std::string, Thumb>& thumbs, const std::string& kind,
                       int frame) {
    const auto it = thumbs.find(kind);
    if (it == thumbs.end()) return "<td><div class='noimg'>no preview</div></td>";
    return "<td><a href='" + esc(it->second.href) + "'><img class='thumb " + kind + "' src='" +
           esc(it->second.src) + "' alt='" + kind + " of frame " + std::to_string(frame) +
           "'></a></td>";
}

std::string frame_row(const Shot& shot, const FrameStatus& f, const fs::path& dir) {
    std::ostringstream s;
    const auto thumbs = frame_thumbs(shot, f, dir);
    s << "<tr class='frame' id='frame-" << f.frame << "'><td class='num'><b>" << f.frame
      << "</b></td><td><span class='badge " << to_string(f.state) << "'>" << to_string(f.state)
      << "</span><div class='small'>" << esc(f.detail) << "</div>";
    // The display transform the previews were made through (io/display_transform.h).
    const bool named =
        f.stamp.is_object() && f.stamp.contains("display") && f.stamp["display"].is_string();
    const std::string display = named ? f.stamp["display"].get<std::string>() : "";
    if (!display.empty()) s << "<div class='small display'>previews: " << esc(display) << "</div>";
    s << "</td>" << image_cell(thumbs, "anaglyph", f.frame) << image_cell(thumbs, "sbs", f.frame);
    const bool have = f.stamp.is_object() && f.stamp.contains("stats");
    if (!have) {
        s << "<td colspan='7' class='small'>no statistics (frame not written)</td><td></td></tr>\n";
        return s.str();
    }
    const json& st = f.stamp["stats"];
    const json& en = st.value("engine", json::object());
    s << "<td class='num'>" << num(f.stamp.value("seconds", 0.0)) << "&nbsp;s<div class='small'>"
      << f.stamp.value("threads", 0) << (f.stamp.value("threads", 0) == 1 ? " thread" : " threads")
      << "</div></td>"
      << "<td class='num'>" << percent(st.value("fraction_opaque_before_blend", 0.0)) << "</td>"
      << "<td class='num'>" << percent(st.value("fraction_blend_empty_of_rest", 0.0)) << "</td>"
      << "<td class='num'>" << num(en.value("tests_per_ray_mean", 0.0)) << " / "
      << en.value("tests_per_ray_max", 0) << "</td>"
      << "<td class='num'>" << num(en.value("pixels_per_ray_mean", 0.0)) << " / "
      << en.value("pixels_per_ray_max", 0) << "</td>"
      << "<td class='num'>" << en.value("hits", 0) << "</td>" << qc_cell(f) << "<td class='warn'>";
    for (const auto& w : f.stamp.value("warnings", json::array()))
        s << esc(w.get<std::string>()) << "<br>";
    if (f.stamp.contains("read_fixes")) s << esc(f.stamp.value("read_fixes", "")) << "<br>";
    s << "</td></tr>\n";
    return s.str();
}

std::string frames_section(const Shot& shot, const ShotStatus& st, const fs::path& dir) {
    std::ostringstream s;
    s << "<section id='frames'><h2>Frames</h2><table id='frame-table'><thead><tr><th>frame</th>"
         "<th>status</th><th>anaglyph (red/cyan)</th><th>side by side (left | right)</th>"
         "<th>time</th><th>rays opaque before the blend<span class='paper'>paper: "
         "30&nbsp;%</span></th>"
         "<th>blend gave nothing (of the rest)<span class='paper'>paper: about half</span></th>"
         "<th>intersection tests per ray (mean / max)<span class='paper'>paper: 3 at depth "
         "7</span></th>"
         "<th>deep pixels crossed per ray (mean / max)<span class='paper'>paper: up to "
         "20</span></th>"
         "<th>hits</th><th>stereo QC (% of the width)</th><th>warnings</th></tr></thead><tbody>\n";
    for (const auto& f : st.frames) s << frame_row(shot, f, dir);
    s << "</tbody></table></section>\n";
    return s.str();
}

// The report's own files are none of the shot's: a report folder that also holds the shot file,
// a render or an output (the previews the report reads) must not have one replaced by
// index.html, parallax.svg or a thumbnail. Checked before anything is written.
void check_report_files(const Shot& shot, const ShotStatus& status, const fs::path& dir) {
    std::vector<NamedFile> report;
    for (const char* name : {"index.html", "parallax.svg"})
        report.push_back({(dir / name).string(), (dir / name).string(), ""});
    for (const auto& f : status.frames)
        for (const char* kind : {".anaglyph.png", ".sbs.png"}) {
            const std::string thumb =
                (dir / "thumbs" / (expand_frame("####", f.frame) + kind)).string();
            report.push_back({thumb, thumb, ""});
        }
    for (const auto& f : status.frames) {
        ShotFiles files = shot_files(shot, f.frame);
        files.inputs.insert(files.inputs.end(), files.outputs.begin(), files.outputs.end());
        check_distinct_files(report, files.inputs);
    }
}

}  // namespace

fs::path write_shot_report(const Shot& shot, const ShotStatus& status, const fs::path& dir) {
    check_report_files(shot, status, dir);
    make_output_folder(dir / "thumbs");
    std::vector<Rig> rigs;
    for (const auto& r : shot.rigs) rigs.push_back(r.rig);
    const ShotAnalysis analysis = analyze_shot(*shot.camera, rigs, shot.blends);
    write_text_file(dir / "parallax.svg", analysis_svg(analysis));

    std::vector<int> frames;
    for (const auto& f : status.frames) frames.push_back(f.frame);
    const std::string name = fs::path(shot.file).stem().string();
    std::ostringstream h;
    h << "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'><title>" << esc(name)
      << ": multirig shot report</title><style>" << kStyle << "</style></head><body>\n"
      << "<header><h1>" << esc(name) << "</h1><div class='sub'>" << esc(shot.file) << " &middot; "
      << status.frames.size() << " frames (" << esc(frame_list_text(frames)) << ") &middot; "
      << shot.rigs.size() << " rigs &middot; report written " << esc(utc_time_text())
      << " by multirig " << MULTIRIG_VERSION << "</div></header><main>\n"
      << summary_section(shot, status) << qc_section(shot, status) << rigs_section(shot, status)
      << blends_section(shot, analysis_json(analysis)) << "<section id='timing'><h2>Timing</h2>"
      << timing_svg(status) << "</section>\n"
      << frames_section(shot, status, dir) << "</main></body></html>\n";
    write_text_file(dir / "index.html", h.str());
    return dir / "index.html";
}

}  // namespace multirig
