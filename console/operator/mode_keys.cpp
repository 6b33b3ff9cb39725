#include "console/operator/mode_keys.h"

#include <fmt/format.h>

namespace pd::console {

using display::ConsoleAction;

bool ModeKeys::press(ConsoleAction a, ViewSlot& views) {
  switch (a) {
    case ConsoleAction::ModeAuto:
    case ConsoleAction::ModePlane:
    case ConsoleAction::ModeStructure:
    case ConsoleAction::ModeModel:
      raw_ = false;
      forced_ = a == ConsoleAction::ModePlane       ? std::optional(predict::Mode::Plane)
                : a == ConsoleAction::ModeStructure ? std::optional(predict::Mode::Structure)
                : a == ConsoleAction::ModeModel     ? std::optional(predict::Mode::Model)
                                                    : std::nullopt;
      views.request_mode(forced_);
      return true;
    case ConsoleAction::ModeRawDelayed:
      raw_ = true;
      return true;
    default:
      return false;
  }
}

void ModeKeys::describe(const RenderedView& view, uint64_t requests, display::HudState& hud) const {
  hud.mode = std::string(predict::mode_name(view.mode));
  hud.raw_delayed = raw_;
  hud.forced = !raw_ && forced_.has_value();
  if (raw_)
    hud.reason = "key 5: the frame as it arrived, not predicted (1-4: the prediction)";
  else if (view.mode_requests < requests)   // asked for, not drawn yet: the view's reason is the old choice's
    hud.reason = forced_ ? fmt::format("{} forced: from the next view", predict::mode_name(*forced_))
                         : std::string("the hierarchy chooses: from the next view");
  else
    hud.reason = view.reason;
}

}  // namespace pd::console
