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

// The panel's window at its place. One that scrolls takes the mouse (its wheel scrolls it);
// the others let every input through to the view.
bool begin_panel(const char* name, const PlacedPanel& p, float alpha) {
  if (p.rect.empty()) return false;
  ImGui::SetNextWindowPos(ImVec2(p.rect.x, p.rect.y));
  ImGui::SetNextWindowSize(ImVec2(p.rect.w, p.rect.h));
  ImGui::SetNextWindowBgAlpha(alpha);
  ImGuiWindowFlags flags = ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoMove |
                           ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoSavedSettings |
                           ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoBringToFrontOnFocus |
                           ImGuiWindowFlags_NoNav;
  if (!p.scrolls) flags |= ImGuiWindowFlags_NoInputs;
  ImGui::Begin(name, nullptr, flags);
  return true;
}

void text_lines(const std::vector<std::string>& lines) {
  for (const auto& line : lines) ImGui::TextWrapped("%s", line.c_str());
}

// Lines of wrapped text (and `extra_h` below them, `min_w` wide at least), measured in the
// current font as ImGui::TextWrapped draws them.
PanelContent measured(std::vector<std::string> lines, float extra_h = 0, float min_w = 0) {
  PanelContent c;
  if (lines.empty()) return c;
  c.width = min_w;
  for (const auto& l : lines) c.width = std::max(c.width, ImGui::CalcTextSize(l.c_str()).x);
  const float spacing = ImGui::GetStyle().ItemSpacing.y;
  c.height_at = [lines = std::move(lines), extra_h, spacing](float w) {
    float h = spacing * float(lines.size() - 1) + extra_h;
    for (const auto& l : lines) h += ImGui::CalcTextSize(l.c_str(), nullptr, false, std::max(w, 1.0f)).y;
    return h + 1;   // ImGui shows a scroll bar where the content is exactly the window's height
  };
  return c;
}

std::string banner_text(const std::vector<std::string>& warnings) {
  std::string text;
  for (const auto& w : warnings) text += (text.empty() ? "" : " | ") + w;
  return text;
}

constexpr float kPlotHeight = 50;
bool has_plot(const HudState& s) { return s.trial_active && !s.trial_position_history_mm.empty(); }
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

std::vector<std::string> diagnostics_lines(const HudState& s, bool remote) {
  std::vector<std::string> l;
  if (!remote) l.emplace_back("CONSOLE");
  else if (s.remote_report_age_s < 0) l.emplace_back("REMOTE: no report yet");
  else l.push_back(fmt::format("REMOTE ({:.1f} s old)", s.remote_report_age_s));
  for (const auto& [key, value] : s.diagnostics) {
    const bool from_remote = key.starts_with("arm.") || key.starts_with("camera.") || key.starts_with("remote.");
    if (from_remote == remote) l.push_back(fmt::format("{} {:.0f}", key, value));
  }
  return l;
}

HudStyle hud_style() {
  const ImGuiStyle& st = ImGui::GetStyle();
  HudStyle s;
  s.pad_x = st.WindowPadding.x;
  s.pad_y = st.WindowPadding.y;
  s.scrollbar = st.ScrollbarSize;
  s.line = ImGui::GetFontSize();
  return s;
}

HudContent hud_content(const HudState& s, const HudBounds& bounds) {
  HudContent c;
  if (const auto w = hud_warnings(s, bounds); !w.empty()) c.banner = measured({banner_text(w)});
  c.status = measured(left_lines(s));
  const float spacing = ImGui::GetStyle().ItemSpacing.y;
  c.state = has_plot(s) ? measured(right_lines(s), spacing + kPlotHeight, 120) : measured(right_lines(s));
  c.diag_console = measured(diagnostics_lines(s, false));
  c.diag_remote = measured(diagnostics_lines(s, true));
  return c;
}

void draw_hud(const HudState& s, const HudBounds& bounds, const ConsoleLayout& layout, bool show_panels,
              bool show_diagnostics) {
  // The layout sizes the panels to their content, some smaller than ImGui's least window.
  ImGui::PushStyleVar(ImGuiStyleVar_WindowMinSize, ImVec2(1, 1));
  const auto warnings = hud_warnings(s, bounds);
  if (!warnings.empty()) {
    ImGui::PushStyleColor(ImGuiCol_WindowBg, ImVec4(0.75f, 0.05f, 0.05f, 0.85f));
    if (begin_panel("##banner", layout.banner, 0.85f)) {
      ImGui::TextWrapped("%s", banner_text(warnings).c_str());
      ImGui::End();
    }
    ImGui::PopStyleColor();
  }
  if (show_diagnostics) {
    // In the panels' place while open: the console's own counters, and the remote's (its
    // drivers and site).
    if (begin_panel("##diag_console", layout.diag_console, 0.7f)) {
      text_lines(diagnostics_lines(s, false));
      ImGui::End();
    }
    if (begin_panel("##diag_remote", layout.diag_remote, 0.7f)) {
      text_lines(diagnostics_lines(s, true));
      ImGui::End();
    }
  } else if (show_panels) {
    if (begin_panel("##left", layout.status, 0.45f)) {
      text_lines(left_lines(s));
      ImGui::End();
    }
    if (begin_panel("##right", layout.state, 0.45f)) {
      text_lines(right_lines(s));
      if (has_plot(s))
        ImGui::PlotLines("##residual", s.trial_position_history_mm.data(), int(s.trial_position_history_mm.size()), 0,
                         "error mm", 0.0f, FLT_MAX, ImVec2(ImGui::GetContentRegionAvail().x, kPlotHeight));
      ImGui::End();
    }
  }
  ImGui::PopStyleVar();
}

void draw_hud(const HudState& s, const HudBounds& bounds, const HudLayout& layout, bool show_panels,
              bool show_diagnostics) {
  const Rect view{layout.centre.x - layout.centre.w / 2, layout.centre.y - layout.centre.h / 2, 2 * layout.centre.w,
                  2 * layout.centre.h};
  const ImVec2 size = ImGui::GetIO().DisplaySize;
  draw_hud(s, bounds,
           console_layout_over({0, 0, size.x, size.y}, view, 1, hud_content(s, bounds), show_diagnostics, hud_style()),
           show_panels, show_diagnostics);
}

}  // namespace pd::display
