// Keyed animations (issue 6): the sampler inputs and outputs of every animation coded as one keyed-track
// stream per animation (EXT_tdct_compression on the animation object, since tinygltf 2.7 drops or misreads
// sampler extensions), and decoded back into the original accessors.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "gltf/document.h"

namespace tdct::gltf {

// Error caps per path, and the error of the animated vertices they must also respect. Each track gets the
// largest quantisation step that keeps its own error within its cap: the smaller of the user's cap below and the
// error that moves the vertices it drives by alpha * target * scene size (a hip rotation moves the whole body, a
// finger's only a few vertices a short way). alpha is the largest whose skinned/morphed vertex positions stay
// within target_vertex_rmse_percent.
struct TrackOptions {
  bool enabled = true;
  // The defaults below suit the default target (0.05 %); the CLI scales the caps the user did not give by
  // target / 0.05, so that --target-error moves the whole quality, tracks included.
  // Largest angle between a key's rotation and the original. 0.05 keeps it within about gltfpack's own (0.02-0.04
  // degree on the corpus) where the vertex errors match; 0.1 cost Fox and RobotExpressive 773 and 82 B less.
  double rotation_degrees = 0.05;
  double translation_relative = 1e-4;  // translation error as a fraction of the scene size (bbox diagonal)
  double scale_absolute = 1e-4;        // error of a scale factor
  double weights_absolute = 1e-3;      // error of a morph weight
  // Animated vertex rmse at the key times as `gltf-tdct compare` reports it overall (per primitive, % of its
  // frame-0 bbox diagonal, weighted by V * F; METRICS.md); 0 disables the vertex check (the caps alone apply).
  double target_vertex_rmse_percent = 0.05;
  // On primitives whose morph targets the motion codec also codes, the tracks (their weights) may use only this
  // share of the target: the motion stream gets the rest (compress_file gives it target * sqrt(1 - share^2)), so
  // the two errors together stay within the target. 0 = from the file's counts (morph_error_split(), error_split.h).
  double morph_share = 0;
  // Caps that may grow (together, up to kMaxCapGrowth times) when they bind before the vertex target: the caps
  // the user did not give, in the target-error mode (resolve_compress_options sets them). Without it, files whose
  // every track is capped land far below the target (Fox at 0.05 %: 0.35 of it, CesiumMan 0.52).
  struct GrowableCaps {
    bool rotation = false, translation = false, scale = false, weights = false;
    bool any() const { return rotation || translation || scale || weights; }
  } growable_caps;
  static constexpr double kMaxCapGrowth = 16;
  // A hard cap on the largest animated vertex error (% of the diagonal, as compare reports it; `--max-error`), met
  // with the vertex target; 0 = none.
  double max_vertex_error_percent = 0;
  // Without that cap: the tracks whose error makes the largest vertex errors exceed this multiple of the rmse are
  // made finer, one by one (0 = not); compress sets the motion codec's EncoderParams::max_error_ratio.
  double max_error_ratio = 0;
  // Whether a rmse that ratio keeps below the target is a warning (the user asked for that target) or only the
  // report's rate_control note (the default target).
  bool warn_when_finer = true;
};

struct TrackReport {
  uint32_t animations = 0, tracks = 0, constant_tracks = 0, uniform_times = 0;
  uint32_t skipped_accessors = 0;  // shared with something else, or of a form the codec does not take
  uint32_t shared_time_accessors = 0;  // key-time accessors merged into an identical one of the same animation
  uint32_t kept_animations = 0;    // coded, but put back as they were: the stream did not make the file smaller
  uint64_t accessor_bytes = 0;     // bytes the coded accessors held in the input
  uint64_t stream_bytes = 0;
  double alpha = 0;       // each track's error may move vertices by alpha * target * scene size (0: caps only)
  double cap_growth = 1;  // the factor the growable caps were multiplied by to reach the vertex target
  double morph_alpha = 0;  // the alpha of the tracks that move morph-target primitives, when apart (0: the same)
  double morph_share = 0;  // the morph weights' share of the target used (TrackOptions::morph_share, resolved)
  double scene_size = 0;  // the diagonal translation errors are relative to
  double max_rotation_degrees = 0, max_translation_error = 0, max_scale_error = 0, max_weight_error = 0;
  // Overall rmse, worst max (as compare reports them), with the expected bases (compress_animation_tracks).
  double vertex_rmse_percent = 0, vertex_max_percent = 0;
  double morph_vertex_rmse_percent = 0;  // the worst rmse on a primitive with morph targets
  bool vertex_checked = false;
  bool max_error_met = true;  // TrackOptions::max_vertex_error_percent, when one was asked
  int refine_rounds = 0;      // rounds of the largest-error refinement (TrackOptions::max_error_ratio) that refitted
  std::string rate_control;   // why the vertex target was not reached, when the reason is not a warning
};

// A primitive's base as its Draco coding will decode it (positions rounded to the grid, skin weights to their
// integers): the vertex-error check measures the tracks with it, so that the tracks take what the bases leave
// of the target.
struct ExpectedBase {
  int mesh = 0, primitive = 0;
  std::vector<float> positions;                   // vertices * 3
  std::vector<std::vector<float>> skin_weights;  // per WEIGHTS_n set, vertices * 4
};

// Codes the tracks of `doc` in place: the coded accessors lose their data (bufferView), each animation with
// coded tracks gets extensions.EXT_tdct_compression {bufferView, accessors}. The caller adds the extension
// names and compacts the document. Warnings go to `warnings`.
// The animated vertex rmse (% as compare reports it overall, METRICS.md) that `bases` alone cause, the tracks
// kept exact; 0 when nothing is animated.
double expected_bases_vertex_rmse_percent(const Document& doc, const std::vector<ExpectedBase>& bases);

// `bases`: the Draco bases the caller will code after the tracks; their rounding counts in the vertex error.
TrackReport compress_animation_tracks(Document& doc, const TrackOptions& options, std::vector<std::string>& warnings,
                                      const std::vector<ExpectedBase>& bases = {});

// Decodes every animation's EXT_tdct_compression into its accessors and removes it. Returns the number of
// animations decoded; throws ConvertError on invalid or corrupt data.
uint32_t decode_animation_tracks(Document& doc);

// One line per animation with coded tracks, for `gltf-tdct info`.
std::string describe_animation_tracks(const Document& doc);

}  // namespace tdct::gltf
