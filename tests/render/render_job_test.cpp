// Rendering to files (render_job.h): names, header attributes, multi-view parts, the pixels of the
// streamed files against one render_deep call over the whole frame, and bad rig names.
#include "multirig/render/render_job.h"

#include <Imath/half.h>
#include <OpenEXR/ImfAttribute.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "multirig/base/error.h"
#include "multirig/io/exr_reader.h"
#include "multirig/render/builtin_scenes.h"
#include "support/test_support.h"

namespace multirig {
namespace {

namespace fs = std::filesystem;

// fog has volumes (ZBack) and 70 rows: three blocks of kRenderBlockRows, the last one short.
RigSet small_rigs() { return scale_rig_set(builtin_rigs("fog"), 96, 70); }

DeepRenderFilesOptions options() {
    DeepRenderFilesOptions o;
    o.scene_label = "fog";
    o.render.spp = 2;
    o.render.seed = 5;
    o.render.threads = 2;
    return o;
}

const Imf::DoubleAttribute* number(const Imf::Header& h, const char* name) {
    return h.findTypedAttribute<Imf::DoubleAttribute>(name);
}

// The file's samples equal one render_deep of the whole frame (colour and A narrowed to half as
// the writer stores them; Z and ZBack are float).
void expect_same_samples(const DeepRows& file, const DeepRows& direct) {
    ASSERT_EQ(file.offsets, direct.offsets);
    ASSERT_EQ(file.channels.size(), direct.channels.size());
    for (const DeepChannel& d : direct.channels) {
        const int c = file.find(d.spec.name);
        ASSERT_GE(c, 0) << d.spec.name;
        const auto& got = file.channels[size_t(c)].values;
        ASSERT_EQ(got.size(), d.values.size());
        for (size_t i = 0; i < got.size(); ++i) {
            const float want =
                d.spec.type == SampleType::Half ? float(half(d.values[i])) : d.values[i];
            ASSERT_EQ(got[i], want) << d.spec.name << " sample " << i;
        }
    }
}

TEST(RenderJob, DeepFilesAreTheRendersWithTheirAttributes) {
    test::TempDir tmp;
    const Scene scene = builtin_scene("fog");
    const RigSet rigs = small_rigs();
    DeepRenderFilesOptions o = options();
    std::vector<std::string> started;
    o.progress.started = [&](const std::string& name) { started.push_back(name); };
    const fs::path dir = tmp / "out" / "renders";  // made with its parents
    const std::vector<RenderedFile> files = render_deep_files(scene, rigs, dir, o);

    const std::vector<std::string> names = deep_render_file_names(rigs, false);
    EXPECT_EQ(names, (std::vector<std::string>{"fg.left.exr", "fg.right.exr", "bg.left.exr",
                                               "bg.right.exr"}));
    EXPECT_EQ(started, names);
    ASSERT_EQ(files.size(), names.size());
    EXPECT_EQ(test::list_dir(dir).size(), names.size());  // no temporary file left
    const Bounds frame{0, 0, rigs.camera.width, rigs.camera.height};
    for (size_t k = 0; k < files.size(); ++k) {
        const Rig& rig = rigs.rigs[k / 2];
        const Eye eye = eye_at(int(k % 2));
        EXPECT_EQ(files[k].name, names[k]);
        const DeepRows direct = render_deep(scene, rigs.camera, rig, eye, frame, o.render);
        EXPECT_EQ(files[k].samples, direct.total_samples());
        expect_same_samples(read_deep_exr(files[k].path), direct);

        Imf::MultiPartInputFile in(files[k].path.c_str());
        const Imf::Header& h = in.header(0);
        ASSERT_NE(number(h, "multirig:convergence"), nullptr);
        EXPECT_DOUBLE_EQ(number(h, "multirig:convergence")->value(), rig.convergence(rigs.camera));
        EXPECT_DOUBLE_EQ(number(h, "multirig:hit_px")->value(), rig.hit_px);
        EXPECT_DOUBLE_EQ(number(h, "multirig:focal_px")->value(), rigs.camera.focal_px);
        EXPECT_EQ(h.typedAttribute<Imf::StringAttribute>("multirig:eye").value(), to_string(eye));
        EXPECT_EQ(h.typedAttribute<Imf::StringAttribute>("multirig:seed").value(), "5");
    }
}

TEST(RenderJob, MultiViewFileHoldsBothEyesAndConvergenceCanBeLeftOut) {
    test::TempDir tmp;
    const Scene scene = builtin_scene("fog");
    const RigSet rigs = small_rigs();
    DeepRenderFilesOptions o = options();
    o.multiview = true;
    o.convergence_attribute = false;
    const std::vector<RenderedFile> files = render_deep_files(scene, rigs, tmp.path(), o);
    ASSERT_EQ(files.size(), 2u);
    EXPECT_EQ(files[0].name, "fg.exr");
    const Bounds frame{0, 0, rigs.camera.width, rigs.camera.height};
    Imf::MultiPartInputFile in(files[0].path.c_str());
    ASSERT_EQ(in.parts(), 2);
    for (int e = 0; e < 2; ++e) {
        EXPECT_EQ(number(in.header(e), "multirig:convergence"), nullptr);
        EXPECT_EQ(in.header(e).findTypedAttribute<Imf::StringAttribute>("multirig:eye"), nullptr);
        ReadOptions ro;
        ro.view = to_string(eye_at(e));
        expect_same_samples(
            read_deep_exr(files[0].path, ro),
            render_deep(scene, rigs.camera, rigs.rigs[0], eye_at(e), frame, o.render));
    }
}

TEST(RenderJob, RigNameThatIsNoFileNameMakesNothing) {
    test::TempDir tmp;
    RigSet rigs = small_rigs();
    rigs.rigs[1].name = "../bg";
    DeepRenderFilesOptions o = options();
    o.rigs_where = "rigs.json:";
    try {
        render_deep_files(builtin_scene("fog"), rigs, tmp / "out", o);
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_EQ(e.where(), "rigs.json: rigs[1].name");
    }
    EXPECT_FALSE(fs::exists(tmp / "out"));
}

}  // namespace
}  // namespace multirig
