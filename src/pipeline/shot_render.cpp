#include "multirig/pipeline/shot_render.h"

#include <array>
#include <filesystem>
#include <set>

#include "multirig/base/error.h"
#include "multirig/pipeline/frame_pattern.h"

namespace multirig {
namespace fs = std::filesystem;

namespace {

// The one file of each eye of rig k (a multi-view file: the same name twice).
std::array<std::string, 2> eye_files(const Shot& shot, size_t k) {
    std::array<std::string, 2> files;
    for (int e = 0; e < 2; ++e) {
        const EyeInputs& in = shot.rigs[k].eyes[e];
        const std::string where = json_path(
            shot.file + ":", "rigs[" + std::to_string(k) + "]." + (in.view.empty()
                                                                      ? to_string(eye_at(e))
                                                                      : std::string("views")));
        if (in.passes.size() != 1)
            throw Error(where, "has " + std::to_string(in.passes.size()) +
                                   " passes: render --shot writes one file per eye");
        files[size_t(e)] = in.passes[0];
    }
    return files;
}

}  // namespace

std::vector<ShotRenders> shot_render_targets(const Shot& shot, const std::vector<int>& frames) {
    if (!shot.camera)
        throw Error(json_path(shot.file + ":", "camera"),
                    "missing: render --shot makes the renders, so the shot must give the camera");
    for (size_t k = 0; k < shot.rigs.size(); ++k)
        if (!shot.rigs[k].given)
            throw Error(json_path(shot.file + ":", "rigs[" + std::to_string(k) + "]"),
                        "gives no interaxial: render --shot makes the renders, so the shot must "
                        "give every rig's values");
    std::vector<ShotRenders> out;
    std::set<std::string> named;  // absolute and normal, so that two spellings are one file
    for (int frame : frames) {
        const Shot at = shot_values_at(shot, frame);
        ShotRenders& fr = out.emplace_back();
        fr.frame = frame;
        fr.rigs.camera = *shot.camera;
        fr.rigs.rigs = at.rig_list();
        fr.rigs.clips = clip_planes_of_blends(at.blends);
        for (size_t k = 0; k < shot.rigs.size(); ++k) {
            const auto files = eye_files(shot, k);
            const bool multiview = !shot.rigs[k].eyes[0].view.empty();
            std::vector<std::vector<Eye>> eyes;
            if (multiview)
                eyes.push_back({Eye::Left, Eye::Right});
            else
                eyes = {{Eye::Left}, {Eye::Right}};
            for (size_t f = 0; f < eyes.size(); ++f) {
                const std::string path = shot.name_at(files[f], frame);
                const std::string key = fs::absolute(path).lexically_normal().string();
                if (!named.insert(key).second)
                    throw Error(path, "named twice among the renders of the shot (two rigs or "
                                      "eyes, or one name without a frame pattern over several "
                                      "frames)");
                fr.targets.push_back({k, eyes[f], path, path});
            }
        }
    }
    return out;
}

}  // namespace multirig
