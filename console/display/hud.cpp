#include "console/display/hud.h"

#include <algorithm>
#include <cfloat>

#include <fmt/format.h>
#include <imgui.h>

namespace pd::display {

namespace {
std::string ms_text(double v) { return v < 0 ? "n/a" : fmt::format("{:.0f} ms", v); }

std::vector<std::string> left_lines(const HudState& s) {
  std::vector<std::string> l;
  l.push_back(fmt::format("MODE {}{}", s.raw_delayed ? "RAW DELAYED" : s.mode, s.forced ? " (forced)" : ""));
  if (!s.reason.empty()) l.push_back(s.reason);
  l.push_back(fmt::format("delay (rtt) {}", ms_text(s.rtt_ms)));
  l.push_back(!s.has_view ? std::string("frame age: no video yet")
              : s.view_age_ms < 0 ? std::string("frame age n/a (clocks not synced yet)")
                                  : fmt::format("frame age {}", ms_text(s.view_age_ms)));
  l.push_back(fmt::format("link {}{}", s.link_up ? "up" : "DOWN", s.link_state.empty() ? "" : " (" + s.link_state + ")"));
  l.push_back(fmt::format("down {:.1f} Mbit/s", s.down_mbit_s));
  // Two counts, not one: the times the link went down, and the messages that never arrived.
  l.push_back(fmt::format("{} outages, {} msgs lost", s.link_losses, s.lost_messages));
  l.push_back(fmt::format("model v{}: {} pts", s.model_version, s.points));
  l.push_back(fmt::format("{} keyframes, {} facets", s.keyframes, s.facets));
  return l;
}

std::vector<std::string> right_lines(const HudState& s) {
  std::vector<std::string> l;
  if (!s.arm_known) {
    l.push_back("arm: no report");
  } else {
    l.push_back(fmt::format("arm {}{}", s.arm_lifecycle, s.arm_powered ? ", powered" : ", NO POWER"));
    if (!s.arm_fault.empty()) l.push_back("fault: " + s.arm_fault);
  }
  l.push_back(fmt::format("master {}{}", s.master_clutch ? "clutched" : "engaged",
                          s.console_clutch ? " (console clutch)" : ""));
  l.push_back(fmt::format("buttons {}{}", s.buttons & 1 ? "1" : "-", s.buttons & 2 ? "2" : "-"));
  l.push_back(fmt::format("display {:.0f} fps, views {:.0f}/s", s.display_fps, s.render_fps));
  l.push_back(fmt::format("motion-to-photon {}", ms_text(s.motion_to_photon_ms)));
  l.push_back(fmt::format("render-to-photon {}", ms_text(s.render_to_photon_ms)));
  if (s.recording) l.push_back("REC");
  if (s.trial_active) {
    l.push_back(fmt::format("trial {}: {:.1f} s", s.trial_letter, s.trial_s));
    l.push_back(fmt::format("error {:.1f} mm, {:.2f} deg{}", s.trial_position_mm, s.trial_angle_deg,
                            s.trial_within ? " OK" : ""));
  }
  if (!s.last_trial.empty()) l.push_back(s.last_trial);
  return l;
}

void fixed_window(const char* name, const Rect& r, float alpha) {
  ImGui::SetNextWindowPos(ImVec2(r.x, r.y));
  ImGui::SetNextWindowSize(ImVec2(r.w, r.h));
  ImGui::SetNextWindowBgAlpha(alpha);
  ImGui::Begin(name, nullptr,
               ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoMove |
                   ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav |
                   ImGuiWindowFlags_NoInputs);
}
}  // namespace

std::vector<std::string> hud_warnings(const HudState& s, const HudBounds& bounds) {
  std::vector<std::string> w;
  if (s.arm_known && s.arm_lifecycle == "fault")
    w.push_back("ARM FAULT" + (s.arm_fault.empty() ? std::string() : ": " + s.arm_fault));
  if (!s.link_up) w.push_back("LINK DOWN: the view is the last one received");
  if (!s.has_view) w.push_back("NO VIDEO YET");
  else if (s.view_age_ms > bounds.max_view_age_ms)
    w.push_back(fmt::format("VIEW IS OLD: {:.0f} ms (bound {:.0f})", s.view_age_ms, bounds.max_view_age_ms));
  if (s.arm_known && !s.arm_powered && s.arm_lifecycle != "fault") w.push_back("ARM HAS NO MOTOR POWER");
  if (s.raw_delayed) w.push_back("RAW DELAYED VIDEO: NOT PREDICTED");
  return w;
}

HudLayout hud_layout(float x, float y, float w, float h) {
  HudLayout l;
  l.centre = {x + w / 4, y + h / 4, w / 2, h / 2};
  const float m = 4;
  const float banner_h = std::min(24.0f, h / 4 - 2 * m);
  l.banner = {x + m, y + m, w - 2 * m, banner_h};
  const float top = y + 2 * m + banner_h;
  const float col_w = w / 4 - 2 * m;
  l.left = {x + m, top, col_w, y + h - top - m};
  l.right = {x + w - m - col_w, top, col_w, y + h - top - m};
  return l;
}

std::vector<std::string> hud_lines(const HudState& s, const HudBounds& bounds) {
  std::vector<std::string> all = hud_warnings(s, bounds);
  for (auto& v : left_lines(s)) all.push_back(std::move(v));
  for (auto& v : right_lines(s)) all.push_back(std::move(v));
  return all;
}

void draw_hud(const HudState& s, const HudBounds& bounds, const HudLayout& layout, bool show_panels,
              bool show_diagnostics) {
  const auto warnings = hud_warnings(s, bounds);
  if (!warnings.empty()) {
    ImGui::PushStyleColor(ImGuiCol_WindowBg, ImVec4(0.75f, 0.05f, 0.05f, 0.85f));
    fixed_window("##banner", layout.banner, 0.85f);
    std::string text = warnings.front();
    for (size_t i = 1; i < warnings.size(); ++i) text += " | " + warnings[i];
    ImGui::TextUnformatted(text.c_str());
    ImGui::End();
    ImGui::PopStyleColor();
  }
  if (show_diagnostics) {
    // Both columns while open: the counters need the room, and the centre stays clear. The
    // console's own counters on the left, the remote's (its drivers and site) on the right.
    auto column = [&](const char* name, const Rect& r, bool remote) {
      fixed_window(name, r, 0.7f);
      ImGui::SetWindowFontScale(0.85f);
      if (!remote) ImGui::TextUnformatted("CONSOLE");
      else if (s.remote_report_age_s < 0) ImGui::TextUnformatted("REMOTE: no report yet");
      else ImGui::Text("REMOTE (%.1f s old)", s.remote_report_age_s);
      for (const auto& [key, value] : s.diagnostics) {
        const bool from_remote = key.starts_with("arm.") || key.starts_with("camera.") || key.starts_with("remote.");
        if (from_remote == remote) ImGui::Text("%s %.0f", key.c_str(), value);
      }
      ImGui::End();
    };
    column("##diag_console", layout.left, false);
    column("##diag_remote", layout.right, true);
    return;
  }
  if (!show_panels) return;
  fixed_window("##left", layout.left, 0.45f);
  for (const auto& line : left_lines(s)) ImGui::TextWrapped("%s", line.c_str());
  ImGui::End();
  fixed_window("##right", layout.right, 0.45f);
  for (const auto& line : right_lines(s)) ImGui::TextWrapped("%s", line.c_str());
  if (s.trial_active && !s.trial_position_history_mm.empty())
    ImGui::PlotLines("##residual", s.trial_position_history_mm.data(), int(s.trial_position_history_mm.size()), 0,
                     "error mm", 0.0f, FLT_MAX, ImVec2(layout.right.w - 16, 50));
  ImGui::End();
}

}  // namespace pd::display
