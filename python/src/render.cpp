// render: the procedural deep renders of a scene from every camera of every rig, as
// `multirig render` writes them (render_job.h).
#include <filesystem>
#include <limits>

#include "bindings.h"
#include "multirig/base/error.h"
#include "multirig/render/builtin_scenes.h"
#include "multirig/render/render_job.h"
#include "multirig/render/scene_file.h"
#include "multirig/stereo/rig_config.h"

namespace multirig::python {

namespace {

struct SceneChoice {
    Scene scene;
    std::string label;                      ///< multirig:scene, as the CLI writes it
    const BuiltinScene* builtin = nullptr;
};

// A built-in scene's name, a scene file, or a dict holding what a scene file holds.
SceneChoice scene_arg(py::handle h) {
    SceneChoice c;
    if (py::isinstance<py::dict>(h)) {
        c.scene = parse_scene(to_json(h, "render: scene:"), "render: scene:");
        c.label = "(dict)";
        return c;
    }
    const std::string name = path_arg(h, "render: scene");
    c.builtin = find_builtin_scene(name);
    c.scene = c.builtin ? builtin_scene(name) : load_scene(name);
    c.label = c.builtin ? name : std::filesystem::path(name).filename().string();
    return c;
}

// None (the built-in scene's rigs), a rigs file, or a dict holding what a rigs file holds.
RigSet rigs_arg(py::handle h, const SceneChoice& scene, std::string& where) {
    if (h.is_none()) {
        if (!scene.builtin)
            throw Error("render: rigs", "required when the scene is not built in (built-in "
                                        "scenes: castle, lines, fog)");
        where = "render: rigs";
        return builtin_clipped_rigs(scene.builtin->name);  // as `multirig render` (design.md 2)
    }
    if (py::isinstance<py::dict>(h)) {
        where = "render: rigs:";
        return parse_rig_set(to_json(h, where), where);
    }
    const std::string file = path_arg(h, "render: rigs");
    where = file + ":";
    return load_rig_set(file);
}

// None (the rigs' camera), "WxH" as the CLI's --size, or (width, height).
RigSet sized(RigSet rigs, py::handle h) {
    if (h.is_none()) return rigs;
    int w = 0, hh = 0;
    if (py::isinstance<py::str>(h)) {
        parse_image_size(h.cast<std::string>(), w, hh, "render: size");
    } else if ((py::isinstance<py::tuple>(h) || py::isinstance<py::list>(h)) && py::len(h) == 2) {
        auto t = py::reinterpret_borrow<py::sequence>(h);
        w = int_arg(t[0], "render: size[0]", 1, 65536);
        hh = int_arg(t[1], "render: size[1]", 1, 65536);
    } else {
        throw Error("render: size", "must be None, 'WxH' or (width, height), not " +
                                        type_name(h));
    }
    return scale_rig_set(rigs, w, hh);
}

py::list render(py::object scene_obj, py::object rigs_obj, py::object size, py::object spp,
                py::object seed, py::object out_dir, py::object multiview, py::object threads) {
    const SceneChoice scene = scene_arg(scene_obj);
    DeepRenderFilesOptions o;
    const RigSet rigs = sized(rigs_arg(rigs_obj, scene, o.rigs_where), size);
    o.scene_label = scene.label;
    o.render.spp = int_arg(spp, "render: spp", 1, 1024);
    o.render.seed = uint64_t(int_arg(seed, "render: seed", 0, int(kMaxSeed)));
    o.multiview = bool_arg(multiview, "render: multiview");
    o.render.threads = int_arg(threads, "render: threads", 0, 1 << 16);
    const std::string dir = path_arg(out_dir, "render: out_dir");
    std::vector<RenderedFile> files;
    {
        WithoutGil release;
        files = render_deep_files(scene.scene, rigs, dir, o);
    }
    py::list out;
    for (const auto& f : files) {
        py::dict d;
        d["name"] = f.name;
        d["path"] = f.path;
        d["samples"] = f.samples;
        d["seconds"] = f.seconds;
        out.append(d);
    }
    return out;
}

}  // namespace

void bind_render(py::module_& m) {
    m.def("render", &render, py::arg("scene"), py::arg("rigs") = py::none(),
          py::arg("size") = py::none(), py::arg("spp") = 8, py::arg("seed") = 0,
          py::arg("out_dir") = "multirig-render", py::kw_only(), py::arg("multiview") = false,
          py::arg("threads") = 0,
          R"(Renders deep EXRs of a procedural scene from every camera of every rig, as `multirig render`.

The files are byte for byte the CLI's: out_dir/<rig>.<eye>.exr (with multiview, out_dir/<rig>.exr
holding views left and right), deep scanline, tidy, with the camera and rig as multirig:* header
attributes; each written under a temporary name and renamed when complete.
scene: a built-in scene ("castle", "lines", "fog"), a scene file, or a dict of one (docs/scenes.md).
rigs: None (the built-in scene's), a rigs file, or a dict of one ({"camera": ..., "rigs": [...]}).
size: None (the rigs' camera), "WxH" or (width, height): the camera scaled to keep the framing.
spp: jittered rays per pixel; seed: the jitter's (same seed, same files).
threads: 0 = the CPUs this process may use. Releases the GIL while rendering.
Returns one dict per file written: name, path, samples, seconds.)");
}

}  // namespace multirig::python
