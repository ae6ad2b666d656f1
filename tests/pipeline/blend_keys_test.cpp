// Every blend key reaches every place a blend is read or written (blend_keys(), issue 34): the
// parser, the JSON writer, to_string, the outputs' multirig:blendM.* attributes, analyze's text
// and JSON, the tune page's controls and docs/shot-file.md. The values are the test's own, none a
// default, so that a key a place drops or mixes up with another shows.
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "multirig/app/analysis_report.h"
#include "multirig/base/error.h"
#include "multirig/blend/blend_settings.h"
#include "multirig/deep/deep_rows.h"
#include "multirig/io/exr_writer.h"
#include "multirig/pipeline/frame_job.h"
#include "multirig/pipeline/shot.h"
#include "support/test_support.h"

namespace multirig {
namespace {
using nlohmann::json;

// Not a default anywhere (BlendSettings: 0, 0, bezier, 1, 2/3, linear, mix, linear, true). A key
// added to blend_keys() without a value here fails KeyHasATestValue.
const std::map<std::string, json> kValues = {
    {"start", 5.5},     {"end", 40.25},          {"shape", "linear"},
    {"ratio", 2.5},     {"tension", 0.375},      {"weights", "smooth"},
    {"alpha", "paper"}, {"resample", "nearest"}, {"visibility", false},
};

json blend_object() {
    json j = json::object();
    for (const BlendKey& k : blend_keys()) j[k.name] = kValues.at(k.name);
    return j;
}

TEST(BlendKeys, KeyHasATestValue) {
    for (const BlendKey& k : blend_keys()) EXPECT_TRUE(kValues.count(k.name)) << k.name;
    EXPECT_EQ(blend_keys().size(), kValues.size());
}

TEST(BlendKeys, ParserAndWriterKeepEveryKey) {
    const BlendSettings b = parse_blend_settings(blend_object(), "blends[0]");
    EXPECT_EQ(blend_settings_json(b), blend_object());
    for (const BlendKey& k : blend_keys()) {
        EXPECT_EQ(k.value(b), kValues.at(k.name)) << k.name;
        // The value shows in to_string, bare for the interval and the shape, else key=value.
        const std::string text = blend_value_text(kValues.at(k.name));
        const std::string name = k.name;
        const bool bare = name == "start" || name == "end" || name == "shape";
        EXPECT_NE(b.to_string().find(bare ? text : name + "=" + text), std::string::npos)
            << k.name << " in " << b.to_string();
        // A key of the wrong type is refused, naming it.
        json bad = blend_object();
        bad[k.name] = json::array();
        try {
            parse_blend_settings(bad, "blends[0]");
            ADD_FAILURE() << k.name << " accepted as an array";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find("blends[0]." + name), std::string::npos)
                << e.what();
        }
    }
}

TEST(BlendKeys, AnalyzeReportsEveryKey) {
    const Camera camera{24, 6, 20.0, 12.0, 3.0};
    const std::vector<Rig> rigs = {Rig{"a", 0.2, 0.0}, Rig{"b", 0.2, 0.0}};
    const BlendSettings b = parse_blend_settings(blend_object(), "blends[0]");
    const ShotAnalysis a = analyze_shot(camera, rigs, {b});
    const json j = analysis_json(a);
    const std::string text = analysis_text(a);
    for (const BlendKey& k : blend_keys()) {
        EXPECT_EQ(j["blends"][0][k.name], kValues.at(k.name)) << k.name << ": " << j.dump();
        const std::string value = blend_value_text(kValues.at(k.name));
        const std::string name = k.name;
        const bool bare = name == "start" || name == "end" || name == "shape";
        EXPECT_NE(text.find(bare ? value : name + " " + value), std::string::npos)
            << k.name << " in " << text;
    }
}

TEST(BlendKeys, OutputsCarryEveryKeyAsAnAttribute) {
    test::TempDir dir;
    DeepRowsBuilder rows({0, 0, 8, 2}, {{"A", SampleType::Float}, {"Z", SampleType::Float}});
    for (int p = 0; p < 16; ++p) {
        const size_t i = rows.add_sample();
        rows.set(0, i, 1.0f);
        rows.set(1, i, 60.0f);
        rows.end_pixel();
    }
    ExrAttributes attributes;
    attributes.numbers["multirig:focal_px"] = 20.0;
    const std::string render = (dir / "r.exr").string();
    write_deep_exr(render, std::move(rows).finish(), {0, 0, 8, 2}, attributes);
    const json rig = {{"interaxial", 0.2}, {"hit_px", 0.0}, {"left", render}, {"right", render}};
    json a = rig, b = rig;
    a["name"] = "a";
    b["name"] = "b";
    const json shot = {{"camera", {{"width", 8}, {"height", 2}, {"focal_px", 20.0}}},
                       {"rigs", {a, b}},
                       {"blends", {blend_object()}},
                       {"output", {{"left", "l.exr"}, {"right", "r_out.exr"}}}};
    const std::string file = (dir / "shot.json").string();
    std::ofstream(file) << shot.dump();
    FrameJobOptions o;
    o.allow_inconsistent = true;  // the test's values are about the keys, not the rigs
    run_frame(load_shot(file), 0, o);
    Imf::InputFile in((dir / "l.exr").c_str());
    for (const BlendKey& k : blend_keys()) {
        const std::string name = std::string("multirig:blend0.") + k.name;
        const json& want = kValues.at(k.name);
        if (want.is_number()) {
            const auto* v = in.header().findTypedAttribute<Imf::DoubleAttribute>(name);
            ASSERT_NE(v, nullptr) << name;
            EXPECT_EQ(v->value(), want.get<double>()) << name;
        } else {
            const auto* v = in.header().findTypedAttribute<Imf::StringAttribute>(name);
            ASSERT_NE(v, nullptr) << name;
            EXPECT_EQ(v->value(), blend_value_text(want)) << name;
        }
    }
}

// A file of the source tree, whole ("" when it cannot be read).
std::string source_text(const std::string& path) {
    std::ifstream in(std::string(MULTIRIG_SOURCE_DIR) + "/" + path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

// The tune page builds a control per key from the table (blend_keys_json, in /api/state; the
// browser test finds a control for each), so the page holds no list of its own.
TEST(BlendKeys, TheTunePageTakesItsControlsFromTheTable) {
    const std::string page = source_text("src/app/tune/page/tune.js");
    ASSERT_FALSE(page.empty());
    EXPECT_NE(page.find("KEYS = state.blend_keys;"), std::string::npos);
    for (const BlendKey& k : blend_keys())
        EXPECT_EQ(page.find("key: '" + std::string(k.name) + "'"), std::string::npos) << k.name;
    const json table = blend_keys_json();
    ASSERT_EQ(table.size(), blend_keys().size());
    for (size_t i = 0; i < table.size(); ++i) EXPECT_EQ(table[i]["key"], blend_keys()[i].name);
}

// Each control gives only values the shot file takes: every choice parses and is written back as
// it was given, and every number range lies within what validate_blends accepts (tension in
// (0, 1], ratio within [1/kBlendRatioMax, kBlendRatioMax]).
TEST(BlendKeys, EveryControlGivesValuesTheParserTakes) {
    for (const json& k : blend_keys_json()) {
        const std::string name = k["key"];
        SCOPED_TRACE(name);
        const BlendKey& key = *std::find_if(blend_keys().begin(), blend_keys().end(),
                                            [&](const BlendKey& b) { return b.name == name; });
        if (k["kind"] == "choice") {
            ASSERT_GE(k["choices"].size(), 2u);
            for (const json& c : k["choices"]) {
                json j = blend_object();
                j[name] = c;
                EXPECT_EQ(key.value(parse_blend_settings(j, "t")), c);
            }
        }
        if (k["kind"] == "log" || k["kind"] == "linear") {
            const double lo = k["min"], hi = k["max"];
            EXPECT_LT(lo, hi);
            if (name == "tension") {
                EXPECT_TRUE(lo > 0 && hi <= 1);
            }
            if (name == "ratio") {
                EXPECT_TRUE(lo >= 1 / kBlendRatioMax && hi <= kBlendRatioMax);
            }
            EXPECT_TRUE(name == "tension" || name == "ratio") << "a new number key: bound it here";
        }
        if (k["kind"] == "bool") {
            EXPECT_TRUE(kValues.at(name).is_boolean());
        }
        if (k["kind"] == "depth") {
            EXPECT_TRUE(key.required);
        }
    }
}

TEST(BlendKeys, TheShotFileDocumentsEveryKey) {
    const std::string doc = source_text("docs/shot-file.md");
    ASSERT_FALSE(doc.empty());
    for (const BlendKey& k : blend_keys())
        EXPECT_NE(doc.find("`" + std::string(k.name) + "`"), std::string::npos) << k.name;
}

}  // namespace
}  // namespace multirig
