#include "multirig/io/display_transform.h"

#include <OpenColorIO/OpenColorIO.h>

#include <filesystem>
#include <functional>
#include <vector>

#include "multirig/base/error.h"
#include "multirig/io/png_writer.h"

namespace multirig {
namespace OCIO = OCIO_NAMESPACE;
namespace fs = std::filesystem;

struct DisplayTransform::Impl {
    enum class Kind { Srgb, Ocio } kind = Kind::Srgb;
    std::string description;
    OCIO::ConstCPUProcessorRcPtr cpu;
};

namespace {

const std::shared_ptr<const DisplayTransform::Impl>& srgb_impl() {
    static const auto impl = [] {
        auto m = std::make_shared<DisplayTransform::Impl>();
        m->description = "sRGB (IEC 61966-2-1, multirig's curve; no OpenColorIO config)";
        return std::shared_ptr<const DisplayTransform::Impl>(m);
    }();
    return impl;
}

// "'a', 'b', 'c'": the choices a config offers, for a message.
std::string choices(int count, const std::function<const char*(int)>& name) {
    std::string out;
    for (int i = 0; i < count; ++i)
        out.append(i ? ", '" : "'").append(printable(name(i) ? name(i) : "")).append("'");
    return out.empty() ? "none" : out;
}

OCIO::ConstConfigRcPtr open_config(const DisplaySettings& s) {
    std::error_code ec;
    if (!fs::exists(s.config, ec))
        throw Error(s.config, "no such OpenColorIO config (" + s.config_where + ")");
    if (!fs::is_regular_file(s.config, ec))
        throw Error(s.config, "not a regular file (an OpenColorIO config, " + s.config_where + ")");
    try {
        return OCIO::Config::CreateFromFile(s.config.c_str());
    } catch (const OCIO::Exception& e) {
        throw Error(s.config, "cannot read this OpenColorIO config: " + printable(e.what()));
    }
}

std::string checked_display(const OCIO::Config& c, const DisplaySettings& s) {
    if (s.display.empty()) return c.getDefaultDisplay();
    for (int i = 0; i < c.getNumDisplays(); ++i)
        if (s.display == c.getDisplay(i)) return s.display;
    throw Error(s.where + ".display",
                "'" + printable(s.display) + "' is not a display of " + s.config +
                    " (its displays: " +
                    choices(c.getNumDisplays(), [&](int i) { return c.getDisplay(i); }) + ")");
}

std::string checked_view(const OCIO::Config& c, const std::string& display,
                         const DisplaySettings& s) {
    if (s.view.empty()) return c.getDefaultView(display.c_str());
    const int n = c.getNumViews(display.c_str());
    for (int i = 0; i < n; ++i)
        if (s.view == c.getView(display.c_str(), i)) return s.view;
    throw Error(s.where + ".view",
                "'" + printable(s.view) + "' is not a view of display '" + printable(display) +
                    "' in " + s.config + " (its views: " +
                    choices(n, [&](int i) { return c.getView(display.c_str(), i); }) + ")");
}

std::string checked_colorspace(const OCIO::Config& c, const DisplaySettings& s) {
    auto all = [&] {
        return choices(c.getNumColorSpaces(), [&](int i) { return c.getColorSpaceNameByIndex(i); });
    };
    if (s.colorspace.empty()) {
        const OCIO::ConstColorSpaceRcPtr cs = c.getColorSpace(OCIO::ROLE_SCENE_LINEAR);
        if (!cs)
            throw Error(s.config,
                        "has no scene_linear role: give output.ocio.colorspace, one of " + all());
        return cs->getName();
    }
    if (!c.getColorSpace(s.colorspace.c_str()))
        throw Error(s.where + ".colorspace", "'" + printable(s.colorspace) +
                                                 "' is not a colour space of " + s.config +
                                                 " (its colour spaces: " + all() + ")");
    return s.colorspace;
}

}  // namespace

DisplaySettings choose_display_settings(const std::string& ocio_option, DisplaySettings shot,
                                        const char* ocio_environment) {
    if (!ocio_option.empty()) {
        shot.config = ocio_option;
        shot.config_where = "--ocio";
    } else if (shot.config.empty() && ocio_environment && *ocio_environment) {
        shot.config = ocio_environment;
        shot.config_where = "$OCIO";
    }
    return shot;
}

DisplayTransform::DisplayTransform() : impl_(srgb_impl()) {}

DisplayTransform DisplayTransform::open(const DisplaySettings& s) {
    if (s.config.empty()) {
        for (const std::string* field : {&s.display, &s.view, &s.colorspace})
            if (!field->empty())
                throw Error(s.where,
                            "names a display, view or colour space but no config (give "
                            "output.ocio.config, --ocio or $OCIO)");
        return DisplayTransform();
    }
    const OCIO::ConstConfigRcPtr config = open_config(s);
    const std::string display = checked_display(*config, s);
    const std::string view = checked_view(*config, display, s);
    const std::string colorspace = checked_colorspace(*config, s);
    auto m = std::make_shared<Impl>();
    m->kind = Impl::Kind::Ocio;
    try {
        OCIO::DisplayViewTransformRcPtr t = OCIO::DisplayViewTransform::Create();
        t->setSrc(colorspace.c_str());
        t->setDisplay(display.c_str());
        t->setView(view.c_str());
        m->cpu = config->getProcessor(t)->getOptimizedCPUProcessor(OCIO::OPTIMIZATION_DEFAULT);
    } catch (const OCIO::Exception& e) {
        throw Error(s.config, "display '" + printable(display) + "', view '" + printable(view) +
                                  "': " + printable(e.what()));
    }
    m->description = "OpenColorIO display '" + display + "', view '" + view + "', from '" +
                     colorspace + "' (config " + s.config + ")";
    DisplayTransform out;
    out.impl_ = std::move(m);
    return out;
}

void DisplayTransform::apply(float* rgb, size_t n) const {
    switch (impl_->kind) {
        case Impl::Kind::Srgb:
            for (size_t i = 0; i < 3 * n; ++i) rgb[i] = srgb_encode(rgb[i]);
            return;
        case Impl::Kind::Ocio:
            // One row at a time: OpenColorIO's packed description takes a long width.
            OCIO::PackedImageDesc image(rgb, long(n), 1, 3);
            impl_->cpu->apply(image);
            return;
    }
}

void DisplayTransform::encode_8bit(float* rgb, size_t n, unsigned char* out) const {
    if (builtin()) {
        const Srgb8Table& table = srgb_table();
        for (size_t i = 0; i < 3 * n; ++i) out[i] = table(rgb[i]);
        return;
    }
    apply(rgb, n);
    for (size_t i = 0; i < 3 * n; ++i) out[i] = quantise_8bit(rgb[i]);
}

const std::string& DisplayTransform::description() const { return impl_->description; }

bool DisplayTransform::builtin() const { return impl_->kind == Impl::Kind::Srgb; }

}  // namespace multirig
