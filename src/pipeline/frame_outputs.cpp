#include "multirig/pipeline/frame_outputs.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string_view>

#include "multirig/base/error.h"
#include "multirig/base/json.h"
#include "multirig/base/parallel_rows.h"
#include "multirig/deep/deep_sample_rules.h"
#include "multirig/io/exr_writer.h"
#include "multirig/io/output_file.h"
#include "multirig/pipeline/frame_pattern.h"
#include "multirig/pipeline/stereo_preview.h"
#include "multirig/pipeline/stereo_qc.h"

namespace multirig {
namespace fs = std::filesystem;

namespace {

ExrAttributes output_attributes(const Shot& shot, const Imf::Header* pass_on,
                                const std::string& eye, const FloatingWidths* window) {
    ExrAttributes a;
    a.pass_on = pass_on;
    a.strings["multirig:version"] = MULTIRIG_VERSION;
    a.strings["multirig:shot"] = shot.file;
    if (!eye.empty()) a.strings["multirig:eye"] = eye;
    a.numbers["multirig:focal_px"] = shot_camera(shot).focal_px;
    for (size_t k = 0; k < shot.rigs.size(); ++k) {
        const Rig& rig = shot.rigs[k].rig;
        std::string p = "multirig:rig" + std::to_string(k) + ".";
        a.strings[p + "name"] = rig.name;
        a.numbers[p + "interaxial"] = rig.interaxial;
        a.numbers[p + "hit_px"] = rig.hit_px;
    }
    for (size_t m = 0; m < shot.blends.size(); ++m) {
        const BlendSettings& b = shot.blends[m];
        std::string p = "multirig:blend" + std::to_string(m) + ".";
        a.numbers[p + "start"] = b.start;
        a.numbers[p + "end"] = b.end;
        a.strings[p + "shape"] = to_string(b.shape);
        a.numbers[p + "ratio"] = b.ratio;
        a.numbers[p + "tension"] = b.tension;
        a.strings[p + "alpha"] = to_string(b.alpha);
        a.strings[p + "weights"] = to_string(b.weights);
        a.strings[p + "resample"] = to_string(b.resample);
        a.strings[p + "visibility"] = b.visibility ? "true" : "false";
    }
    // The stereo QC: the limits now, the figures once the frame is composited (finish()).
    a.strings["multirig:qc.limits"] = shot.qc.to_string();
    for (const std::string& n : FrameQc::header_number_names()) a.numbers[n] = QcLimits::kNone;
    if (window) {
        a.strings["multirig:floating_window"] = shot.output.floating_window.to_string();
        a.numbers["multirig:masked_left_px"] = window->left_px;
        a.numbers["multirig:masked_right_px"] = window->right_px;
    } else {
        a.strings["multirig:floating_window"] = "not applied: the deep output is left as it is";
    }
    return a;
}

std::string with_suffix(const std::string& path, const std::string& suffix) {
    fs::path p(path);
    return (p.parent_path() / (p.stem().string() + suffix + p.extension().string())).string();
}

}  // namespace

std::vector<std::string> OutputPlan::files() const {
    std::vector<std::string> out;
    for (int e = 0; e < 2; ++e)
        for (const std::string* f : {&flat[size_t(e)], &deep[size_t(e)]})
            if (!f->empty()) out.push_back(*f);
    if (!stereo.empty()) out.push_back(stereo);
    if (!preview.empty()) {
        out.push_back(StereoPreviewWriter::sbs_path(preview));
        out.push_back(StereoPreviewWriter::anaglyph_path(preview));
    }
    return out;
}

std::vector<std::string> OutputPlan::keys() const {
    std::vector<std::string> out;
    const char* eyes[2] = {"output.left", "output.right"};
    for (size_t e = 0; e < 2; ++e) {
        if (!flat[e].empty()) out.push_back(eyes[e]);
        if (!deep[e].empty()) out.push_back(std::string(eyes[e]) + " (its deep file)");
    }
    if (!stereo.empty()) out.push_back("output.stereo");
    if (!preview.empty()) {
        out.push_back("output.preview (side by side)");
        out.push_back("output.preview (anaglyph)");
    }
    return out;
}

ShotFiles shot_files(const Shot& shot, int frame) {
    ShotFiles f;
    const std::string root = shot.file + ":";
    f.inputs.push_back({shot.file, shot.file, shot.file});
    for (size_t k = 0; k < shot.rigs.size(); ++k) {
        const std::string rig = "rigs[" + std::to_string(k) + "].";
        for (size_t e = 0; e < 2; ++e) {
            const EyeInputs& in = shot.rigs[k].eyes[e];
            const std::string key = in.view.empty() ? (e == 0 ? "left" : "right") : "views";
            for (const std::string& pass : in.passes)
                f.inputs.push_back({json_path(root, rig + key), shot.name_at(pass, frame), pass});
        }
    }
    // The plan of the patterns themselves (no frame) names each file as the shot spells it.
    const OutputPlan plan = plan_outputs(shot, frame);
    const std::vector<std::string> files = plan.files(), keys = plan.keys(),
                                   patterns = plan_outputs(shot, std::nullopt).files();
    for (size_t i = 0; i < files.size(); ++i)
        f.outputs.push_back({json_path(root, keys[i]), files[i], patterns[i]});
    return f;
}

namespace {
// One of a shot's file names as every frame spells it, its frame token split out where the frame
// job finds it (none: the same file at every frame). The folder before the token is made
// absolute and lexically normal, so that two spellings of one folder meet; the rest stays as
// written (a folder name after the token is part of every frame's name).
struct FrameName {
    const NamedFile* file;
    std::string fixed;
    std::optional<FramePattern> pattern;
};

// A name made absolute and lexically normal.
std::string normal_name(const std::string& name) {
    return fs::absolute(name).lexically_normal().string();
}

std::string normal_folder(const std::string& folder) {
    if (folder.empty()) return fs::absolute(".").lexically_normal().string();
    std::string n = fs::absolute(folder).lexically_normal().string();
    if (n.back() != '/') n += '/';
    return n;
}

FrameName frame_name(const Shot& shot, const NamedFile& f) {
    const std::string& spelled = f.shown.empty() ? f.path : f.shown;
    std::optional<FramePattern> p = split_frame_pattern(spelled, shot.literal_length(spelled));
    if (!p) return {&f, normal_name(spelled), std::nullopt};
    const size_t slash = p->prefix.rfind('/');
    const size_t cut = slash == std::string::npos ? 0 : slash + 1;
    p->prefix = normal_folder(p->prefix.substr(0, cut)) + p->prefix.substr(cut);
    return {&f, {}, std::move(p)};
}

// The frames of a run, sorted, each once.
std::vector<int> distinct_frames(std::vector<int> frames) {
    std::sort(frames.begin(), frames.end());
    frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
    return frames;
}

bool in_frames(const std::optional<int>& f, const std::vector<int>& frames) {
    return f && std::binary_search(frames.begin(), frames.end(), *f);
}

// Whether `extra` can be written by a frame number: digits, a sign first when `signed_start`.
bool frame_digits(std::string_view extra, bool signed_start) {
    for (size_t k = 0; k < extra.size(); ++k)
        if (!std::isdigit(static_cast<unsigned char>(extra[k])) &&
            !(signed_start && k == 0 && extra[k] == '-'))
            return false;
    return true;
}

// Whether a's and b's names can meet at two different frames. With the same prefix and suffix
// they meet at one frame only (the digits then say the same number), which each frame's own
// check finds; otherwise the longer prefix must be the shorter one and digits, and so must the
// suffixes be (a "1###" beside a "####").
bool may_meet_across_frames(const FramePattern& a, const FramePattern& b) {
    if (a.prefix == b.prefix && a.suffix == b.suffix) return false;
    const bool a_short = a.prefix.size() <= b.prefix.size();
    const std::string& sp = a_short ? a.prefix : b.prefix;
    const std::string& lp = a_short ? b.prefix : a.prefix;
    if (lp.compare(0, sp.size(), sp) != 0 || !frame_digits(std::string_view(lp).substr(sp.size()), true))
        return false;
    const bool a_shorter = a.suffix.size() <= b.suffix.size();
    const std::string& ss = a_shorter ? a.suffix : b.suffix;
    const std::string& ls = a_shorter ? b.suffix : a.suffix;
    return ls.compare(ls.size() - ss.size(), ss.size(), ss) == 0 &&
           frame_digits(std::string_view(ls).substr(0, ls.size() - ss.size()), false);
}

// "rigs[0].left of frame 1002", without the shot file both names share.
std::string frame_label(const Shot& shot, const FrameName& n, std::optional<int> frame) {
    const std::string root = shot.file + ": ";
    std::string w = n.file->where;
    if (w.compare(0, root.size(), root) == 0) w.erase(0, root.size());
    return frame ? w + " of frame " + std::to_string(*frame) : w;
}

Error refused(const FrameName& out, int frame, const std::string& name, const std::string& what) {
    return Error(out.file->where + " of frame " + std::to_string(frame),
                 "'" + printable(name) + "' " + what);
}

const char* const kReplacesInput = ": an output never replaces an input";
const char* const kReplacesOutput = ": one output would replace the other";
}  // namespace

void check_frame_range_files(const Shot& shot, const std::vector<int>& run) {
    const std::vector<int> frames = distinct_frames(run);
    if (frames.size() < 2) return;
    const ShotFiles files = shot_files(shot, frames.front());
    std::vector<FrameName> outputs, inputs;
    for (const NamedFile& f : files.inputs) inputs.push_back(frame_name(shot, f));
    for (const NamedFile& f : files.outputs) {
        outputs.push_back(frame_name(shot, f));
        if (!outputs.back().pattern)
            throw Error(f.where, "'" + printable(f.shown) + "' has no frame pattern (#### or %04d), " +
                                     "and each of the " + std::to_string(frames.size()) +
                                     " frames would replace the one before");
    }
    // Frame by frame only for the pairs of names that may meet (rare): the cost stays that of
    // the names, whatever the frame count.
    const auto each_frame = [&](const FrameName& o, const FrameName& other, bool input) {
        for (int f : frames) {
            const std::string name = expand_frame(*o.pattern, f);
            const std::optional<int> g = frame_of_name(*other.pattern, name);
            if (in_frames(g, frames) && (input || *g != f))
                throw refused(o, f, name, (input ? "is the input " : "is also ") +
                                              frame_label(shot, other, g) +
                                              (input ? kReplacesInput : kReplacesOutput));
        }
    };
    for (const FrameName& o : outputs) {
        for (const FrameName& in : inputs) {
            if (!in.pattern) {  // one file: the output names it at one frame at most
                const std::optional<int> f = frame_of_name(*o.pattern, in.fixed);
                if (in_frames(f, frames))
                    throw refused(o, *f, in.fixed,
                                  "is the input " + frame_label(shot, in, std::nullopt) +
                                      kReplacesInput);
            } else if (may_meet_across_frames(*o.pattern, *in.pattern)) {
                each_frame(o, in, true);
            }
        }
        for (const FrameName& other : outputs)
            if (&other != &o && may_meet_across_frames(*o.pattern, *other.pattern))
                each_frame(o, other, false);
    }
}

void check_range_side_file(const Shot& shot, const std::vector<int>& run, const NamedFile& file) {
    const std::vector<int> frames = distinct_frames(run);
    if (frames.empty()) return;
    // As written: a '#' in this name is no frame pattern (it is written once).
    const std::string name = normal_name(file.path);
    const ShotFiles files = shot_files(shot, frames.front());
    for (const bool input : {true, false})
        for (const NamedFile& f : input ? files.inputs : files.outputs) {
            const FrameName n = frame_name(shot, f);
            const std::optional<int> g =
                n.pattern ? frame_of_name(*n.pattern, name)
                          : (n.fixed == name ? std::optional<int>(frames.front()) : std::nullopt);
            if (!in_frames(g, frames)) continue;
            const std::string label = frame_label(shot, n, n.pattern ? g : std::nullopt);
            throw Error(file.where, "'" + printable(file.path) + "' is " +
                                        (input ? "the input " + label + kReplacesInput
                                               : label + kReplacesOutput));
        }
}

void check_side_output(const Shot& shot, int frame, const std::string& path,
                       std::initializer_list<const char*> extensions, const std::string& where) {
    check_output_name(path, extensions, where);
    check_distinct_files({{where, path, path}}, shot_files(shot, frame).inputs);
}

OutputPlan plan_outputs(const Shot& shot, std::optional<int> frame) {
    const ShotOutput& output = shot.output;
    auto name = [&](const std::string& pattern) {
        return frame ? shot.name_at(pattern, *frame) : pattern;
    };
    OutputPlan plan;
    const std::string* flat_names[2] = {&output.left, &output.right};
    for (size_t e = 0; e < 2; ++e) {
        if (flat_names[e]->empty()) continue;
        plan.flat[e] = name(*flat_names[e]);
        if (output.deep) plan.deep[e] = with_suffix(plan.flat[e], ".deep");
    }
    if (!output.stereo.empty()) plan.stereo = name(output.stereo);
    if (!output.preview.empty()) plan.preview = name(output.preview);
    return plan;
}

FrameOutputs::FrameOutputs(const OutputPlan& plan, const Shot& shot, const FrameChannels& channels,
                           const std::array<const Imf::Header*, 2>& pass_on,
                           const DisplayTransform& transform, int threads, FloatingWidths window) {
    const Bounds display{0, 0, shot_camera(shot).width, shot_camera(shot).height};
    for (size_t e = 0; e < 2; ++e) {
        if (plan.flat[e].empty()) continue;
        const std::string eye = to_string(eye_at(int(e)));
        flat_[e] = std::make_unique<FlatExrWriter>(
            plan.flat[e], display, display, channels.flat,
            output_attributes(shot, pass_on[e], eye, &window), threads);
        if (!plan.deep[e].empty())
            deep_[e] = std::make_unique<DeepExrWriter>(
                plan.deep[e], display, display, channels.deep,
                output_attributes(shot, pass_on[e], eye, nullptr), true);
    }
    if (!plan.stereo.empty())
        stereo_ =
            std::make_unique<MultiViewExrWriter>(plan.stereo, display, display, channels.flat,
                                                 output_attributes(shot, pass_on[0], "", &window));
    if (!plan.preview.empty())
        preview_ = std::make_unique<StereoPreviewWriter>(plan.preview, display.width(),
                                                         display.height(), transform, threads);
}

FrameOutputs::~FrameOutputs() = default;

void FrameOutputs::write_block(const std::array<Compositor::EyeRows, 2>& out, int threads) {
    parallel_rows(0, 6, threads, [&](int task) {
        const size_t e = size_t(task % 2);
        switch (task) {
            case 0:
            case 1:
                if (flat_[e]) flat_[e]->write_rows(out[e].flat);
                break;
            case 2:
            case 3:
                // The cast ray's samples are sorted; where both rigs' volumes overlap in a
                // blend they are not yet tidy, and the file says TIDY: make them so.
                if (deep_[e] && out[e].deep) {
                    const DeepRows& d = *out[e].deep;
                    if (is_tidy(d))
                        deep_[e]->write_rows(d);
                    else
                        deep_[e]->write_rows(make_tidy(d, 1));
                }
                break;
            case 4:
                if (stereo_) stereo_->write_rows(out[0].flat, out[1].flat);
                break;
            case 5:
                if (preview_) preview_->write_rows(out[0].flat, out[1].flat);
                break;
        }
    });
}

void FrameOutputs::finish(const std::map<std::string, double>& qc) {
    for (size_t e = 0; e < 2; ++e) {
        if (flat_[e]) flat_[e]->close();
        if (deep_[e]) deep_[e]->close();
    }
    if (stereo_) stereo_->close();
    if (preview_) preview_->close();
    for (size_t e = 0; e < 2; ++e) {
        if (flat_[e]) flat_[e]->patch_doubles(qc);
        if (deep_[e]) deep_[e]->patch_doubles(qc);
    }
    if (stereo_) stereo_->patch_doubles(qc);
    for (size_t e = 0; e < 2; ++e) {
        if (flat_[e]) flat_[e]->finish();
        if (deep_[e]) deep_[e]->finish();
    }
    if (stereo_) stereo_->finish();
    if (preview_) preview_->finish();
}

}  // namespace multirig
