#include "console/operator/console_window.h"

#include <algorithm>
#include <deque>
#include <filesystem>
#include <fstream>
#include <thread>

#include <fmt/format.h>
#include <imgui.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "console/common/program.h"
#include "console/display/console_keys.h"
#include "console/display/timewarp.h"
#include "console/operator/mode_keys.h"
#include "console/sim/metrics_writer.h"

namespace pd::console {

namespace {
namespace fs = std::filesystem;
using display::ConsoleAction;

double ms(Duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// Events in the last second, for the HUD's rates.
struct Rate {
  std::deque<TimePoint> times;
  void event(TimePoint now) { times.push_back(now); }
  double per_second(TimePoint now) {
    while (!times.empty() && now - times.front() > std::chrono::seconds(1)) times.pop_front();
    return double(times.size());
  }
};

std::expected<void, std::string> write_png(const fs::path& path, const cv::Mat& rgb) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  if (!cv::imwrite(path.string(), bgr)) return std::unexpected(fmt::format("{}: could not write (disk full?)", path.string()));
  return {};
}
}  // namespace

std::expected<WindowFigures, std::string> run_console_window(const ConsoleWindowConfig& config,
                                                             ConsoleWindowSources src, display::ConsoleDisplay& w,
                                                             std::atomic<bool>& stop) {
  w.make_current();
  WindowFigures fig;
  fig.renderer = w.renderer();
  const fs::path out(config.out_dir);
  std::error_code ec;
  fs::create_directories(out / "trials", ec);
  if (ec) return std::unexpected(fmt::format("{}: cannot create: {}", (out / "trials").string(), ec.message()));

  display::AlignmentTask task(src.targets, {});
  const auto clock_now = [] { return std::chrono::steady_clock::now(); };
  const TimePoint start = clock_now();
  if (config.start_trial && !task.empty()) task.start_next(start);
  bool show_hud = true, show_diag = false, clutch = false;
  ModeKeys modes;   // 1-5: what is shown, and the HUD's reason for it
  cv::VideoWriter recording;
  cv::Size recording_size;
  std::string notice;   // a line for the HUD: what the console could not do, for a few seconds
  TimePoint notice_until{};
  uint64_t uploaded_serial = 0;
  bool uploaded_raw = false;
  std::vector<std::vector<Eigen::Vector2d>> outline;   // the running trial's, in view pixels
  int outline_trial = -1;
  std::string last_trial;
  Rate display_rate, view_rate;
  double last_mtp = -1, last_rtp = -1;
  uint64_t button2_seen = 0;
  bool button2_known = false;
  // The display's rate: the monitor's refresh unless given (Xvfb's swap waits for none, so
  // the loop paces itself either way).
  const double display_hz = config.display_hz > 0 ? config.display_hz : w.monitor_refresh_hz();
  fig.display_hz = display_hz;
  const Duration period = from_seconds(1.0 / display_hz);
  TimePoint next = start, last_log = start;
  TimePoint next_screenshot = start + from_seconds(config.screenshot_every_s);
  size_t logged_from = 0;
  // A finished (or abandoned) trial's result file and its line in the HUD.
  auto record_trial = [&](const nlohmann::json& done) -> std::expected<void, std::string> {
    const std::string name =
        fmt::format("trial_{:02d}_{}.json", done["trial"].get<int>(), done["letter"].get<std::string>());
    if (auto r = sim::write_metrics((out / "trials" / name).string(), done); !r) return r;
    last_trial = done["aligned"].get<bool>() ? fmt::format("{}: aligned in {:.1f} s", done["letter"].get<std::string>(),
                                                           done["time_to_align_s"].get<double>())
                                             : fmt::format("{}: not aligned", done["letter"].get<std::string>());
    console::say(stderr, "pd-console: trial {}\n", last_trial);
    nlohmann::json summary = done;
    summary.erase("samples");
    fig.trials.push_back(std::move(summary));
    return {};
  };
  auto start_recording = [&](TimePoint now) {
    const fs::path p = out / fmt::format("recording_{}.mp4", ++fig.recordings);
    w.refresh_size();
    recording_size = cv::Size(w.framebuffer_width(), w.framebuffer_height());
    recording.open(p.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), display_hz, recording_size);
    if (!recording.isOpened()) {
      notice = fmt::format("could not record to {}", p.string());
      notice_until = now + std::chrono::seconds(5);
    }
  };
  if (config.record) {
    start_recording(start);
    if (!recording.isOpened()) return std::unexpected(fmt::format("--record: {} (is the folder writable?)", notice));
  }
  while (!stop && !w.should_close()) {
    // Paced here: a display without a refresh to wait on (Xvfb) would otherwise spin.
    next = std::max(next + period, clock_now() - period);
    std::this_thread::sleep_until(next);
    bool screenshot = false;
    if (config.screenshot_every_s > 0 && clock_now() >= next_screenshot) {
      screenshot = true;
      next_screenshot = clock_now() + from_seconds(config.screenshot_every_s);
    }
    for (int key : w.poll_keys()) {
      const auto a = display::action_for_key(key);
      if (!a) continue;
      const TimePoint now = clock_now();
      if (modes.press(*a, src.views)) continue;
      switch (*a) {
        case ConsoleAction::Clutch:
          clutch = !clutch;
          src.set_console_clutch(clutch);
          break;
        case ConsoleAction::Record:
          if (recording.isOpened()) recording.release();
          else start_recording(now);
          break;
        case ConsoleAction::ToggleHud: show_hud = !show_hud; break;
        case ConsoleAction::ToggleDiagnostics: show_diag = !show_diag; break;
        case ConsoleAction::Screenshot: screenshot = true; break;
        case ConsoleAction::NextTrial: task.start_next(now); break;
        case ConsoleAction::AbortTrial: task.abort(now); break;
        case ConsoleAction::Quit: stop = true; break;
        default: break;   // the mode keys, above
      }
    }
    const RenderedView view = src.views.get();
    const bool raw = modes.raw();
    if (view.serial != 0 && (view.serial != uploaded_serial || raw != uploaded_raw)) {
      if (auto r = w.set_view(raw ? view.delayed : view.shown); !r) return std::unexpected(r.error());
      if (view.serial != uploaded_serial) view_rate.event(clock_now());
      uploaded_serial = view.serial;
      uploaded_raw = raw;
    }
    // The late latch: the pose the operator commands now, as close to the swap as the loop allows.
    Latch l = src.latch();
    // The master's second button: the next trial, once per press.
    if (button2_known && l.button2_presses > button2_seen && !task.empty()) task.start_next(clock_now());
    button2_seen = l.button2_presses;
    button2_known = true;
    const Eigen::Matrix3d H = raw || view.serial == 0
                                  ? Eigen::Matrix3d::Identity()
                                  : display::timewarp_homography(config.camera, view.T_world_rendered, l.desired,
                                                                 config.plane_depth);
    w.begin_frame();
    const TimePoint now = clock_now();
    display::HudState& hud = l.hud;
    modes.describe(view, src.views.mode_requests(), hud);
    hud.model_version = view.model_version;
    hud.points = view.points;
    hud.keyframes = view.keyframes;
    hud.facets = view.facets;
    hud.has_view = view.serial != 0;
    hud.view_age_ms = view.frame_captured ? ms(now - *view.frame_captured) : -1;
    display_rate.event(now);
    hud.display_fps = display_rate.per_second(now);
    hud.render_fps = view_rate.per_second(now);
    hud.motion_to_photon_ms = last_mtp;
    hud.render_to_photon_ms = last_rtp;
    hud.recording = recording.isOpened();
    hud.console_clutch = clutch;
    hud.last_trial = now < notice_until ? notice : last_trial;
    if (const auto* target = task.active()) {
      hud.trial_active = true;
      hud.trial_letter = target->letter;
      hud.trial_s = task.elapsed_s(now);
      hud.trial_position_mm = task.last_residual().head<3>().norm() * 1000;
      hud.trial_angle_deg = task.last_residual().tail<3>().norm() * 180 / M_PI;
      hud.trial_within = task.within();
      for (const auto& h : task.history()) hud.trial_position_history_mm.push_back(float(h.y() * 1000));
      if (outline_trial != task.trials_started()) {
        outline = display::outline_in_view(*target, config.camera);
        outline_trial = task.trials_started();
      }
    }
    // The view at its place, the HUD's panels beside it where the window has room (over its
    // edges where it has not), each sized to its content.
    const display::ConsoleLayout layout =
        display::console_layout(float(w.window_width()), float(w.window_height()), float(config.camera.width),
                                float(config.camera.height), display::hud_content(hud, config.bounds), show_diag,
                                display::hud_style());
    w.place_view(layout.view.x, layout.view.y, layout.view_scale);
    const float vs = w.view_scale(), vx = w.view_x(), vy = w.view_y();
    ImDrawList* draw = ImGui::GetBackgroundDrawList();
    if (hud.trial_active) {
      // The letter's outline where it is in a view from the target pose: aligned, they coincide.
      for (const auto& line : outline) {
        std::vector<ImVec2> pts;
        for (const auto& p : line) pts.emplace_back(vx + float(p.x() + 0.5) * vs, vy + float(p.y() + 0.5) * vs);
        draw->AddPolyline(pts.data(), int(pts.size()), IM_COL32(255, 255, 255, 235), ImDrawFlags_Closed, 2.0f);
      }
    }
    const float view_w = float(config.camera.width) * vs, view_h = float(config.camera.height) * vs;
    if (raw) draw->AddRect(ImVec2(vx + 2, vy + 2), ImVec2(vx + view_w - 2, vy + view_h - 2), IM_COL32(230, 30, 30, 255), 0, 0, 4);
    display::draw_hud(hud, config.bounds, layout, show_hud, show_diag);
    cv::Mat window_rgb;
    auto swap = w.present(H, screenshot || recording.isOpened() ? &window_rgb : nullptr);
    if (!swap) return std::unexpected(swap.error());
    ++fig.frames;
    last_mtp = ms(swap->after_swap - l.sampled);
    fig.motion_to_photon_ms.push_back(last_mtp);
    fig.draw_ms.push_back(ms(swap->after_swap - now));
    if (view.serial != 0 && !raw) {
      last_rtp = ms(swap->after_swap - view.pose_sampled);
      fig.render_to_photon_ms.push_back(last_rtp);
    }
    // The log: the latency over the last 10 s, as the HUD shows it frame by frame.
    if (swap->after_swap - last_log >= std::chrono::seconds(10)) {
      std::vector<double> recent(fig.motion_to_photon_ms.begin() + std::ptrdiff_t(logged_from),
                                 fig.motion_to_photon_ms.end());
      std::sort(recent.begin(), recent.end());
      console::say(stderr, "pd-console: window {:.1f} fps, motion-to-photon p50 {:.1f} ms, p99 {:.1f} ms (last {:.0f} s)\n",
                   recent.size() / seconds(swap->after_swap - last_log), recent[recent.size() / 2],
                   recent[std::min(recent.size() - 1, recent.size() * 99 / 100)], seconds(swap->after_swap - last_log));
      last_log = swap->after_swap;
      logged_from = fig.motion_to_photon_ms.size();
    }
    if (recording.isOpened() && window_rgb.size() != recording_size) {
      // The window was resized: a recording keeps one frame size, so this one ends here.
      recording.release();
      notice = "recording stopped: the window was resized (R records again)";
      notice_until = swap->after_swap + std::chrono::seconds(5);
    }
    if (recording.isOpened() && !window_rgb.empty()) {
      cv::Mat bgr;
      cv::cvtColor(window_rgb, bgr, cv::COLOR_RGB2BGR);
      recording.write(bgr);
    }
    if (screenshot && !window_rgb.empty()) {
      const int n = ++fig.screenshots;
      if (auto r = write_png(out / fmt::format("screenshot_{}.png", n), window_rgb); !r) return std::unexpected(r.error());
      if (view.serial != 0) {
        if (auto r = write_png(out / fmt::format("view_{}.png", n), raw ? view.delayed : view.shown); !r)
          return std::unexpected(r.error());
      }
      nlohmann::json j = {
          {"view_rect", {vx, vy, view_w, view_h}},
          {"view_scale", vs},
          {"homography", {H(0, 0), H(0, 1), H(0, 2), H(1, 0), H(1, 1), H(1, 2), H(2, 0), H(2, 1), H(2, 2)}},
          {"mode", raw ? "raw delayed" : hud.mode},
          {"hud", display::hud_lines(hud, config.bounds)},
          {"hud_placement", display::placement_name(layout.placement)},
          {"window_size", {layout.window.w, layout.window.h}},
          {"hud_rects", nlohmann::json::array()},        // banner, left (status), right (state)
          {"hud_diag_rects", nlohmann::json::array()},   // the diagnostics: the console's, the remote's
      };
      for (const auto& p : {layout.banner, layout.status, layout.state})
        j["hud_rects"].push_back({p.rect.x, p.rect.y, p.rect.w, p.rect.h});
      for (const auto& p : {layout.diag_console, layout.diag_remote})
        j["hud_diag_rects"].push_back({p.rect.x, p.rect.y, p.rect.w, p.rect.h});
      if (auto r = sim::write_metrics((out / fmt::format("screenshot_{}.json", n)).string(), j); !r)
        return std::unexpected(r.error());
      console::say(stderr, "pd-console: screenshot {} ({})\n", (out / fmt::format("screenshot_{}.png", n)).string(),
                   raw ? "raw delayed" : hud.mode);
    }
    const std::optional<geo::Pose> camera_pose =
        view.serial != 0 ? std::optional(view.T_world_frame) : std::nullopt;
    if (auto done = task.update(clock_now(), l.desired, camera_pose, raw ? "raw delayed" : hud.mode))
      if (auto r = record_trial(*done); !r) return std::unexpected(r.error());
  }
  // A trial still running at the end is kept, as not aligned.
  task.abort(clock_now());
  if (auto done = task.update(clock_now(), geo::Pose::Identity(), std::nullopt, "")) {
    if (auto r = record_trial(*done); !r) return std::unexpected(r.error());
  }
  fig.seconds = seconds(clock_now() - start);
  fig.width = w.framebuffer_width();
  fig.height = w.framebuffer_height();
  return fig;
}

}  // namespace pd::console
