// The library's layers (docs/architecture.md): each layer includes only the layers listed before
// it. This test reads every file of src/<layer>/ and include/multirig/<layer>/ and fails on an
// upward include, on a library file that includes from the folders on top of the library (cli/,
// python/, tests/, fuzz/, bench/), and on a layer folder this list does not know, so that a new
// layer has to be given its place in the order.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "support/test_support.h"

namespace multirig {
namespace {
namespace fs = std::filesystem;

/// The layers from the bottom up, as in docs/architecture.md's table.
const std::vector<std::string> kLayers = {"base",    "deep",   "io",       "stereo", "blend",
                                          "engines", "render", "pipeline", "app"};

/// The folders on top of the library, which may include any layer and which no layer may include.
const std::vector<std::string> kOnTop = {"cli", "python", "tests", "fuzz", "bench"};

/// Position of a layer in kLayers, or -1 when the list does not know it.
int layer_index(const std::string& name) {
    const auto it = std::find(kLayers.begin(), kLayers.end(), name);
    return it == kLayers.end() ? -1 : int(it - kLayers.begin());
}

std::string first_component(const fs::path& p) {
    return p.empty() ? std::string() : p.begin()->string();
}

/// The folder on top of the library that holds the file an include names, or "" if none does.
/// Quoted includes are looked up beside the including file as well as on the include paths the
/// top folders' targets add (cli/, python/src/, tests/, fuzz/, bench/, and the source root).
std::string on_top_folder(const fs::path& root, const fs::path& including_file,
                          const std::string& included, bool quoted) {
    const fs::path inc = fs::path(included).lexically_normal();
    std::vector<fs::path> candidates;
    if (quoted) candidates.push_back(including_file.parent_path() / inc);
    candidates.push_back(root / inc);
    for (const auto& top : kOnTop) candidates.push_back(root / top / inc);
    candidates.push_back(root / "python" / "src" / inc);
    for (const auto& c : candidates) {
        std::error_code ec;
        if (!fs::is_regular_file(c, ec)) continue;
        const fs::path rel =
            fs::weakly_canonical(c, ec).lexically_relative(fs::weakly_canonical(root, ec));
        const std::string top = first_component(rel);
        if (std::find(kOnTop.begin(), kOnTop.end(), top) != kOnTop.end()) return top;
    }
    return "";
}

/// The layer a file lies in, from its path relative to the source root ("" when it is in none).
std::string layer_of(const fs::path& rel) {
    auto it = rel.begin();
    if (it == rel.end()) return "";
    const std::string top = (it++)->string();
    if (top == "include") {
        if (it == rel.end() || (it++)->string() != "multirig") return "";
    } else if (top != "src") {
        return "";
    }
    if (it == rel.end()) return "";
    const fs::path layer = *it++;
    return it == rel.end() ? "" : layer.string();  // a file directly in src/ is in no layer
}

/// Every violation of the layering rule under `root` (a source tree), one message each, naming
/// the file, the line and both layers. `files` counts the library files read.
std::vector<std::string> layering_violations(const fs::path& root, int* files = nullptr) {
    std::vector<std::string> out;
    if (files) *files = 0;

    // Every folder of the library is a known layer; nothing lies beside the layer folders.
    const std::vector<std::pair<fs::path, std::string>> layer_parents = {
        {root / "src", "src/"}, {root / "include" / "multirig", "include/multirig/"}};
    for (const auto& [parent, shown] : layer_parents) {
        if (!fs::is_directory(parent)) {
            out.push_back(shown + " is missing");
            continue;
        }
        for (const auto& e : fs::directory_iterator(parent)) {
            const std::string name = e.path().filename().string();
            if (!e.is_directory())
                out.push_back(shown + name + " lies outside every layer folder");
            else if (layer_index(name) < 0)
                out.push_back(shown + name +
                              "/ is a layer folder that layering_test.cpp's kLayers "
                              "does not know: give it its place in the order (and in "
                              "docs/architecture.md's table)");
        }
    }
    if (fs::is_directory(root / "include"))
        for (const auto& e : fs::directory_iterator(root / "include"))
            if (e.path().filename() != "multirig")
                out.push_back("include/" + e.path().filename().string() +
                              " lies outside include/multirig/");

    const std::regex include_line(R"(^\s*#\s*include\s*([<"])([^">]+)[">])");
    for (const auto& [parent, shown] : layer_parents) {
        if (!fs::is_directory(parent)) continue;
        std::vector<fs::path> paths;
        for (const auto& e : fs::recursive_directory_iterator(parent))
            if (e.is_regular_file()) paths.push_back(e.path());
        std::sort(paths.begin(), paths.end());
        for (const auto& path : paths) {
            const fs::path rel = path.lexically_relative(root);
            const std::string layer = layer_of(rel);
            if (layer_index(layer) < 0) continue;  // reported above
            if (files) ++*files;
            std::ifstream in(path);
            std::string line;
            for (int number = 1; std::getline(in, line); ++number) {
                std::smatch m;
                if (!std::regex_search(line, m, include_line)) continue;
                const bool quoted = m[1] == "\"";
                const std::string included = m[2];
                const std::string where = rel.generic_string() + ":" + std::to_string(number) +
                                          ": layer " + layer + " includes " + included;
                const fs::path inc = fs::path(included).lexically_normal();
                if (first_component(inc) == "multirig") {
                    const fs::path below = inc.lexically_relative("multirig");
                    const std::string other = first_component(below);
                    if (std::distance(below.begin(), below.end()) < 2 || layer_index(other) < 0)
                        out.push_back(where + ", which is in no known layer");
                    else if (layer_index(other) > layer_index(layer))
                        out.push_back(where + " from layer " + other + ", a later layer than " +
                                      layer + " (an upward include)");
                    continue;
                }
                const std::string top = on_top_folder(root, path, included, quoted);
                if (!top.empty()) {
                    out.push_back(where + ", a file of " + top + "/, which sits on top of the " +
                                  "library");
                    continue;
                }
                // A quoted include beside the file (say "../app/x.h") follows the same order.
                if (!quoted) continue;
                std::error_code ec;
                const fs::path beside = path.parent_path() / inc;
                if (!fs::is_regular_file(beside, ec)) continue;
                const std::string other =
                    layer_of(fs::weakly_canonical(beside, ec)
                                 .lexically_relative(fs::weakly_canonical(root, ec)));
                if (layer_index(other) < 0)
                    out.push_back(where + ", which is in no known layer");
                else if (layer_index(other) > layer_index(layer))
                    out.push_back(where + " from layer " + other + ", a later layer than " + layer +
                                  " (an upward include)");
            }
        }
    }
    return out;
}

std::string joined(const std::vector<std::string>& lines) {
    std::string s;
    for (const auto& l : lines) s += "\n  " + l;
    return s;
}

void write_file(const fs::path& path, const std::string& text) {
    fs::create_directories(path.parent_path());
    std::ofstream(path, std::ios::binary) << text;
}

TEST(Layering, NoLibraryFileIncludesALaterLayerOrTheFoldersOnTop) {
    int files = 0;
    const auto violations = layering_violations(MULTIRIG_SOURCE_DIR, &files);
    EXPECT_TRUE(violations.empty()) << violations.size() << " layering violation(s)"
                                    << " (docs/architecture.md):" << joined(violations);
    EXPECT_GT(files, 100) << "the walk found almost nothing under " << MULTIRIG_SOURCE_DIR;
}

TEST(Layering, TheOrderIsTheArchitectureTable) {
    std::ifstream in(fs::path(MULTIRIG_SOURCE_DIR) / "docs" / "architecture.md");
    ASSERT_TRUE(in) << "docs/architecture.md is missing";
    const std::regex row(R"(^\|\s*`([a-z_]+)/`\s*\|)");
    std::vector<std::string> table;
    std::string line;
    while (std::getline(in, line)) {
        std::smatch m;
        if (std::regex_search(line, m, row)) table.push_back(m[1]);
    }
    EXPECT_EQ(table, kLayers) << "docs/architecture.md's layer table and kLayers differ";
}

// A test that cannot fail is no test: the checker, on small trees with one fault each.
TEST(Layering, TheCheckerFindsExactlyTheFaultOfAFakeTree) {
    const auto good_tree = [](const fs::path& root) {
        write_file(root / "include/multirig/base/bounds.h", "#pragma once\n#include <vector>\n");
        write_file(root / "include/multirig/deep/rows.h",
                   "#pragma once\n#include \"multirig/base/bounds.h\"\n");
        write_file(root / "src/base/bounds.cpp", "#include \"multirig/base/bounds.h\"\n");
        write_file(root / "src/deep/rows.cpp",
                   "#include \"multirig/deep/rows.h\"\n  #  include <multirig/base/bounds.h>\n");
        write_file(root / "cli/cmd_common.h", "#pragma once\n");
        write_file(root / "tests/support/test_support.h", "#pragma once\n");
    };
    {
        test::TempDir dir;
        good_tree(dir.path());
        EXPECT_TRUE(layering_violations(dir.path()).empty())
            << joined(layering_violations(dir.path()));
    }
    {  // an upward include, on line 3
        test::TempDir dir;
        good_tree(dir.path());
        write_file(
            dir / "src/base/bounds.cpp",
            "#include \"multirig/base/bounds.h\"\n// rows\n#include \"multirig/deep/rows.h\"\n");
        const auto v = layering_violations(dir.path());
        ASSERT_EQ(v.size(), 1u) << joined(v);
        EXPECT_EQ(v[0],
                  "src/base/bounds.cpp:3: layer base includes multirig/deep/rows.h from layer "
                  "deep, a later layer than base (an upward include)");
    }
    {  // the same, spelled relative to the file
        test::TempDir dir;
        good_tree(dir.path());
        write_file(dir / "include/multirig/base/bounds.h",
                   "#pragma once\n#include \"../deep/rows.h\"\n");
        const auto v = layering_violations(dir.path());
        ASSERT_EQ(v.size(), 1u) << joined(v);
        EXPECT_NE(v[0].find("include/multirig/base/bounds.h:2: layer base"), std::string::npos)
            << v[0];
        EXPECT_NE(v[0].find("from layer deep"), std::string::npos) << v[0];
    }
    {  // the library includes from cli/ and from tests/
        test::TempDir dir;
        good_tree(dir.path());
        write_file(dir / "src/deep/rows.cpp",
                   "#include \"multirig/deep/rows.h\"\n#include \"cmd_common.h\"\n"
                   "#include \"support/test_support.h\"\n");
        const auto v = layering_violations(dir.path());
        ASSERT_EQ(v.size(), 2u) << joined(v);
        EXPECT_EQ(v[0],
                  "src/deep/rows.cpp:2: layer deep includes cmd_common.h, a file of cli/, which "
                  "sits on top of the library");
        EXPECT_NE(v[1].find("src/deep/rows.cpp:3:"), std::string::npos) << v[1];
        EXPECT_NE(v[1].find("tests/"), std::string::npos) << v[1];
    }
    {  // a layer folder the list does not know
        test::TempDir dir;
        good_tree(dir.path());
        write_file(dir / "src/qc/qc.cpp", "#include \"multirig/base/bounds.h\"\n");
        const auto v = layering_violations(dir.path());
        ASSERT_EQ(v.size(), 1u) << joined(v);
        EXPECT_EQ(v[0].rfind("src/qc/ is a layer folder", 0), 0u) << v[0];
    }
    {  // an include of a layer that does not exist
        test::TempDir dir;
        good_tree(dir.path());
        write_file(dir / "src/deep/rows.cpp", "#include \"multirig/qc/qc.h\"\n");
        const auto v = layering_violations(dir.path());
        ASSERT_EQ(v.size(), 1u) << joined(v);
        EXPECT_NE(v[0].find("no known layer"), std::string::npos) << v[0];
    }
}

}  // namespace
}  // namespace multirig
