#pragma once
// The operator's mode keys (1-5) and the HUD's mode line: what the window shows, and why.
//
// Keys 1-4 ask the view thread for a mode (its pipeline draws it, and says why in the views
// it puts). Key 5 is decided by the window alone: it shows the newest frame as it arrived,
// while the view thread goes on drawing the prediction, unaware. So the reason the HUD gives
// cannot come from the view thread for key 5 (its reason explains the prediction nobody is
// shown): the mode line and its reason come from here, where every mode key is known.
#include <optional>
#include <string>

#include "console/display/console_keys.h"
#include "console/display/hud.h"
#include "console/operator/view_slot.h"
#include "core/predict/predictor.h"

namespace pd::console {

class ModeKeys {
 public:
  // A mode key: false (and nothing changes) for any other action. Keys 1-4 send their
  // request to the view thread through `views`.
  bool press(display::ConsoleAction a, ViewSlot& views);
  bool raw() const { return raw_; }   // key 5: the delayed video as it arrived
  const std::optional<predict::Mode>& forced() const { return forced_; }
  // The HUD's mode, its reason and its flags for `view`, the newest the view thread put;
  // `requests`: the mode requests made so far (ViewSlot::mode_requests()).
  void describe(const RenderedView& view, uint64_t requests, display::HudState& hud) const;

 private:
  bool raw_ = false;
  std::optional<predict::Mode> forced_;
};

}  // namespace pd::console
