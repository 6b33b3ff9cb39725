// The operator window's own cost, which bounds its motion-to-photon latency from below: one
// frame is the late latch's homography, the view's quad, the HUD (all panels, a running trial
// with its outline) and the buffer swap, waited for. With a new 640x480 or 1280x720 view
// uploaded every frame (the worst case) and with the view resident (the window refreshing
// faster than views come). Needs a display: run under `xvfb-run -a -s "-screen 0 1920x1200x24"`.
//   build/bin/console_window_bench [--frames N] [--no-hud]
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>

#include <fmt/format.h>
#include <imgui.h>
#include <opencv2/imgproc.hpp>

#include "console/display/hud.h"
#include "console/display/timewarp.h"
#include "console/display/window_display.h"

namespace {

using Clock = std::chrono::steady_clock;

double pct(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[std::min(v.size() - 1, size_t(v.size() * p))];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pd;
  int frames = 200;
  bool with_hud = true;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) frames = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--no-hud")) with_hud = false;
    else {
      fmt::print(stderr, "console_window_bench: {}: unknown argument (--frames N, --no-hud)\n", argv[i]);
      return 2;
    }
  }
  for (auto [w, h] : {std::pair{640, 480}, {1280, 720}}) {
    auto win = display::WindowDisplay::open({w, h, false, false, "console_window_bench"});
    if (!win) {
      fmt::print(stderr, "console_window_bench: {} (run under xvfb-run)\n", win.error());
      return 1;
    }
    const auto camera = geo::CameraIntrinsics::elbow_camera(w, h);
    // A textured view, two of them so every upload changes the texture.
    cv::Mat views[2] = {cv::Mat(h, w, CV_8UC3), cv::Mat(h, w, CV_8UC3)};
    cv::randu(views[0], 0, 255);
    cv::GaussianBlur(views[0], views[0], {9, 9}, 3);
    cv::flip(views[0], views[1], 1);
    display::HudState hud;
    hud.mode = "model";
    hud.reason = "model: rose from plane";
    hud.link_up = true;
    hud.rtt_ms = 301;
    hud.view_age_ms = 260;
    hud.arm_known = true;
    hud.arm_lifecycle = "active";
    hud.arm_powered = true;
    hud.trial_active = true;
    hud.trial_letter = 'B';
    for (int i = 0; i < 200; ++i) hud.trial_position_history_mm.push_back(float(50 * std::exp(-i / 50.0)));
    const geo::Pose rendered = geo::look_at({0, 0, 0.8}, {0, 0, 0}, {0, -1, 0});
    geo::Pose shown = rendered;
    shown.translation() += geo::Vec3(0.004, -0.002, 0.001);
    const Eigen::Matrix3d H = display::timewarp_homography(camera, rendered, shown, 0.5);
    for (bool upload : {true, false}) {
      std::vector<double> ms;
      if (auto r = (*win)->set_view(views[0]); !r) {
        fmt::print(stderr, "console_window_bench: {}\n", r.error());
        return 1;
      }
      for (int f = 0; f < frames + 10; ++f) {
        const auto t0 = Clock::now();
        if (upload) (void)(*win)->set_view(views[f % 2]);
        (*win)->poll_keys();
        (*win)->begin_frame();
        const float vs = (*win)->view_scale();
        const display::HudLayout layout =
            display::hud_layout((*win)->view_x(), (*win)->view_y(), float(w) * vs, float(h) * vs);
        ImDrawList* draw = ImGui::GetBackgroundDrawList();
        ImVec2 letter[12];
        for (int k = 0; k < 12; ++k)
          letter[k] = ImVec2(float(w) / 2 + 30 * std::cos(k * 0.52f), float(h) / 2 + 30 * std::sin(k * 0.52f));
        draw->AddPolyline(letter, 12, IM_COL32(255, 255, 255, 235), ImDrawFlags_Closed, 2.0f);
        display::draw_hud(hud, {}, layout, with_hud, false);
        auto t = (*win)->present(H, nullptr);
        if (!t) {
          fmt::print(stderr, "console_window_bench: {}\n", t.error());
          return 1;
        }
        if (f >= 10) ms.push_back(std::chrono::duration<double, std::milli>(t->after_swap - t0).count());
      }
      fmt::print("window {}x{} ({}){}, {}: frame (latch to swap) p50 {:.2f} ms, p99 {:.2f} ms: {:.0f} fps at most\n", w, h,
                 (*win)->renderer(), with_hud ? "" : " without the HUD", upload ? "a new view every frame" : "the view resident", pct(ms, 0.5),
                 pct(ms, 0.99), 1000.0 / pct(ms, 0.5));
    }
  }
  return 0;
}
