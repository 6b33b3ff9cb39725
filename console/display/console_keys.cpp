#include "console/display/console_keys.h"

#include <GLFW/glfw3.h>
#include <fmt/format.h>

namespace pd::display {

const std::vector<KeyBinding>& key_bindings() {
  static const std::vector<KeyBinding> k = {
      {GLFW_KEY_1, ConsoleAction::ModeAuto, "1: mode chosen by the hierarchy"},
      {GLFW_KEY_2, ConsoleAction::ModePlane, "2: force the plane warp"},
      {GLFW_KEY_3, ConsoleAction::ModeStructure, "3: force the structure warp"},
      {GLFW_KEY_4, ConsoleAction::ModeModel, "4: force the model view"},
      {GLFW_KEY_5, ConsoleAction::ModeRawDelayed, "5: raw delayed video (no prediction)"},
      {GLFW_KEY_SPACE, ConsoleAction::Clutch, "space: clutch (hold the arm, move the master freely)"},
      {GLFW_KEY_R, ConsoleAction::Record, "R: start/stop recording the window"},
      {GLFW_KEY_H, ConsoleAction::ToggleHud, "H: show/hide the HUD"},
      {GLFW_KEY_D, ConsoleAction::ToggleDiagnostics, "D: show/hide the diagnostics window"},
      {GLFW_KEY_F12, ConsoleAction::Screenshot, "F12 or S: screenshot"},
      {GLFW_KEY_S, ConsoleAction::Screenshot, ""},
      {GLFW_KEY_T, ConsoleAction::NextTrial, "T: start the next alignment trial"},
      {GLFW_KEY_X, ConsoleAction::AbortTrial, "X: abort the trial"},
      {GLFW_KEY_ESCAPE, ConsoleAction::Quit, "Esc: quit"},
  };
  return k;
}

std::optional<ConsoleAction> action_for_key(int glfw_key) {
  for (const auto& b : key_bindings())
    if (b.key == glfw_key) return b.action;
  return std::nullopt;
}

std::string key_help() {
  std::string s;
  for (const auto& b : key_bindings())
    if (*b.what) s += fmt::format("  {}\n", b.what);
  return s;
}

}  // namespace pd::display
