// What `multirig tune` does for its page (docs/tune.md), without the HTTP (tune_server.h): the
// renders of the frames around the current one read once and kept (tune_frames.h: a few frames,
// read in the background), recomposited with the blend values the page sends, through the same
// Compositor as `multirig composite`, so that a full image is the CLI's bit for bit. Each frame
// composites with its own camera and rigs (pipeline/frame_rigs.h).
//
//   values (JSON) -> check: each blend through the shot's own parser (parse_blend_settings,
//   validate_blends) and analyze's p_c(z) (a tension that reverses depth is refused, with the
//   range that does not) -> composite: every row, or every k-th (each row is its own slice, so
//   a preview's rows are exact), masked with the shot's output.floating_window as the frame
//   job masks it -> view: the display-referred RGBA the page draws.
//
// Save writes the changed blend keys back into the shot file (other keys and their order kept,
// a temporary file renamed into place); Save as writes a new shot file beside it under the output
// rules (never one of the shot's inputs or outputs).
//
// Thread safety: check(), draft_save() and the const accessors may run on any thread at once;
// composite(), view() of a composite and save() one at a time (the server holds its lock).
// Memory: the kept frames' samples (at most kTuneKeptFrames frames), plus at most
// kTuneCachedImages whole-frame composites.
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "multirig/app/tune/tune_frames.h"
#include "multirig/app/tune/tune_keys.h"
#include "multirig/app/tune/tune_qc.h"
#include "multirig/pipeline/frame_session.h"

namespace multirig {

/// What the page shows of a composite (docs/tune.md, "Views").
enum class TuneView {
    Anaglyph,    ///< red/cyan, as the anaglyph preview
    SideBySide,  ///< left | right (the page's wiggle alternates its halves)
    Left,
    Right,
    Difference,  ///< |tuned - hard cut at mid-blend| of the left eye, as shown, x4
    Parallax,    ///< the parallax channel of the left eye as a heat map (blue: in front)
};
const char* to_string(TuneView view);
/// "anaglyph", "sbs", "left", "right", "difference", "parallax"; Error(where, ...) otherwise.
TuneView parse_tune_view(const std::string& text, const std::string& where);

/// A value the shot file would refuse: the control it belongs to ("blends[0].start",
/// "blends[0]" for the blend as a whole, "blends" for the list) and the parser's own message.
struct TuneRefusal {
    std::string field, message;
};

struct TuneCheck {
    int frame = 0;                      ///< the frame they are for (the values' "frame")
    std::vector<BlendSettings> blends;  ///< the values at that frame (keys evaluated), when ok()
    std::vector<ShotKey> keys;          ///< the blends' keys (the values' "keys", else the file's)
    nlohmann::json curves;              ///< key_curves_json of every key, the rigs' included
    std::vector<TuneRefusal> refusals;
    /// analysis_json of the values (p_c(z) of each blend, the rigs' clipping planes); null when
    /// they do not parse or validate.
    nlohmann::json analysis;
    /// The frame's rigs (name, interaxial, convergence or null, hit_px); null when the frame's
    /// renders cannot be read.
    nlohmann::json rigs;
    bool ok() const { return refusals.empty(); }
};

/// A view as the page draws it: 8-bit RGBA, straight alpha 255, rows top to bottom.
struct TuneImage {
    int width = 0, height = 0;
    std::vector<unsigned char> rgba;
    /// TuneView::Parallax: the legend's range in pixels (the map is symmetric, [-max, max]).
    double parallax_max = 0;
};

/// Whole-frame composites a session keeps (the current values and the hard cut of Difference).
inline constexpr size_t kTuneCachedImages = 2;

class TuneSession {
  public:
    /// Loads the shot (Error as load_shot), reads and keeps `frame`'s rows, and composites the
    /// shot's own blends once (the depth histogram, the first full-frame time). `frames` is the
    /// range the page moves over (in order, holding `frame`); its other frames are read when
    /// wanted (tune_frames.h), the neighbours of the current one in the background.
    TuneSession(const std::string& shot_file, std::vector<int> frames, int frame,
                const FrameJobOptions& options, size_t kept_frames = kTuneKeptFrames);
    /// One frame.
    TuneSession(const std::string& shot_file, int frame, const FrameJobOptions& options)
        : TuneSession(shot_file, {frame}, frame, options) {}
    ~TuneSession();

    /// The shot as its file says (after Save as: the new file).
    const Shot& shot() const { return *file_shot_; }
    /// The current frame: the one composited last.
    int frame() const { return frame_; }
    const std::vector<int>& frames() const { return frames_->frames(); }
    /// The frames read and kept now.
    std::vector<int> kept_frames() const { return frames_->kept(); }
    int width() const;
    int height() const;
    const FrameJobOptions& options() const { return options_; }
    /// The blends as saved last (the file's; a keyed value at the frame tune opened at).
    const std::vector<BlendSettings>& saved() const { return saved_; }
    /// The same at `frame`, its keys evaluated (what the page shows as saved there).
    std::vector<BlendSettings> saved_at(int frame) const;
    /// Seconds the last whole-frame composite took, without the pass that measures an "auto"
    /// floating window (a preview never measures).
    double full_seconds() const { return full_seconds_; }
    /// The preview's row step: about kPreviewSeconds of compositing, in [1, kPreviewMaxStep],
    /// from the larger of the last whole frame's seconds and the last preview's times its step.
    /// A preview's row costs more than a whole frame's (each row is its own slice, and the
    /// page's check runs beside it), so the whole frame alone gave previews of 40-51 ms.
    int preview_step() const;
    // 25 ms: with the preview's sending, decoding and the browser's next paint (about 20 ms at
    // 2048x858) its first image is within 50 ms of the change (docs/benchmarks.md, "Frames").
    // The price is coarser rows (every 12th to 19th at 2048x858 on two cores).
    static constexpr double kPreviewSeconds = 0.025;
    static constexpr int kPreviewMaxStep = 32;

    /// The page's description of the session: shot file, frame, the frames of the range and
    /// those kept, size, the rigs (name,
    /// interaxial, convergence or HIT), the saved blends, the depth histogram of the first
    /// composite (log-spaced depths of the first visible sample, both eyes), the blend-key
    /// table the page builds its controls from (blend_keys_json), and "qc": null (the stereo
    /// QC figures, when they exist).
    nlohmann::json state() const;

    /// Checks the page's values, {"blends": [{start, end, shape, ...}, ...], "frame": F, "keys":
    /// [...]}, as the shot file's blends would be at frame F (default: the current frame; its
    /// camera and rigs from its renders' headers, no rows read), each keyed value evaluated at F
    /// from the page's keys (tune_keys.h; without "keys": the file's). Never throws on a bad
    /// value: a refusal.
    TuneCheck check(const nlohmann::json& values) const;

    /// Both eyes composited with `blends` (checked) over `rows`, from the cache when these values
    /// were composited last in whole; `cancel` is checked before each block (Cancelled). Each
    /// eye holds the subset's rows only, one after another (row r is frame row first + r * step;
    /// its data window is [0, W) x [0, rows.count(H))): the whole frame for RowSubset{}.
    /// Both are masked with the shot's output.floating_window: a whole frame exactly as the frame
    /// job masks it (FrameSession::floating_window; "auto" measures these values by one more
    /// whole composite first), a preview with the columns its values' whole frame got when it was
    /// composited, else those of the last whole frame (measuring would cost a whole composite).
    /// `frame` becomes the current frame; its rows are read first when they are not kept (the
    /// wait is cancelled by `cancel` too).
    std::shared_ptr<const FrameImages> composite(int frame,
                                                 const std::vector<BlendSettings>& blends,
                                                 const RowSubset& rows, const CancelFlag* cancel);
    /// The same at the current frame.
    std::shared_ptr<const FrameImages> composite(const std::vector<BlendSettings>& blends,
                                                 const RowSubset& rows, const CancelFlag* cancel) {
        return composite(frame_, blends, rows, cancel);
    }
    /// The depth histogram of `frame` (as state()'s), from its first whole composite; null
    /// before it.
    nlohmann::json histogram(int frame) const;
    /// Makes `frame` the current frame (what the loader keeps) without compositing it.
    void focus(int frame);

    /// The frames of the QC chart: the range, or 400 of it spread evenly.
    std::vector<int> qc_chart_frames() const;
    /// The chart's points (tune_qc.h): each frame's QC (this session's last whole frame there,
    /// else its current stamp) and the blends at it from `blends` and their `keys` (a check's).
    std::vector<TuneQcFrame> qc_frames(const std::vector<BlendSettings>& blends,
                                       const std::vector<ShotKey>& keys) const;
    /// `blends` with every shape hard (the traditional cut at mid-blend, design.md 3.1).
    static std::vector<BlendSettings> hard_cut(std::vector<BlendSettings> blends);

    /// `view` of `eyes` (a composite(); `hard`: the hard cut's over the same rows, for
    /// Difference), each `column_step` columns averaged into one in linear light, then shown
    /// through the previews' display transform: ceil(W / column_step) pixels per eye x the
    /// eyes' rows. The anaglyph mixes the eyes as shown (red of the left, green and blue of the
    /// right), as pipeline/stereo_preview.h does.
    TuneImage view(TuneView view, const FrameImages& eyes, const FrameImages* hard,
                   int column_step) const;

    /// A Save the page shows before it is confirmed.
    struct SaveDraft {
        std::string file;                  ///< the file it writes
        std::string text;                  ///< the file's new text
        std::string diff;                  ///< its lines that change ("-" old, "+" new)
        std::vector<std::string> changed;  ///< "blends[0].start: 20 -> 25"
        std::vector<BlendSettings> blends;
        std::vector<ShotKey> keys;  ///< the blends' keys it writes
    };
    /// Save (name empty: the shot file) or Save as (a bare file name in the shot's folder,
    /// ".json", none of the shot's inputs or outputs, not an existing file): the shot file's
    /// JSON with the blend keys that differ from saved() replaced, and each blend value whose
    /// keys differ from the file's written as its keys (or as a number when no longer keyed),
    /// other keys and their order kept, checked by parse_shot and at every frame of the range
    /// (validate_shot_frames). Error(where, ...) for a refused name or a frame that fails.
    /// `blends`: the values at the current frame (a keyed value's is not written as a number).
    SaveDraft draft_save(const std::vector<BlendSettings>& blends,
                         const std::vector<ShotKey>& keys, const std::string& name = "") const;
    /// The same keeping the file's keys.
    SaveDraft draft_save(const std::vector<BlendSettings>& blends,
                         const std::string& name = "") const {
        return draft_save(blends, blend_keys_of(shot().keys), name);
    }
    /// Writes a draft (temporary file, renamed into place); its blends become saved(), and after
    /// Save as its file becomes the session's shot file.
    void save(const SaveDraft& draft);

  private:
    struct Cached {
        std::string key;
        std::shared_ptr<const FrameImages> images;
        FloatingWidths window;  // the masks it got
    };
    FloatingWidths floating_window(FrameSession& session, const Compositor& compositor,
                                   const std::string& key, const RowSubset& rows,
                                   const CancelFlag* cancel, FrameResult& result);
    bool keyed_edit(size_t m, const std::string& key, const BlendSettings& blend,
                    const std::vector<ShotKey>& keys,
                    std::vector<std::tuple<size_t, std::string, nlohmann::json>>& edits,
                    std::vector<std::string>& changed) const;
    void frame_qc(int frame, TuneQcFrame& out) const;
    void frame_blends(int frame, const std::vector<BlendSettings>& blends,
                      const std::vector<ShotKey>& keys, TuneQcFrame& out) const;
    void at_frame(const nlohmann::json& values, const Shot& frame_shot, const std::string& root,
                  TuneCheck& out) const;
    // A composite's image, the masks it got and the seconds of the pass that gave it (without
    // the pass that measures an "auto" floating window).
    struct Composited {
        std::shared_ptr<const FrameImages> images;
        FloatingWidths window;
        double seconds = 0;
    };
    Composited composite_rows(FrameSession& session, const std::vector<BlendSettings>& blends,
                              const std::string& key, const RowSubset& rows,
                              const CancelFlag* cancel);
    void remember(int frame, const std::string& key, const Composited& c);
    std::unique_ptr<Shot> file_shot_;     // as the file says
    std::unique_ptr<Shot> session_shot_;  // the same with the parallax channel (heat map)
    FrameJobOptions options_;             // threads resolved
    std::unique_ptr<TuneFrames> frames_;  // the kept frames of session_shot_
    DisplayTransform display_;  // the previews' (the run's, else the shot's output.ocio)
    std::atomic<int> frame_;  // check() reads it beside a composite
    int width_ = 0, height_ = 0;
    std::vector<BlendSettings> saved_;
    std::vector<Cached> cache_;  // most recent first, at most kTuneCachedImages
    // Written by a composite, read by the page's check beside it (preview_step).
    std::atomic<double> full_seconds_{0};
    std::atomic<double> preview_frame_seconds_{0};  // the last preview's seconds times its step
    FloatingWidths last_window_;  // the masks of the last whole frame
    mutable std::mutex histogram_mutex_;        // histograms_ and measured_
    std::map<int, nlohmann::json> histograms_;  // of each frame's first whole composite
    std::map<int, FrameQc> measured_;           // the QC of each frame's last whole composite
};

/// The lines of `after` that differ from `before`, as a unified-style listing ("-" / "+" lines
/// with one line of context, "@@ line N" before each change).
std::string line_diff(const std::string& before, const std::string& after);

}  // namespace multirig
