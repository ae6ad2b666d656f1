// `multirig composite` end to end on rendered castle frames: outputs, frames, and every kind of
// bad input (one line naming the file or JSON path, exit code 2, nothing left behind).
#include <ImfChannelList.h>
#include <ImfHeader.h>
#include <ImfMultiPartInputFile.h>
#include <ImfStringAttribute.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "multirig/io/exr_reader.h"
#include "multirig/io/flat_exr_reader.h"
#include "support/test_support.h"

namespace multirig {
namespace fs = std::filesystem;
using nlohmann::json;
using test::run_cli;
using test::TempDir;

namespace {

// One small castle render shared by the tests (rendering is the slow part).
class CompositeCli : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        renders_ = new TempDir;
        auto r = run_cli("render --scene castle --size 96x40 --spp 2 -o " +
                         (renders_->path() / "r").string());
        ASSERT_EQ(r.exit_code, 0) << r.err;
        r = run_cli("render --scene castle --size 80x40 --spp 1 -o " +
                    (renders_->path() / "small").string());
        ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    static void TearDownTestSuite() {
        delete renders_;
        renders_ = nullptr;
    }

    std::string render(const std::string& name) const {
        return (renders_->path() / "r" / name).string();
    }

    json shot() const {
        return json{
            {"rigs",
             {{{"name", "fg"}, {"interaxial", 0.2}, {"convergence", 10.0},
               {"left", render("fg.left.exr")}, {"right", render("fg.right.exr")}},
              {{"name", "bg"}, {"interaxial", 1.0}, {"convergence", 30.0},
               {"left", render("bg.left.exr")}, {"right", render("bg.right.exr")}}}},
            {"blends", {{{"start", 20.0}, {"end", 60.0}}}},
            {"output",
             {{"left", "comp/left.exr"}, {"right", "comp/right.exr"},
              {"stereo", "comp/stereo.exr"}, {"preview", "comp/preview"}}}};
    }

    std::string write_shot(const json& j, const std::string& name = "shot.json") {
        fs::path p = dir_ / name;
        std::ofstream(p) << j.dump(2);
        return p.string();
    }

    // Runs a failing composite and checks the contract for bad input.
    void expect_bad(const json& j, const std::string& message_start,
                    const std::string& extra_args = "") {
        std::string path = write_shot(j);
        auto r = run_cli("composite " + path + " " + extra_args, 30);
        EXPECT_EQ(r.exit_code, 2) << r.err;
        EXPECT_EQ(r.err.rfind("multirig: " + message_start, 0), 0u) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        if (fs::exists(dir_ / "comp")) {
            EXPECT_TRUE(test::list_dir(dir_ / "comp").empty() ||
                        test::list_dir(dir_ / "comp") == std::vector<std::string>{"left.exr"})
                << "partial output left behind";
        }
    }

    TempDir dir_;
    static TempDir* renders_;
};
TempDir* CompositeCli::renders_ = nullptr;

}  // namespace

TEST_F(CompositeCli, WritesEveryOutputWithAttributes) {
    json j = shot();
    j["output"]["deep"] = true;
    j["output"]["parallax"] = true;
    auto r = run_cli("composite " + write_shot(j) + " --engine quadtree --stats " +
                     (dir_ / "stats.json").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(test::list_dir(dir_ / "comp"),
              (std::vector<std::string>{"left.deep.exr", "left.exr", "preview.anaglyph.png",
                                        "preview.sbs.png", "right.deep.exr", "right.exr",
                                        "stereo.exr"}));
    // The stereo file has the two views of OpenEXR's multi-part convention.
    Imf::MultiPartInputFile stereo((dir_ / "comp/stereo.exr").c_str());
    ASSERT_EQ(stereo.parts(), 2);
    EXPECT_EQ(stereo.header(0).view(), "left");
    EXPECT_EQ(stereo.header(1).view(), "right");
    EXPECT_NE(stereo.header(0).channels().findChannel("parallax"), nullptr);
    auto* version = stereo.header(0).findTypedAttribute<Imf::StringAttribute>("multirig:version");
    ASSERT_NE(version, nullptr);
    // The deep output is a tidy deep image that our own reader accepts.
    DeepExrReader deep((dir_ / "comp/left.deep.exr").string());
    EXPECT_TRUE(deep.declared_sorted());
    std::ifstream sf(dir_ / "stats.json");
    json stats = json::parse(sf);
    ASSERT_EQ(stats.size(), 1u);
    EXPECT_EQ(stats[0]["rays"].get<double>(), 2.0 * 96 * 40);
    // The quadtree's own figures reach --stats (leaves of every slice's tree, by depth).
    EXPECT_GT(stats[0]["quadtree"]["trees"].get<double>(), 0);
    double leaves = 0;
    for (const auto& n : stats[0]["quadtree"]["depth_histogram"]) leaves += n.get<double>();
    EXPECT_EQ(leaves, stats[0]["quadtree"]["leaves"].get<double>());
    // Their build time too, beside the other stages' times and the frame's total.
    EXPECT_TRUE(stats[0]["seconds"]["quadtree_build"].is_number());
    EXPECT_TRUE(stats[0]["seconds"]["frame"].is_number());
    // The blend's options (design.md 3.6, the defaults here) and its hits per tap slot: linear
    // taps take every blend sample through both slots, so the slots' counts are close (they
    // differ only where a slot's ray falls outside the frame or was opaque before the blend).
    ASSERT_EQ(stats[0]["blends"].size(), 1u);
    EXPECT_EQ(stats[0]["blends"][0]["resample"], "linear");
    EXPECT_EQ(stats[0]["blends"][0]["visibility"], true);
    const json& bh = stats[0]["blend_hits"];
    const double slot0 = bh["slot0"].get<double>(), slot1 = bh["slot1"].get<double>();
    EXPECT_GT(slot0, 1000);
    EXPECT_NEAR(slot1 / slot0, 1.0, 0.1);
    EXPECT_EQ(slot0 + slot1, stats[0]["engine"]["hits"].get<double>());
    EXPECT_TRUE(bh["reweighted"].is_number());
    EXPECT_TRUE(bh["rays_unknown_at_blend_end"].is_number());
}

// --threads 0 is the process's CPU allowance: under `taskset -c 0` that is one thread, whatever
// the machine has; an explicit count is taken as given.
TEST_F(CompositeCli, ThreadsFollowTheAffinityMask) {
    const std::string path = write_shot(shot());
    const std::string stats = (dir_ / "stats.json").string();
    auto threads_of = [&](const std::string& prefix, const std::string& args) {
        auto r = test::run_shell(prefix + " " + MULTIRIG_CLI + " composite " + path +
                                 " --stats " + stats + " " + args);
        EXPECT_EQ(r.exit_code, 0) << r.err;
        std::ifstream sf(stats);
        return json::parse(sf)[0]["threads"].get<int>();
    };
    EXPECT_EQ(threads_of("taskset -c 0", ""), 1);
    EXPECT_EQ(threads_of("taskset -c 0", "--threads 3"), 3);
    EXPECT_EQ(threads_of("", "--threads 2"), 2);
}

TEST_F(CompositeCli, RunsFrameRangesAndNamesAMissingFrame) {
    for (int f : {1, 2})
        for (const char* n : {"fg.left", "fg.right", "bg.left", "bg.right"})
            fs::copy_file(render(std::string(n) + ".exr"),
                          dir_ / (std::string(n) + "." + std::to_string(f) + ".exr"));
    json j = shot();
    for (auto& rig : j["rigs"]) {
        std::string name = rig["name"];
        rig["left"] = name + ".left.#.exr";
        rig["right"] = name + ".right.%d.exr";
    }
    j["output"] = {{"left", "comp/left.####.exr"}, {"right", "comp/right.####.exr"}};
    std::string path = write_shot(j);
    auto r = run_cli("composite " + path);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("give --frames"), std::string::npos) << r.err;
    r = run_cli("composite " + path + " --frames 1-2");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(test::list_dir(dir_ / "comp"),
              (std::vector<std::string>{"left.0001.exr", "left.0002.exr", "right.0001.exr",
                                        "right.0002.exr"}));
    r = run_cli("composite " + path + " --frames 3");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err, "multirig: " + (dir_ / "fg.left.3.exr").string() +
                         ": missing input (no such file)\n");
    EXPECT_FALSE(fs::exists(dir_ / "comp/left.0003.exr"));
}

TEST_F(CompositeCli, BadShotsFailWithOneLineNamingTheJsonPath) {
    std::string f = (dir_ / "shot.json").string();
    json j = shot();
    j["blends"][0]["tension"] = 0;
    expect_bad(j, f + ": blends[0].tension:");
    j = shot();
    j["blends"][0]["ratio"] = -1;
    expect_bad(j, f + ": blends[0].ratio:");
    j = shot();
    j["blends"][0]["start"] = 70;
    expect_bad(j, f + ": blends[0]");
    j = shot();
    j["blends"][0]["shape"] = "spline";
    expect_bad(j, f + ": blends[0].shape:");
    j = shot();
    j["rigs"][1]["interaxial"] = -1;
    expect_bad(j, f + ": rigs[1].interaxial: must be > 0");
    j = shot();
    j["rigs"][0]["views"] = "x.exr";
    expect_bad(j, f + ": rigs[0]:");
    j = shot();
    j["outputs"] = j["output"];
    expect_bad(j, f + ": outputs: unknown key");
    // Not disparity-consistent: both parallaxes in the message; --allow-inconsistent proceeds.
    j = shot();
    j["blends"][0]["end"] = 25.0;
    expect_bad(j, f + ": blends[0]");
    auto r = run_cli("composite " + write_shot(j));
    EXPECT_NE(r.err.find(" px"), std::string::npos) << r.err;
    r = run_cli("composite " + write_shot(j) + " --allow-inconsistent");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
    // Not JSON at all.
    std::ofstream(dir_ / "broken.json") << "{\"rigs\": [";
    r = run_cli("composite " + (dir_ / "broken.json").string());
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err.rfind("multirig: " + (dir_ / "broken.json").string() + ": invalid JSON", 0),
              0u)
        << r.err;
}

TEST_F(CompositeCli, BadInputFilesFailAndKeepWhatTheUserHad) {
    // An earlier good output stays untouched when a later run fails.
    fs::create_directories(dir_ / "comp");
    std::ofstream(dir_ / "comp/left.exr") << "keep me";
    auto damaged = test::data_dir() / "damaged" /
                   "clusterfuzz-testcase-minimized-openexr_deepscanlines_fuzzer-5642309123964928";
    json j = shot();
    j["rigs"][1]["right"] = damaged.string();
    expect_bad(j, damaged.string() + ":");
    // A flat file where a deep render is needed.
    auto flat = test::data_dir() / "openexr-images/LowResLeftView/composited.exr";
    j = shot();
    j["rigs"][0]["left"] = flat.string();
    expect_bad(j, flat.string() + ":");
    // A rig rendered at another resolution.
    std::string small = (renders_->path() / "small" / "bg.left.exr").string();
    j = shot();
    j["rigs"][1]["left"] = small;
    // (The pair's headers are read first: its two eyes differ.)
    expect_bad(j, write_shot(j) + ": rigs[1] (bg), frame 0: the eyes' images differ in size");
    // A missing render.
    j = shot();
    j["rigs"][0]["right"] = "nowhere/fg.right.exr";
    expect_bad(j, (dir_ / "nowhere/fg.right.exr").string() + ": missing input");
    // An output that is one of the inputs.
    j = shot();
    j["output"]["left"] = render("fg.left.exr");
    expect_bad(j, (dir_ / "shot.json").string() + ": output.left: ");
    std::ifstream kept(dir_ / "comp/left.exr");
    std::string text((std::istreambuf_iterator<char>(kept)), {});
    EXPECT_EQ(text, "keep me");
}

// Rig 2 identical to rig 1 (same files, same interaxial and HIT): in mix mode the composite is
// the plain flatten of rig 1, here checked against `multirig flatten` of the same renders.
TEST_F(CompositeCli, IdenticalRigsEqualTheFlattenOfRigOne) {
    json j = shot();
    j["rigs"][1] = j["rigs"][0];
    j["rigs"][1]["name"] = "fg2";
    j["output"] = {{"left", "comp/left.exr"}};
    auto r = run_cli("composite " + write_shot(j));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = run_cli("flatten " + render("fg.left.exr") + " -o " + (dir_ / "flat.exr").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    FlatImage comp = read_flat_exr((dir_ / "comp/left.exr").string());
    FlatImage flat = read_flat_exr((dir_ / "flat.exr").string());
    // flatten writes the input's data window; the composite covers the display window.
    int compared = 0;
    for (const char* name : {"R", "G", "B", "A"}) {
        int cc = comp.find(name), fc = flat.find(name);
        ASSERT_GE(cc, 0);
        ASSERT_GE(fc, 0);
        for (int y = flat.data_window.y0; y < flat.data_window.y1; ++y)
            for (int x = flat.data_window.x0; x < flat.data_window.x1; ++x) {
                // Both are half: equal values round identically; 1e-3 covers float-order
                // differences that straddle a half rounding boundary.
                EXPECT_NEAR(comp.at(cc, x, y), flat.at(fc, x, y), 1e-3) << name << " " << x << "," << y;
                ++compared;
            }
    }
    EXPECT_GT(compared, 4 * 96 * 30);
}

// A shot in a folder whose name holds a frame token's character ("take#2", "100%done") reads the
// names it writes, relative to that folder: only the name is searched for the frame token
// (it once read /tmp/take10012/... and asked a single-frame shot for --frames).
TEST_F(CompositeCli, AFolderNamedWithAFrameTokenIsNotAPattern) {
    for (const std::string folder : {"take#2", "100%done", "v%04d"}) {
        SCOPED_TRACE(folder);
        const fs::path take = dir_ / folder;
        fs::create_directories(take / "renders");
        for (const char* name : {"fg.left", "fg.right", "bg.left", "bg.right"})
            for (int f : {7, 8}) {
                const std::string frame = std::string(name) + ".000" + std::to_string(f) + ".exr";
                fs::copy_file(render(std::string(name) + ".exr"), take / "renders" / frame);
                if (f == 7) fs::copy_file(render(std::string(name) + ".exr"),
                                          take / "renders" / (std::string(name) + ".exr"));
            }
        // The shot's renders, relative to its folder: renders/<rig>.<eye><left|right token>.exr.
        const auto renders_named = [&](const std::string& left, const std::string& right) {
            json j = shot();
            for (auto& rig : j["rigs"]) {
                const std::string n = rig["name"];
                rig["left"] = "renders/" + n + ".left" + left + ".exr";
                rig["right"] = "renders/" + n + ".right" + right + ".exr";
            }
            return j;
        };
        json fixed = renders_named("", "");
        fixed["output"] = {{"left", "comp/left.exr"}, {"right", "comp/right.exr"}};
        std::ofstream(take / "fixed.json") << fixed.dump(2);
        auto r = run_cli("composite '" + (take / "fixed.json").string() + "'", 60);
        ASSERT_EQ(r.exit_code, 0) << r.err;
        EXPECT_TRUE(fs::exists(take / "comp" / "left.exr"));

        json seq = renders_named(".####", ".%04d");
        seq["output"] = {{"left", "seq/left.####.exr"}, {"right", "seq/right.####.exr"}};
        std::ofstream(take / "seq.json") << seq.dump(2);
        r = run_cli("composite '" + (take / "seq.json").string() + "' --frames 7-8", 60);
        ASSERT_EQ(r.exit_code, 0) << r.err;
        EXPECT_EQ(test::list_dir(take / "seq"),
                  (std::vector<std::string>{"left.0007.exr", "left.0008.exr", "right.0007.exr",
                                            "right.0008.exr"}));
        // The missing frame is named in the folder as it is.
        r = run_cli("composite '" + (take / "seq.json").string() + "' --frames 9", 60);
        EXPECT_EQ(r.exit_code, 2);
        EXPECT_NE(r.err.find((take / "renders" / "fg.left.0009.exr").string()), std::string::npos)
            << r.err;
    }
}

}  // namespace multirig
