// A clone passes its tests with nothing beside it: no test, fuzz script, benchmark or script may
// read the folder that sits beside the repository in the developers' workplace.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "support/test_support.h"

namespace multirig {
namespace {
namespace fs = std::filesystem;

// Spelled in two pieces so that this file does not name it.
const std::string kOutside = std::string("../") + "shared";

TEST(SelfContained, NoSourceNamesTheFolderBesideTheRepository) {
    const fs::path source = MULTIRIG_SOURCE_DIR;
    int files = 0;
    for (const char* top : {"tests", "fuzz", "bench", "scripts", "python", ".ci"}) {
        for (const auto& e : fs::recursive_directory_iterator(source / top)) {
            if (!e.is_regular_file() || e.path().string().find("/tests/data/") != std::string::npos)
                continue;
            std::ifstream in(e.path(), std::ios::binary);
            std::stringstream text;
            text << in.rdbuf();
            ++files;
            EXPECT_EQ(text.str().find(kOutside), std::string::npos)
                  << fs::relative(e.path(), source) << " names " << kOutside;
        }
    }
    EXPECT_GT(files, 50) << "the walk found almost nothing under " << source;
}

TEST(SelfContained, TheTestDataIsInTheRepository) {
    const fs::path data = test::data_dir();
    for (const char* name : {"README.md", "openexr-images/LICENSE",
                             "openexr-images/LowResLeftView/Balls.exr",
                             "openexr-images/LowResLeftView/composited.exr"})
        EXPECT_TRUE(fs::is_regular_file(data / name)) << "missing test data file " << data / name;
    EXPECT_GE(test::list_dir(data / "damaged").size(), 13u);
}

}  // namespace
}  // namespace multirig
