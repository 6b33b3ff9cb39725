#pragma once
// pd-console's window loop: at the display's rate, latches the operator's newest pose, shows
// the newest rendered view re-projected to it (the late latch), draws the HUD, the alignment
// task's outline and the diagnostics, handles the keys, and measures motion-to-photon latency.
// Runs on the main thread (GLFW's rule); the views are rendered on another (see ViewSlot).
#include <atomic>
#include <expected>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "console/display/alignment_task.h"
#include "console/display/hud.h"
#include "console/display/console_display.h"
#include "console/display/window_display.h"
#include "console/operator/view_slot.h"
#include "core/geometry/camera_model.h"

namespace pd::console {

// What the window reads from the operator site at each latch: the pose (never waiting on
// the site's lock, which a frame's decoding holds), and the site's part of the HUD (link,
// arm, master, diagnostics), refreshed when the site is free.
struct Latch {
  geo::Pose desired = geo::Pose::Identity();
  TimePoint sampled{};   // the master sample behind `desired`
  display::HudState hud;
  uint64_t button2_presses = 0;   // the master's second button starts the next trial
};

struct ConsoleWindowConfig {
  display::WindowConfig window;
  double display_hz = 0;           // the loop's rate; 0: the monitor's refresh rate (60 where it reports none)
  std::string out_dir;             // screenshots, recordings, trial results
  geo::CameraIntrinsics camera;    // the view's
  double plane_depth = 0.5;        // m: the late latch re-projects through this plane
  display::HudBounds bounds;
  bool start_trial = false;        // the alignment task's first trial at start
  bool record = false;             // record from the start (R toggles; a display without keys needs it)
  double screenshot_every_s = 0;   // > 0: a screenshot this often, as F12 takes one
};

struct ConsoleWindowSources {
  ViewSlot& views;
  std::function<Latch()> latch;
  std::function<void(bool)> set_console_clutch;
  std::vector<display::AlignmentTarget> targets;
};

struct WindowFigures {
  double display_hz = 0;   // the rate the loop paced itself to
  uint64_t frames = 0;
  double seconds = 0;
  std::vector<double> motion_to_photon_ms, render_to_photon_ms, draw_ms;
  std::string renderer;
  int width = 0, height = 0;
  int screenshots = 0, recordings = 0;
  std::vector<nlohmann::json> trials;
};

// Runs on `display` (a window, or a plain EGL surface) until it closes, Esc, or `stop`.
std::expected<WindowFigures, std::string> run_console_window(const ConsoleWindowConfig& config,
                                                             ConsoleWindowSources sources, display::ConsoleDisplay& display,
                                                             std::atomic<bool>& stop);

}  // namespace pd::console
