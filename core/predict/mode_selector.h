#pragma once
// The PD hierarchy (paper, section II): plane -> structure -> model, chosen per frame from
// what the model offers, moving up by itself as the model grows. It rises to a mode only
// after that mode has been good enough for a run of frames, so a model that flickers in and
// out of reach does not flicker the display; it falls at once when a mode is no longer good
// enough, because showing a broken model is worse than showing a flat one.
#include <array>
#include <optional>
#include <string>

#include "core/predict/predictor.h"

namespace pd::predict {

// What the model offers for this frame's desired view.
struct ModeOffer {
  bool plane = true;                   // the plane warp worked
  size_t mesh_facets = 0;
  double structure_coverage = -1;      // share of the view the newest frame textures through the mesh; < 0: not rendered
  size_t keyframes_near = 0;           // keyframes within reach of the desired view
  double model_coverage = -1;          // share of the view the keyframes texture; < 0: not rendered
};

struct ModeSelectorConfig {
  size_t min_facets = 300;
  size_t min_keyframes = 2;
  // Pixels the mesh does not cover show the plane warp, so a view need not cover all.
  double min_coverage = 0.60;          // to rise to structure or model
  double keep_coverage = 0.50;         // to stay there
  int frames_to_rise = 5;
  std::optional<Mode> forced;          // --mode: always this one when it can render at all
};

class ModeSelector {
 public:
  explicit ModeSelector(ModeSelectorConfig config = {}) : config_(config) {}
  Mode choose(const ModeOffer& offer);
  Mode mode() const { return mode_; }
  void set_forced(std::optional<Mode> m) { config_.forced = m; }
  // Why the last choice, in words for the HUD and the log.
  const std::string& reason() const { return reason_; }

 private:
  bool good(Mode m, const ModeOffer& o, bool staying, std::string& why) const;
  ModeSelectorConfig config_;
  Mode mode_ = Mode::Delayed;
  std::array<int, 4> run_{};   // per mode: frames in a row it was good enough to rise to
  std::string reason_;
};

}  // namespace pd::predict
