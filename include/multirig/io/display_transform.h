// The display transform of every preview a person looks at (PNG previews, the demo's crops, the
// report's thumbnails): scene-linear RGB in, display-referred RGB out, as a studio views its
// renders through its OpenColorIO config (a display, a view, the renders' colour space).
//
// Without a config it is multirig's own sRGB curve (IEC 61966-2-1), which previews have always
// used, pixel for pixel. With one, an OpenColorIO 2.1 CPU processor, optimised, made once per
// run (DisplayTransform::open) and applied to rows in place; apply() is thread-safe, so rows
// may be transformed in parallel. Encoders quantise what comes out (png_writer.h); the transform
// is an image operation apart from them, as OpenImageIO's ociodisplay is.
//
// Values in are straight (not premultiplied) colour or premultiplied colour over black, which are
// the same thing for an opaque preview; a writer with alpha divides by it first.
#pragma once

#include <memory>
#include <string>

namespace multirig {

/// What a preview is viewed through. Empty fields take the config's defaults: its default
/// display, that display's default view, and the `scene_linear` role as the renders' colour
/// space. No config: multirig's sRGB curve (display, view and colorspace must then be empty).
struct DisplaySettings {
    std::string config;  ///< an OpenColorIO config file ("" = none)
    std::string display, view, colorspace;
    std::string where;  ///< where the settings were given, for messages ("shot.json: output.ocio")
    std::string config_where;  ///< where the config file was given ("--ocio", "$OCIO", ...)
};

/// The config of a run, in the order a studio expects: the command's --ocio, else the shot's
/// output.ocio.config, else the OCIO environment variable (passed in: the library reads no
/// environment). The shot's display, view and colorspace are kept whichever config is used.
DisplaySettings choose_display_settings(const std::string& ocio_option, DisplaySettings shot,
                                        const char* ocio_environment);

class DisplayTransform {
  public:
    /// multirig's own sRGB curve.
    DisplayTransform();
    /// Opens the config and makes its processor. Error(file or where, ...) for an unreadable
    /// config, or an unknown display, view or colour space (naming the value and the choices).
    static DisplayTransform open(const DisplaySettings& settings);

    /// `n` interleaved RGB triples, in place. Thread-safe.
    void apply(float* rgb, size_t n) const;
    /// `n` interleaved linear RGB triples as 8-bit display codes into `out` (3 n bytes): the
    /// codes of apply() then quantise_8bit (png_writer.h), exactly. multirig's curve takes them
    /// from srgb_table() (no std::pow per value); an OpenColorIO processor transforms `rgb` in
    /// place first. Thread-safe.
    void encode_8bit(float* rgb, size_t n, unsigned char* out) const;
    /// What the transform is, for the PNG's text and the report: "sRGB (multirig's curve)" or
    /// "OpenColorIO display 'monitor', view 'gamma22', from 'linear' (config ...)".
    const std::string& description() const;
    /// True for multirig's own sRGB curve.
    bool builtin() const;

    struct Impl;

  private:
    std::shared_ptr<const Impl> impl_;
};

}  // namespace multirig
