#pragma once
// The heads-up display around the predicted view (Dear ImGui): plain data in, panels out.
// Where the window has room, the panels sit beside the view, in the free space; where it has
// not, over the view's edges, never its centre (where the operator looks). console_layout
// (hud_layout.h) decides, from the sizes alone; the panels are sized to their content.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "console/display/hud_layout.h"

namespace pd::display {

struct HudState {
  // What is shown, and why.
  std::string mode = "delayed";
  std::string reason;
  bool forced = false;
  bool raw_delayed = false;       // the operator asked for the delayed video itself
  bool has_view = false;          // a frame has arrived
  double view_age_ms = -1;        // the shown frame's capture to now (< 0: not known until the clocks are synced)
  // Link.
  bool link_up = false;
  std::string link_state;
  double rtt_ms = -1;
  double down_mbit_s = 0;
  uint64_t link_losses = 0;     // outages: times the link went down
  uint64_t lost_messages = 0;   // messages from the other site that never arrived (sequence gaps)
  // Model.
  uint64_t model_version = 0;
  size_t points = 0, keyframes = 0, facets = 0;
  // Arm (from the remote's last report).
  bool arm_known = false;
  std::string arm_lifecycle;
  std::string arm_fault;
  bool arm_powered = false;
  // Master.
  bool master_clutch = true;
  bool console_clutch = false;
  uint32_t buttons = 0;
  // The display itself.
  double display_fps = 0, render_fps = 0;
  double motion_to_photon_ms = -1;   // the late-latched master sample to the buffer swap
  double render_to_photon_ms = -1;   // the pose the view was rendered for, to the swap
  bool recording = false;
  // The alignment trial, when one runs.
  bool trial_active = false;
  char trial_letter = 0;
  double trial_s = 0;
  double trial_position_mm = 0, trial_angle_deg = 0;
  bool trial_within = false;
  std::vector<float> trial_position_history_mm;
  std::string last_trial;   // the last finished trial, in words
  // The diagnostics window: every counter by name (the console's drivers and link, the remote's).
  std::vector<std::pair<std::string, double>> diagnostics;
  double remote_report_age_s = -1;   // the remote's counters are this old (< 0: none came)
};

struct HudBounds {
  double max_view_age_ms = 1000;   // an older view is flagged: the operator must not trust it
};

// The banner's warnings, worst first (empty: no banner).
std::vector<std::string> hud_warnings(const HudState& s, const HudBounds& bounds);

// The fixed columns over a view (pd-sim's window, and before console_layout, pd-console's).
struct HudLayout {
  Rect centre;                 // kept clear
  Rect banner;                 // warnings, top strip
  Rect left, right;            // the panels' columns
};
// For a view of w x h pixels drawn at (x, y) in the window.
HudLayout hud_layout(float x, float y, float w, float h);

// The HUD's text, line by line, as the panels show it (the screenshot's hud_N.txt, tests).
std::vector<std::string> hud_lines(const HudState& s, const HudBounds& bounds);

// The diagnostics panel's lines: the console's counters, or (`remote`) the remote's.
std::vector<std::string> diagnostics_lines(const HudState& s, bool remote);

// With an ImGui frame open: the current style's measures, and each panel's content measured
// in the current font (what console_layout sizes the panels by).
HudStyle hud_style();
HudContent hud_content(const HudState& s, const HudBounds& bounds);

// Draws into the current ImGui frame, each panel at its place in `layout`.
void draw_hud(const HudState& s, const HudBounds& bounds, const ConsoleLayout& layout, bool show_panels,
              bool show_diagnostics);
// The same over the view whose columns `layout` gives (the view: the rectangle around its
// centre), the panels sized to their content within those columns.
void draw_hud(const HudState& s, const HudBounds& bounds, const HudLayout& layout, bool show_panels,
              bool show_diagnostics);

}  // namespace pd::display
