// `multirig report` checked in a real browser: headless Chromium loads index.html from disk (no
// server, no network); every image must have loaded (naturalWidth > 0), the frame table must
// have one row per frame, and the screenshot must not be blank. The screenshot is kept under
// the build folder (artifacts/report-screenshot.png) for people to look at.
//
// Skipped when Debian's chromium is missing; with MULTIRIG_REQUIRE_FARM=1 (.ci/run) that fails.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>

#include "multirig/io/png_reader.h"
#include "multirig/pipeline/frame_stamp.h"
#include "support/frame_sequence.h"
#include "support/test_support.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;
using test::run_cli;
using test::run_shell;

namespace {

const char* kChromium = "/usr/bin/chromium";

// Debian's chromium, headless, with a new empty profile and nothing that talks to the network.
std::string chromium(const fs::path& profile) {
    return std::string(kChromium) +
           " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
           " --disable-background-networking --disable-component-update --disable-sync"
           " --user-data-dir=" +
           profile.string();
}

// What the page says about itself once loaded, set into the DOM by a script appended to a copy.
const char* kCheckScript = R"(<script>
window.addEventListener('load', () => {
  const imgs = Array.from(document.images);
  const r = {images: imgs.length,
             loaded: imgs.filter(i => i.complete && i.naturalWidth > 0).length,
             broken: imgs.filter(i => !(i.naturalWidth > 0)).map(i => i.getAttribute('src')),
             rows: document.querySelectorAll('#frame-table tbody tr').length,
             missing_rows: document.querySelectorAll('#frame-table tbody tr .badge.missing').length,
             rig_rows: document.querySelectorAll('#rig-table tr').length - 1,
             timing_bars: document.querySelectorAll('#timing-plot rect[fill]').length,
             depth_points: document.querySelectorAll('#depth-chart g.qc-frame').length,
             depth_point_frames: Array.from(document.querySelectorAll('#depth-chart g.qc-frame'))
                                      .map(g => Number(g.dataset.frame)),
             depth_limits: document.querySelectorAll('#depth-chart rect.qc-limits').length,
             depth_width: document.getElementById('depth-chart').getBoundingClientRect().width,
             violation_rings: document.querySelectorAll('#depth-chart circle.qc-violation').length,
             histograms: document.querySelectorAll('#frame-table svg.qc-histogram').length};
  const pre = document.createElement('pre');
  pre.id = 'check';
  pre.textContent = JSON.stringify(r);
  document.body.appendChild(pre);
});
</script>)";

}  // namespace

TEST(ShotReport, LoadsInHeadlessChromiumWithEveryImageAndARowPerFrame) {
    if (!fs::exists(kChromium)) {
        const char* require = std::getenv("MULTIRIG_REQUIRE_FARM");
        if (require && std::string(require) == "1") FAIL() << kChromium << " missing";
        GTEST_SKIP() << kChromium << " missing (scripts/install-deps.sh installs chromium)";
    }
    test::TempDir tmp;
    const auto seq = test::make_frame_sequence(tmp.path(), 1, 3);
    auto r = run_cli("composite " + seq.shot.string() + " --frames 1-2 --threads 1", 120);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const fs::path dir = tmp / "report";
    r = run_cli("report " + seq.shot.string() + " --frames 1-3 -o " + dir.string(), 120);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.out, (dir / "index.html").string() + "\n");
    const std::string html = test::file_bytes(dir / "index.html");
    // Static: nothing loaded from a network address.
    EXPECT_FALSE(std::regex_search(html, std::regex(R"((src|href)=['"]?(https?:)?//)"))) << html;

    std::string page = html;
    page.insert(page.rfind("</body>"), kCheckScript);
    std::ofstream(dir / "check.html") << page;
    r = run_shell(chromium(tmp / "profile1") + " --virtual-time-budget=2000 --dump-dom file://" +
                      (dir / "check.html").string(),
                  120);
    std::smatch m;
    ASSERT_TRUE(std::regex_search(r.out, m, std::regex("<pre id=\"check\">([^<]*)</pre>")))
        << r.out.substr(0, 2000) << r.err;
    const json check = json::parse(m.str(1));
    // Two thumbnails per written frame (anaglyph, side by side) and the parallax plot.
    EXPECT_EQ(check["images"], 2 * 2 + 1) << check.dump();
    EXPECT_EQ(check["loaded"], check["images"]) << check.dump();
    EXPECT_EQ(check["rows"], 3) << check.dump();
    EXPECT_EQ(check["missing_rows"], 1) << check.dump();
    EXPECT_EQ(check["rig_rows"], 2) << check.dump();
    EXPECT_GE(check["timing_bars"], 3) << check.dump();
    // The depth chart: one point per frame composited (frame 3 has none), the limits' band, a
    // ring on each frame whose stamp has a side-edge violation; a histogram per frame row.
    EXPECT_EQ(check["depth_points"], 2) << check.dump();
    EXPECT_EQ(check["depth_point_frames"], json::array({1, 2})) << check.dump();
    EXPECT_EQ(check["depth_limits"], 1) << check.dump();
    EXPECT_EQ(check["depth_width"], 900) << check.dump();
    EXPECT_EQ(check["histograms"], 2) << check.dump();
    int violated = 0;
    for (int frame : {1, 2}) {
        const json stamp =
            json::parse(test::file_bytes(frame_stamp_path(seq.shot.string(), frame)));
        violated += stamp["qc"]["window_ok"].get<bool>() ? 0 : 1;
    }
    EXPECT_EQ(check["violation_rings"], violated) << check.dump();

    const fs::path artifacts = fs::path(MULTIRIG_CLI).parent_path() / "artifacts";
    fs::create_directories(artifacts);
    const fs::path shot = artifacts / "report-screenshot.png";
    fs::remove(shot);
    r = run_shell(chromium(tmp / "profile2") + " --window-size=1400,2000 --screenshot=" +
                      shot.string() + " file://" + (dir / "index.html").string(),
                  120);
    ASSERT_TRUE(fs::exists(shot)) << r.err;
    // Not blank: the page's luminance varies, and it has many colours (previews, plots).
    const Rgba8Image img = read_png(shot.string());
    ASSERT_EQ(img.width, 1400);
    double sum = 0, sum2 = 0;
    std::set<uint32_t> colours;
    for (int y = 0; y < img.height; y += 2)
        for (int x = 0; x < img.width; x += 2) {
            const uint8_t* p = img.pixel(x, y);
            const double l = 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
            sum += l;
            sum2 += l * l;
            colours.insert(uint32_t(p[0]) << 16 | uint32_t(p[1]) << 8 | p[2]);
        }
    const double n = double((img.width / 2) * (img.height / 2));
    const double stddev = std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n)));
    EXPECT_GT(stddev, 10.0) << "screenshot looks blank";
    EXPECT_GT(colours.size(), 200u);
}

// The report's files (index.html, parallax.svg, the thumbnails) are checked against the shot's
// before anything is written: a shot file named index.html, with the report written beside it,
// is refused and kept, as analyze --svg refuses to replace an input.
TEST(ShotReport, NeverReplacesTheShotsOwnFiles) {
    test::TempDir tmp;
    const auto seq = test::make_frame_sequence(tmp.path(), 1, 2);
    const fs::path shot = seq.dir / "index.html";
    fs::copy_file(seq.shot, shot);
    const std::string before = test::file_bytes(shot);
    auto r = run_cli("report " + shot.string() + " --frames 1-2 -o " + seq.dir.string(), 120);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("index.html"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("never replaces an input"), std::string::npos) << r.err;
    EXPECT_EQ(test::file_bytes(shot), before);
    EXPECT_FALSE(fs::exists(seq.dir / "parallax.svg"));
    EXPECT_FALSE(fs::exists(seq.dir / "thumbs"));
}

}  // namespace multirig
