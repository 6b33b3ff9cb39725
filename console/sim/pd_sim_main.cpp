// pd-sim: the whole rig on mock hardware in one process, scored against ground truth.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "console/common/cli.h"
#include "console/common/program.h"
#include "console/display/console_keys.h"
#include "console/display/hud.h"
#include "console/display/window_display.h"
#include "console/sim/metrics_writer.h"
#include "console/sim/rig_config.h"
#include "console/sim/rig_sim.h"

namespace {

int run(int argc, char** argv) {
  using namespace pd;
  sim::SimOptions o;
  bool help = false, print_config = false, window = false;
  const std::vector<cli::Flag> flags = {
      cli::number_flag("duration", "simulated seconds of the standard motion (default 10)", o.duration_s, 0.1, 3600),
      cli::number_flag("delay", "round-trip link delay in seconds (default 0.3)", o.delay_s, 0.0, 10.0),
      cli::number_flag("jitter", "extra one-way delay, uniform in [0, J] seconds (default 0.005)", o.jitter_s, 0.0, 1.0),
      cli::number_flag("loss", "probability a link message is lost (default 0)", o.loss, 0.0, 0.9),
      cli::text_flag("out", "output folder (default pd-sim-out)", o.out_dir),
      {"size", true, "image size WxH (default 640x480)",
       [&](const std::string& v) -> std::expected<void, std::string> {
         auto s = cli::parse_size(v, 64, 4096);
         if (!s) return std::unexpected(s.error());
         if (s->first % 2 || s->second % 2) return std::unexpected(fmt::format("width and height must be even, got '{}'", v));
         o.width = s->first, o.height = s->second;
         return {};
       }},
      cli::seed_flag("seed", "seed for noise, jitter and loss (default 1)", o.seed),
      sim::rig_config_flag("rig configuration, JSON (see --print-config)", o.rig),
      cli::switch_flag("print-config", "print the rig configuration in effect, as JSON, and exit", print_config),
      sim::mode_flag(o.forced_mode),
      cli::switch_flag("save-frames", "write every displayed frame: truth | delayed | plane over structure | model | shown",
                       o.save_frames),
      cli::switch_flag("can-log", "log every frame on the simulated CAN bus to OUT/can.log (candump -L format)", o.can_log),
      cli::switch_flag("window", "show each view in a window as it is drawn, in simulated time (Esc or closing it "
                       "ends the run; 5 toggles the raw delayed video, H the HUD, F12 writes OUT/window_N.png)", window),
      cli::switch_flag("help", "this text", help),
  };
  if (auto r = cli::parse(argc, argv, flags); !r) {
    fmt::print(stderr, "pd-sim: {}\n", r.error());
    return 2;
  }
  if (help) {
    fmt::print("{}", cli::usage("pd-sim",
                                "Runs both sites and the mock rig (Phantom, WAM on CAN, camera) on a simulated clock\n"
                                "and scores each predictive-display mode against the true view at the desired pose.\n"
                                "Writes OUT/metrics.json and OUT/frames/*.png (every 30th frame, or all with "
                                "--save-frames).",
                                flags));
    return 0;
  }

  if (print_config) {
    fmt::print("{}\n", sim::to_json(o.rig).dump(2));
    return 0;
  }

  // The output folder named by --out: a file there, or a folder that cannot be made, is the
  // flag's error, said before the run rather than after it.
  {
    std::error_code ec;
    if (std::filesystem::exists(o.out_dir, ec) && !std::filesystem::is_directory(o.out_dir, ec)) {
      fmt::print(stderr, "pd-sim: --out: {}: is a file, not a folder\n", o.out_dir);
      return 2;
    }
    std::filesystem::create_directories(o.out_dir, ec);
    if (ec) {
      fmt::print(stderr, "pd-sim: --out: {}: cannot create: {}\n", o.out_dir, ec.message());
      return 2;
    }
  }
  const bool tty = ::isatty(STDERR_FILENO);
  int last_decile = -1;
  auto progress = [&](double f) {
    if (tty) {
      fmt::print(stderr, "\rpd-sim: {:5.1f}% of {:.1f} s simulated", 100.0 * f, o.duration_s);
    } else if (static_cast<int>(f * 10) != last_decile) {
      last_decile = static_cast<int>(f * 10);
      fmt::print(stderr, "pd-sim: {}% of {:.1f} s simulated\n", last_decile * 10, o.duration_s);
    }
  };
  // The window, when asked for: what the simulated operator sees, frame by frame.
  std::unique_ptr<display::WindowDisplay> win;
  if (window) {
    auto w = display::WindowDisplay::open({o.width, o.height, false, false, "pd-sim"});
    if (!w) {
      fmt::print(stderr, "pd-sim: --window: {} (run without --window to only write the figures)\n", w.error());
      return 1;
    }
    win = std::move(*w);
  }
  bool raw = false, show_hud = true;
  int window_shots = 0;
  std::string window_error;
  auto show = [&](const sim::SimView& v) {
    win->make_current();
    bool shot = false;
    for (int key : win->poll_keys()) {
      const auto a = display::action_for_key(key);
      if (a == display::ConsoleAction::Quit) return false;
      if (a == display::ConsoleAction::ModeRawDelayed) raw = !raw;
      if (a == display::ConsoleAction::ToggleHud) show_hud = !show_hud;
      if (a == display::ConsoleAction::Screenshot) shot = true;
    }
    if (auto r = win->set_view(raw ? v.newest.rgb : v.views.shown_rgb(v.newest)); !r) {
      window_error = r.error();
      return false;
    }
    win->begin_frame();
    display::HudState h;
    h.mode = std::string(predict::mode_name(v.views.shown));
    h.reason = v.views.reason;
    h.forced = o.forced_mode.has_value();
    h.raw_delayed = raw;
    h.view_age_ms = v.frame_age_ms;
    h.link_up = true;
    h.link_state = fmt::format("simulated, t = {:.2f} s", v.sim_time_s);
    h.rtt_ms = o.delay_s * 1000;
    if (v.model) {
      h.model_version = v.model->version;
      h.points = v.model->points.size();
      h.keyframes = v.model->keyframes.size();
      h.facets = v.model->mesh_triangles.size();
    }
    if (v.arm) {
      h.arm_known = true;
      h.arm_lifecycle = v.arm->lifecycle;
      h.arm_fault = v.arm->fault;
      h.arm_powered = v.arm->powered;
    }
    h.master_clutch = v.clutched;
    h.buttons = v.buttons;
    const float vs = win->view_scale();
    display::draw_hud(h, {}, display::hud_layout(win->view_x(), win->view_y(), o.width * vs, o.height * vs), show_hud,
                      false);
    cv::Mat back;
    if (auto r = win->present(Eigen::Matrix3d::Identity(), shot ? &back : nullptr); !r) {
      window_error = r.error();
      return false;
    }
    if (shot && !back.empty()) {
      cv::Mat bgr;
      cv::cvtColor(back, bgr, cv::COLOR_RGB2BGR);
      const auto p = std::filesystem::path(o.out_dir) / fmt::format("window_{}.png", ++window_shots);
      if (!cv::imwrite(p.string(), bgr)) fmt::print(stderr, "pd-sim: {}: could not write\n", p.string());
    }
    return !win->should_close();
  };
  auto result = sim::run_simulation(o, progress, win ? sim::ViewObserver(show) : sim::ViewObserver());
  if (!window_error.empty()) {
    fmt::print(stderr, "pd-sim: the window: {}\n", window_error);
    return 1;
  }
  if (tty) fmt::print(stderr, "\n");
  if (!result) {
    fmt::print(stderr, "pd-sim: {}\n", result.error());
    return 1;
  }
  const auto metrics = sim::metrics_json(o, *result);
  const std::string path = (std::filesystem::path(o.out_dir) / "metrics.json").string();
  if (auto w = sim::write_metrics(path, metrics); !w) {
    fmt::print(stderr, "pd-sim: {} (check that the folder is writable)\n", w.error());
    return 1;
  }
  const auto& m = metrics["modes"];
  // null (no frames to average over) prints as n/a.
  auto fig = [](const nlohmann::json& v, const char* f, double scale = 1.0) {
    return v.is_number() && std::isfinite(v.get<double>()) ? fmt::format(fmt::runtime(f), v.get<double>() * scale)
                                                           : std::string("n/a");
  };
  fmt::print("pd-sim: {} frames ({} moving) on {}\n", result->frames, result->moving_frames, result->renderer);
  for (const auto& name : {"delayed", "plane", "structure", "model", "shown"})
    if (m.contains(name))
      fmt::print("  {:8} PSNR {} dB (moving {})  SSIM {} (moving {})\n", name, fig(m[name]["psnr_db"], "{:6.2f}"),
                 fig(m[name]["psnr_db_moving"], "{:6.2f}"), fig(m[name]["ssim"], "{:.3f}"),
                 fig(m[name]["ssim_moving"], "{:.3f}"));
  fmt::print("  predict p50 {} ms, p99 {} ms\n", fig(metrics["timing"]["predict_ms_p50"], "{:.2f}"),
             fig(metrics["timing"]["predict_ms_p99"], "{:.2f}"));
  for (const auto& name : {"plane", "structure", "model"})
    fmt::print("  {:9} shown {:5.1f}% of frames, render p50 {} ms, p99 {} ms\n", name,
               100 * metrics["mode_share"][name].get<double>(), fig(metrics["timing"]["render_ms_p50"][name], "{:.1f}"),
               fig(metrics["timing"]["render_ms_p99"][name], "{:.1f}"));
  const auto& rc = metrics["recon"];
  if (result->recon.enabled)
    fmt::print("  recon    ATE {} mm (kinematics {}), points {} (median error {} mm), {} keyframes, {} lost frames, "
               "tracking p50 {} ms, p99 {} ms\n",
               fig(rc["ate_cm"], "{:.2f}", 10.0), fig(rc["kinematics_ate_cm"], "{:.2f}", 10.0), rc["points"].dump(),
               fig(rc["point_err_cm"], "{:.2f}", 10.0), rc["keyframes"].dump(), rc["lost_frames"].dump(),
               fig(rc["tracking_ms_p50"], "{:.1f}"), fig(rc["tracking_ms_p99"], "{:.1f}"));
  if (result->recon.enabled)
    fmt::print("  carving  {} facets (median {} mm from the surface), {} per frame p50, written to {}\n",
               rc["mesh_facets"].dump(), fig(rc["mesh_err_cm"], "{:.1f}", 10.0), fig(rc["carve_ms_p50"], "{:.1f} ms"),
               result->recon.mesh_path);
  fmt::print("wrote {} and {} frames in {}/frames\n", path, result->saved_frames.size(), o.out_dir);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return pd::console::run_main("pd-sim", run, argc, argv); }
