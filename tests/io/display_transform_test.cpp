// The previews' display transform (io/display_transform.h) against independent oracles:
// OpenImageIO's `oiiotool --ociodisplay` with the project's own config (tests/data/ocio), within
// 1/255 per channel (each side rounds its own float to 8 bits, and oiiotool reads the flat files'
// half values where the previews use the compositor's floats: a half step is 1/2048 of the
// value, less than a code value); and, without a config, the pixels of previews made before the
// transform existed (tests/data/previews-before). Bad configs: one line, exit 2, nothing written.
#include "multirig/io/display_transform.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "multirig/base/error.h"
#include "multirig/io/png_reader.h"
#include "support/frame_sequence.h"
#include "support/test_support.h"

namespace multirig {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kBefore = test::data_dir() / "previews-before";
const fs::path kConfig = test::data_dir() / "ocio" / "config.ocio";

// The largest difference of two PNGs' 8-bit channels (same size asserted), alpha included.
int max_difference(const fs::path& a, const fs::path& b) {
    const Rgba8Image x = read_png(a.string()), y = read_png(b.string());
    EXPECT_EQ(x.width, y.width) << a << " " << b;
    EXPECT_EQ(x.height, y.height) << a << " " << b;
    if (x.rgba.size() != y.rgba.size()) return 256;
    int worst = 0;
    for (size_t i = 0; i < x.rgba.size(); ++i)
        worst = std::max(worst, std::abs(x.rgba[i] - y.rgba[i]));
    return worst;
}

// The PNG's "multirig:display" text (its tEXt chunk, uncompressed): the bytes after the key.
std::string display_text(const fs::path& png) {
    const std::string bytes = test::file_bytes(png);
    const std::string key = std::string("multirig:display") + '\0';
    const size_t k = bytes.find(key);
    if (k == std::string::npos) return "";
    const size_t start = k + key.size();
    // The chunk's length is the 4 bytes before its type, 4 before the key.
    const auto* p = reinterpret_cast<const unsigned char*>(bytes.data() + k - 8);
    const size_t length = (size_t(p[0]) << 24) | (size_t(p[1]) << 16) | (size_t(p[2]) << 8) | p[3];
    return bytes.substr(start, length - key.size());
}

class DisplayTransformCli : public ::testing::Test {
  protected:
    void SetUp() override {
        fs::create_directories(dir_ / "renders");
        for (const auto& e : fs::directory_iterator(kBefore / "renders"))
            fs::copy_file(e.path(), dir_ / "renders" / e.path().filename());
    }
    // The previews-before shot, with `output` merged into its output.
    std::string write_shot(const json& output, const std::string& name = "shot.json") {
        json j = json::parse(test::file_bytes(kBefore / "shot.json"));
        j["output"].update(output);
        std::ofstream(dir_ / name) << j.dump(2);
        return (dir_ / name).string();
    }
    test::TempDir dir_;
};

TEST_F(DisplayTransformCli, WithoutAConfigPreviewsKeepTheirPixels) {
    auto r = test::run_cli("composite " + write_shot(json::object()), 60);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const char* f : {"preview.sbs.png", "preview.anaglyph.png"}) {
        EXPECT_EQ(max_difference(dir_ / f, kBefore / f), 0) << f;
        EXPECT_NE(display_text(dir_ / f).find("sRGB"), std::string::npos) << display_text(dir_ / f);
    }
    const fs::path trunks = test::data_dir() / "openexr-images/LowResLeftView/Trunks.exr";
    r = test::run_cli("flatten " + trunks.string() + " -o " + (dir_ / "trunks.png").string(), 60);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(max_difference(dir_ / "trunks.png", kBefore / "trunks.png"), 0);
}

// Each display and view of the test config, and a colour space other than scene_linear: the
// side-by-side and the anaglyph (each eye transformed, then red from the left and green and blue
// from the right) against oiiotool's --ociodisplay of the flat outputs.
TEST_F(DisplayTransformCli, PreviewsAgreeWithOiiotoolsOciodisplay) {
    ASSERT_TRUE(test::have_program("oiiotool")) << "oiiotool (openimageio-tools) is the oracle";
    struct Case {
        const char* display;
        const char* view;
        const char* colorspace;
    };
    for (const Case c : {Case{"monitor", "gamma22", ""}, Case{"projector", "lut", ""},
                         Case{"projector", "gamma22", "half_linear"}}) {
        SCOPED_TRACE(std::string(c.display) + " " + c.view + " " + c.colorspace);
        json ocio = {{"config", kConfig.string()}, {"display", c.display}, {"view", c.view}};
        if (*c.colorspace) ocio["colorspace"] = c.colorspace;
        const std::string shot = write_shot(
            {{"left", "left.exr"}, {"right", "right.exr"}, {"preview", "p"}, {"ocio", ocio}});
        auto r = test::run_cli("composite " + shot, 60);
        ASSERT_EQ(r.exit_code, 0) << r.err;
        EXPECT_NE(display_text(dir_ / "p.sbs.png").find(std::string("view '") + c.view),
                  std::string::npos);
        const std::string from = *c.colorspace ? std::string(":from=") + c.colorspace : "";
        const std::string eye = " --ch R,G,B --ociodisplay" + from + " " + c.display + " " + c.view;
        const std::string d = dir_.path().string() + "/";
        // Tagged sRGB as multirig's previews are: oiiotool would tag its display-referred
        // result linear (gAMA 1.0), which libpng's reader (read_png) would then convert.
        const std::string tag = " -d uint8 --attrib oiio:ColorSpace sRGB -o ";
        r = test::run_shell("oiiotool --colorconfig " + kConfig.string() + " " + d + "left.exr" +
                            eye + " " + d + "right.exr" + eye + " --mosaic 2x1" + tag + d +
                            "ref.sbs.png");
        ASSERT_EQ(r.exit_code, 0) << r.err;
        r = test::run_shell("oiiotool --colorconfig " + kConfig.string() + " " + d + "left.exr" +
                            eye + " --ch R " + d + "right.exr" + eye + " --ch G,B --chappend" +
                            tag + d + "ref.anaglyph.png");
        ASSERT_EQ(r.exit_code, 0) << r.err;
        EXPECT_LE(max_difference(dir_ / "p.sbs.png", dir_ / "ref.sbs.png"), 1);
        EXPECT_LE(max_difference(dir_ / "p.anaglyph.png", dir_ / "ref.anaglyph.png"), 1);
        // The transform is not multirig's curve: the channel mix and LUT show far from it.
        if (std::string(c.view) == "lut") {
            EXPECT_GT(max_difference(dir_ / "p.sbs.png", kBefore / "preview.sbs.png"), 8);
        }
    }
}

// --ocio, then the shot's output.ocio.config, then $OCIO; the config's default display and view
// (monitor, gamma22) and scene_linear when the shot names none.
TEST_F(DisplayTransformCli, TheConfigComesFromTheOptionTheShotThenOCIO) {
    const fs::path other = dir_ / "other.ocio";
    fs::copy_file(kConfig, other);
    fs::copy_file(kConfig.parent_path() / "curve.spi1d", dir_ / "curve.spi1d");
    const std::string plain = write_shot(json::object(), "plain.json");
    const std::string with = write_shot({{"ocio", {{"config", kConfig.string()}}}}, "with.json");
    auto config_of = [&](const std::string& command) {
        const auto r = test::run_shell(command, 60);
        EXPECT_EQ(r.exit_code, 0) << command << ": " << r.err;
        return display_text(dir_ / "preview.sbs.png");
    };
    const std::string cli = MULTIRIG_CLI;
    EXPECT_NE(config_of(cli + " composite " + plain).find("sRGB"), std::string::npos);
    EXPECT_NE(config_of("OCIO=" + other.string() + " " + cli + " composite " + plain)
                  .find("config " + other.string()),
              std::string::npos);
    const std::string shots =
        config_of("OCIO=" + other.string() + " " + cli + " composite " + with);
    EXPECT_NE(shots.find("config " + kConfig.string()), std::string::npos) << shots;
    EXPECT_NE(shots.find("display 'monitor', view 'gamma22', from 'linear'"), std::string::npos)
        << shots;
    EXPECT_NE(config_of(cli + " composite " + with + " --ocio " + other.string())
                  .find("config " + other.string()),
              std::string::npos);
}

TEST_F(DisplayTransformCli, BadConfigsAreOneLineAndWriteNothing) {
    const fs::path garbage = dir_ / "garbage.ocio";
    std::ofstream(garbage) << "ocio_profile_version: 2\ncolorspaces: [ {{{\n";
    fs::create_directories(dir_ / "folder.ocio");
    ASSERT_EQ(mkfifo((dir_ / "fifo.ocio").c_str(), 0600), 0);
    const std::string c = kConfig.string();
    struct Case {
        json ocio;
        std::string extra, message;
    };
    const std::vector<Case> cases{
        {{{"config", (dir_ / "none.ocio").string()}}, "", "none.ocio: no such OpenColorIO config"},
        {{{"config", garbage.string()}}, "", "garbage.ocio: cannot read this OpenColorIO config"},
        {{{"config", (dir_ / "folder.ocio").string()}}, "", "folder.ocio: not a regular file"},
        {{{"config", (dir_ / "fifo.ocio").string()}}, "", "fifo.ocio: not a regular file"},
        {{{"config", c}, {"display", "tv"}},
         "",
         "output.ocio.display: 'tv' is not a display of " + c +
             " (its displays: 'monitor', "
             "'projector')"},
        {{{"config", c}, {"view", "filmic"}},
         "",
         "output.ocio.view: 'filmic' is not a view of display 'monitor' in " + c +
             " (its views: 'gamma22', 'raw')"},
        {{{"config", c}, {"colorspace", "acescg"}},
         "",
         "output.ocio.colorspace: 'acescg' is not a colour space of " + c},
        {{{"display", "monitor"}},
         "",
         "output.ocio: names a display, view or colour space but no config"},
        {{{"config", ""}}, "", "output.ocio.config: must not be empty"},
        {{{"config", c}, {"look", "x"}}, "", "output.ocio.look: unknown key"},
        {json::object(), " --ocio " + (dir_ / "none.ocio").string(), "none.ocio: no such"},
    };
    for (const Case& k : cases) {
        SCOPED_TRACE(k.ocio.dump() + k.extra);
        const std::string shot = write_shot({{"preview", "out/p"}, {"ocio", k.ocio}});
        const auto r = test::run_cli("composite " + shot + k.extra, 60);
        EXPECT_EQ(r.exit_code, 2) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_EQ(r.err.rfind("multirig: ", 0), 0u) << r.err;
        EXPECT_NE(r.err.find(k.message), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(dir_ / "out")) << "something was written";
    }
}

TEST(DisplayTransform, WithoutAConfigItIsTheSrgbCurve) {
    const DisplayTransform t;
    EXPECT_TRUE(t.builtin());
    float rgb[6] = {0.0f, 0.002f, 0.5f, 1.0f, 7.0f, -1.0f};
    t.apply(rgb, 2);
    // IEC 61966-2-1, in double: the linear toe and the 2.4 power.
    EXPECT_NEAR(rgb[1], 12.92 * 0.002, 1e-6);
    EXPECT_NEAR(rgb[2], 1.055 * std::pow(0.5, 1 / 2.4) - 0.055, 1e-6);
    EXPECT_EQ(rgb[0], 0.0f);
    EXPECT_EQ(rgb[3], 1.0f);
    EXPECT_EQ(rgb[4], 1.0f);
    EXPECT_EQ(rgb[5], 0.0f);
}

// The config's exponent view is x^(1/2.2), computed here in double (the analytic answer).
TEST(DisplayTransform, TheConfigsGammaViewIsItsExponent) {
    DisplaySettings s;
    s.config = kConfig.string();
    s.display = "monitor";
    s.view = "gamma22";
    const DisplayTransform t = DisplayTransform::open(s);
    EXPECT_FALSE(t.builtin());
    float rgb[3] = {0.25f, 0.5f, 1.0f};
    t.apply(rgb, 1);
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(rgb[c], std::pow(std::array<double, 3>{0.25, 0.5, 1.0}[c], 1 / 2.2), 1e-4);
}

}  // namespace
}  // namespace multirig
