#pragma once
// The console's keyboard (and master-button) controls, one table: what each key does, so the
// window, the help text and the tests agree.
#include <optional>
#include <string>
#include <vector>

namespace pd::display {

enum class ConsoleAction {
  ModeAuto,          // the hierarchy chooses
  ModePlane,
  ModeStructure,
  ModeModel,
  ModeRawDelayed,    // the delayed video as it arrived, for comparison
  Clutch,            // toggle: the console holds the arm where it is, the master moves freely
  Record,            // start/stop recording the window to OUT/recording_N.mp4
  ToggleHud,
  ToggleDiagnostics,
  Screenshot,        // OUT/screenshot_N.png (the window), view_N.png (the view alone), hud_N.txt
  NextTrial,         // start the next alignment trial (letters A-D in turn)
  AbortTrial,
  Quit,
};

struct KeyBinding {
  int key;   // GLFW key code
  ConsoleAction action;
  const char* what;
};

const std::vector<KeyBinding>& key_bindings();
std::optional<ConsoleAction> action_for_key(int glfw_key);
std::string key_help();

}  // namespace pd::display
