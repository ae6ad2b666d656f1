// multirig inspect FILE [--right FILE] [--json] [--max-memory SIZE] [--depth-range Z0,Z1]: what an OpenEXR file holds (exr_inspect.h).
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.h"
#include "multirig/io/exr_inspect.h"
#include "multirig/io/exr_reader.h"
#include "multirig/io/header_camera.h"
#include "multirig/stereo/eye_pair.h"

namespace {

struct InspectArgs {
    std::string file;
    bool json = false;
    std::string max_memory = "4G";
    bool check = false;
    std::string view;
    std::string depth_range;
    std::string right;
};

// The camera of each part as multirig reads it (io/header_camera.h) and, given the other eye,
// the pair's rig (stereo/eye_pair.h).
nlohmann::json cameras_json(const InspectArgs& a) {
    nlohmann::json j;
    const auto left = multirig::read_file_cameras(a.file);
    for (const auto& c : left) j["parts"].push_back(multirig::to_json(c));
    if (a.right.empty() || left.empty()) return j;
    const auto right = multirig::read_file_cameras(a.right);
    if (right.empty()) return j;
    const multirig::EyePair p = multirig::read_eye_pair(left[0], right[0], a.file + " and " + a.right);
    nlohmann::json pair = nlohmann::json::object();
    if (p.interaxial) pair["interaxial"] = *p.interaxial;
    if (p.hit_px) pair["hit_px"] = *p.hit_px;
    if (p.focal_px) pair["focal_px"] = *p.focal_px;
    if (p.cx) pair["cx"] = *p.cx;
    if (p.cy) pair["cy"] = *p.cy;
    pair["pose"] = p.pose_source;
    pair["lens"] = p.lens_source;
    j["pair"] = pair;
    return j;
}

std::string cameras_text(const nlohmann::json& j) {
    std::string out;
    for (size_t p = 0; p < j.value("parts", nlohmann::json::array()).size(); ++p)
        out += "camera (part " + std::to_string(p) + "): " +
               (j["parts"][p].empty() ? "none in the header" : j["parts"][p].dump()) + "\n";
    if (j.contains("pair")) out += "pair: " + j["pair"].dump() + "\n";
    return out;
}

void setup(CLI::App& app) {
    auto args = std::make_shared<InspectArgs>();
    auto* cmd = app.add_subcommand("inspect", "Describe an OpenEXR file: parts, views, channels, "
                                              "windows, attributes, deep sample statistics");
    cmd->add_option("file", args->file, "OpenEXR file")->required();
    cmd->add_flag("--json", args->json, "Print JSON instead of text");
    cmd->add_option("--max-memory", args->max_memory,
                    "Memory cap per block of rows read, e.g. 4G, 512M (default 4G)");
    cmd->add_flag("--check", args->check,
                  "Also require the file to be usable as a multirig deep input (a deep part with "
                  "Z and A channels, the --view if given): exit 2 with the reason otherwise");
    cmd->add_option("--view", args->view, "With --check: the view that must be present (left/right)");
    cmd->add_option("--right", args->right,
                    "The right eye's render: also print the pair's rig as multirig reads it "
                    "(interaxial, HIT, focal length)");
    cmd->add_option("--depth-range", args->depth_range,
                    "Z0,Z1: also count the deep samples in depths [Z0, Z1) (e.g. a blend "
                    "interval: 20,60); volume samples count when they overlap it");
    cmd->callback([args]() {
        size_t cap = multirig::parse_byte_size(args->max_memory, "--max-memory");
        std::optional<std::array<double, 2>> range;
        if (!args->depth_range.empty())
            range = multirig::parse_depth_range(args->depth_range, "--depth-range");
        if (args->check) {
            multirig::ReadOptions opt;
            opt.view = args->view;
            opt.max_memory = cap;
            multirig::DeepExrReader reader(args->file, opt);  // throws the reason it is unusable
        }
        multirig::Inspection ins = multirig::inspect_exr(args->file, cap, range);
        const nlohmann::json cameras = cameras_json(*args);
        if (args->json) {
            nlohmann::json j = multirig::to_json(ins);
            j["camera"] = cameras;
            std::cout << j.dump(2) << "\n";
        } else {
            std::cout << multirig::to_text(ins) << cameras_text(cameras);
        }
    });
}

}  // namespace

MULTIRIG_REGISTER_COMMAND(inspect, setup);
