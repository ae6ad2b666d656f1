#include "support/test_support.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>

namespace multirig::test {
namespace fs = std::filesystem;

fs::path data_dir() {
    const fs::path dir(MULTIRIG_TEST_DATA);
    if (!fs::is_directory(dir)) ADD_FAILURE() << "missing test data folder " << dir;
    return dir;
}

TempDir::TempDir() {
    static std::atomic<int> counter{0};
    std::random_device rd;
    path_ = fs::temp_directory_path() /
            ("multirig-test-" + std::to_string(getpid()) + "-" + std::to_string(counter++) + "-" +
             std::to_string(rd() % 1000000));
    fs::create_directories(path_);
}

TempDir::~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
}

static std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

RunResult run_shell(const std::string& command, int timeout_seconds) {
    TempDir tmp;
    auto out = tmp / "out.txt";
    auto err = tmp / "err.txt";
    // Single quotes inside `command` must be escaped for sh -c '...'.
    std::string escaped;
    for (char c : command) {
        if (c == '\'')
            escaped += "'\\''";
        else
            escaped += c;
    }
    std::string cmd = "timeout " + std::to_string(timeout_seconds) + " sh -c '" + escaped + "' >" +
          out.string() + " 2>" + err.string() + " </dev/null";
    int status = std::system(cmd.c_str());
    RunResult r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
}

RunResult run_cli(const std::string& args, int timeout_seconds) {
    return run_shell(std::string(MULTIRIG_CLI) + " " + args, timeout_seconds);
}

bool have_program(const std::string& program) {
    return run_shell("command -v " + program, 10).exit_code == 0;
}

std::vector<std::string> list_dir(const fs::path& dir) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

nlohmann::json castle_shot(const std::string& renders, const nlohmann::json& output) {
    const auto rig = [&](const char* name, double interaxial, double convergence) {
        const std::string base = renders.empty() ? std::string(name) : renders + "/" + name;
        return nlohmann::json{{"name", name},
                              {"interaxial", interaxial},
                              {"convergence", convergence},
                              {"left", base + ".left.exr"},
                              {"right", base + ".right.exr"}};
    };
    return {{"rigs", {rig("fg", 0.2, 10.0), rig("bg", 1.0, 30.0)}},
            {"blends", {{{"start", 20.0}, {"end", 60.0}}}},
            {"output", output}};
}

}  // namespace multirig::test
