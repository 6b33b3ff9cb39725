#include "console/operator/console_program.h"

#include <cmath>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "console/common/program.h"
#include "console/display/console_keys.h"
#include "console/display/offscreen_display.h"
#include "console/operator/view_slot.h"
#include "console/sim/alignment_targets.h"
#include "console/sim/metrics_writer.h"
#include "console/sim/mock_operator_rig.h"
#include "console/sim/rig_config.h"
#include "console/sim/statistics.h"
#include "console/sim/view_scoring.h"
#include "core/link/zmq_link.h"
#include "core/predict/view_pipeline.h"
#include "core/render/egl_context.h"
#include "core/site/operator_site.h"
#include "mocks/scene/scene_renderer.h"

namespace pd::console {

namespace {
namespace fs = std::filesystem;

double ms(Duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// An exception out of a thread would abort at once; caught, it ends the run in order (the
// master thread stopped, the window closed) and shut_down reports it.
class ThreadError {
 public:
  explicit ThreadError(std::atomic<bool>& stop) : stop_(stop) {}
  void run(const char* what, const std::function<void()>& body) {
    try {
      body();
    } catch (const std::exception& e) {
      set(fmt::format("{}: {}", what, e.what()));
    } catch (...) {
      set(fmt::format("{}: an exception that is not a std::exception", what));
    }
  }
  std::string error() const {
    std::lock_guard lock(mutex_);
    return error_;
  }

 private:
  void set(std::string e) {
    std::lock_guard lock(mutex_);
    if (error_.empty()) error_ = std::move(e);
    stop_ = true;
  }
  std::atomic<bool>& stop_;
  mutable std::mutex mutex_;
  std::string error_;
};

// Stops `stop`'s threads and joins this one on every way out (a joinable thread at exit aborts).
struct JoinOnExit {
  std::atomic<bool>& stop;
  std::thread& t;
  ~JoinOnExit() {
    stop = true;
    if (t.joinable()) t.join();
  }
};

ConsoleFailure failure(int exit_code, std::string message) { return {exit_code, std::move(message)}; }

}  // namespace

// ---- The options ----

ConsoleOptions::ConsoleOptions() {
  sim.out_dir = "pd-console-out";
  sim.delay_s = 0;
  sim.jitter_s = 0;
  sim.duration_s = -1;   // not given: 10 s, or with --window until the window is closed
  window_config.window.width = window_config.window.height = 0;   // not given: the view's size
}

std::vector<cli::Flag> console_flags(ConsoleOptions& c) {
  sim::SimOptions& o = c.sim;
  ConsoleWindowConfig& wc = c.window_config;
  std::vector<cli::Flag> flags = link_flags(c.link, link::LinkRole::Operator);
  flags.insert(flags.end(), {
      cli::number_flag("duration", "seconds of the standard motion, from when the remote answers (default 10; with "
                       "--window, until the window is closed)", o.duration_s, 0.1, 1e6),
      cli::number_flag("connect-timeout", "seconds to wait for the remote before giving up (default 30)",
                       c.connect_timeout_s, 0.1, 3600),
      cli::number_flag("display-hz", "views a second (default 30)", o.display_hz, 1, 240),
      cli::text_flag("out", "output folder: metrics.json and frames/ (default pd-console-out)", o.out_dir),
      sim::rig_config_flag("rig configuration, JSON (the same file as pd-remote's)", o.rig),
      cli::size_flag("size", "view size WxH, the camera's (default 640x480)", o.width, o.height, 64, 4096),
      cli::seed_flag("seed", "seed for the master's encoder zero and the link's loss (default 1)", o.seed),
      sim::mode_flag(o.forced_mode),
      cli::switch_flag("score-all", "draw and score every mode every view, as pd-sim does (default: the structure "
                       "warp only where the model view cannot be shown)", c.score_all),
      cli::switch_flag("save-frames", "write every view: truth | delayed | plane | structure | model | shown", o.save_frames),
      cli::switch_flag("window", "show the views in the operator's window (keys: see --help)", c.window),
      cli::switch_flag("fullscreen", "the window full-screen on the primary monitor", wc.window.fullscreen),
      cli::size_flag("window-size", "the window's size WxH (default: the view's)", wc.window.width, wc.window.height, 64,
                     8192),
      cli::number_flag("window-hz", "the window's frames a second (default: the monitor's refresh rate; Xvfb reports "
                       "60)", wc.display_hz, 1, 500),
      cli::switch_flag("headless", "no window: write the views (OUT/frames, --video MP4); the default", c.headless),
      cli::switch_flag("offscreen", "with --window, where there is no desktop: the same console (HUD, latch, trials) on a "
                       "plain EGL surface, its frames recorded (--record) instead of shown", c.offscreen),
      cli::switch_flag("record", "with --window: record the window from the start to OUT/recording_1.mp4 (R toggles)",
                       wc.record),
      cli::number_flag("screenshot-every", "with --window: a screenshot every S seconds, as F12 takes one",
                       wc.screenshot_every_s, 0.05, 3600),
      cli::number_flag("max-view-age", "ms: an older view is flagged in the HUD's banner (default 1000)",
                       wc.bounds.max_view_age_ms, 1, 1e6),
      cli::switch_flag("trial", "start the alignment task's first trial at once (T starts the next)", wc.start_trial),
      cli::text_flag("video", "headless: also write the shown views to this MP4 file, in real time at --display-hz",
                     c.video),
      cli::switch_flag("at-rest", "the mock operator lifts the stylus and holds it still (no standard motion)",
                       c.at_rest),
      cli::switch_flag("help", "this text", c.help),
  });
  return flags;
}

std::string console_usage() {
  ConsoleOptions o;
  return cli::usage("pd-console",
                    "The operator site: the master (the mock Phantom on the standard motion), the predictor\n"
                    "and the view, connected to pd-remote. Writes OUT/metrics.json (pd-sim's keys, plus\n"
                    "`link`) and OUT/frames/*.png, each view scored against the true view. With --window\n"
                    "the views are shown, late-latched to the master, with the HUD; its keys:\n" +
                        display::key_help(),
                    console_flags(o));
}

std::expected<void, std::string> ConsoleOptions::Check() const {
  const ConsoleWindowConfig& wc = window_config;
  const bool size_given = wc.window.width > 0;
  if (window && headless) return std::unexpected("--headless: not with --window");
  if (!window && (wc.window.fullscreen || wc.start_trial || size_given || offscreen || wc.record ||
                  wc.screenshot_every_s > 0)) {
    return std::unexpected(fmt::format("--{}: only with --window", wc.window.fullscreen ? "fullscreen"
                                                                   : wc.start_trial     ? "trial"
                                                                   : offscreen          ? "offscreen"
                                                                   : wc.record          ? "record"
                                                                   : size_given         ? "window-size"
                                                                                        : "screenshot-every"));
  }
  if (offscreen && wc.window.fullscreen)
    return std::unexpected("--fullscreen: not with --offscreen (no screen to fill)");
  if (window && !video.empty())
    return std::unexpected("--video: only without --window (in the window, R records what it shows)");
  return {};
}

void ConsoleOptions::apply_defaults() {
  if (sim.duration_s < 0) sim.duration_s = window ? 1e6 : 10;
  if (window && window_config.window.width <= 0)
    window_config.window.width = sim.width, window_config.window.height = sim.height;
}

std::expected<ConsoleOptions, ConsoleFailure> parse_console_options(int argc, char** argv) {
  ConsoleOptions o;
  {
    const std::vector<cli::Flag> flags = console_flags(o);
    if (auto r = cli::parse(argc, argv, flags); !r) return std::unexpected(failure(2, r.error()));
  }
  if (o.help) return o;
  if (auto c = o.Check(); !c) return std::unexpected(failure(2, c.error()));
  o.apply_defaults();
  return o;
}

// ---- The program's state, from the set-up to the report ----

struct ConsoleProgram::State {
  State(const ConsoleOptions& options, std::atomic<bool>& stop_flag)
      : opt(options),
        o(opt.sim),
        stop(stop_flag),
        scene(mocks::SyntheticScene::workbench()),
        camera(geo::CameraIntrinsics::elbow_camera(o.width, o.height)),
        thread_error(stop_flag) {}

  std::expected<void, std::string> run_views();
  std::expected<void, ConsoleFailure> run_window();
  Latch latch();

  ConsoleOptions opt;
  sim::SimOptions& o;   // opt.sim: the run's figures (delay_s becomes the measured round trip)
  std::atomic<bool>& stop;
  SteadyClock clock;
  const mocks::SyntheticScene scene;
  const geo::CameraIntrinsics camera;
  link::NetworkConfig net;
  std::unique_ptr<link::ZmqLink> link;

  // From connect: the master and the site, the view pipeline's configuration.
  double plane_depth = 0;
  predict::ViewPipelineConfig view_config;
  TimePoint start{};
  std::unique_ptr<sim::MockOperatorRig> mock;
  std::mutex op_mutex;   // the master thread and the view share the site
  std::unique_ptr<site::OperatorSite> op;
  // The master thread's newest pose, for the window's late latch: its own small lock, so the
  // latch never waits behind a frame being decoded under the site's.
  std::mutex pose_mutex;
  std::pair<geo::Pose, TimePoint> pose_now;
  ThreadError thread_error;
  std::thread master_thread;

  // The run's figures.
  sim::SimResult result;
  std::vector<double> frame_age_ms;
  uint64_t views_link_lost = 0, link_losses = 0;
  ViewSlot slot;   // the window's view, with --window
  cv::VideoWriter video_out;
  int64_t video_written = 0;
  TimePoint video_start{};
  std::optional<WindowFigures> shown;   // what the window showed, with --window

  // What the window reads from the site at each latch.
  display::HudState site_hud;
  TimePoint site_hud_time{};
  uint64_t button2_presses = 0;
};

ConsoleProgram::ConsoleProgram(std::unique_ptr<State> s) : s_(std::move(s)) {}

ConsoleProgram::~ConsoleProgram() {
  s_->stop = true;
  if (s_->master_thread.joinable()) s_->master_thread.join();
}

// ---- The set-up ----

std::expected<std::unique_ptr<ConsoleProgram>, ConsoleFailure> ConsoleProgram::set_up(const ConsoleOptions& options,
                                                                                     std::atomic<bool>& stop) {
  auto s = std::make_unique<State>(options, stop);
  const sim::SimOptions& o = s->o;
  auto net = network_config(options.link, link::LinkRole::Operator, "pd-console", o.seed);
  if (!net) return std::unexpected(failure(2, net.error()));
  s->net = std::move(*net);
  std::error_code ec;
  fs::create_directories(fs::path(o.out_dir) / "frames", ec);
  if (ec) return std::unexpected(failure(2, fmt::format("--out: {}: cannot create: {}", o.out_dir, ec.message())));
  fs::remove(fs::path(o.out_dir) / "metrics.json", ec);
  auto link = link::ZmqLink::open(link::LinkRole::Operator, s->net, s->clock);
  if (!link) return std::unexpected(failure(1, link.error()));
  s->link = std::move(*link);
  return std::unique_ptr<ConsoleProgram>(new ConsoleProgram(std::move(s)));
}

std::expected<void, ConsoleFailure> ConsoleProgram::connect() {
  State& s = *s_;
  const sim::SimOptions& o = s.o;
  auto& clock = s.clock;
  say(stderr, "pd-console: connecting to {}\n", s.net.endpoint);
  const TimePoint connect_start = clock.now();
  std::string last_wait;
  while (!s.stop && !s.link->peer_present()) {
    const auto st = s.link->status();
    if (st.counters.refused_second_operator > 0 && st.error != last_wait) {   // another console is in control
      say(stderr, "pd-console: {}\n", st.error);
      last_wait = st.error;
    }
    if (st.state == link::LinkState::Refused)
      return std::unexpected(failure(1, fmt::format("the remote refused this console: {}", st.error)));
    if (clock.now() - connect_start > from_seconds(s.opt.connect_timeout_s)) {
      return std::unexpected(failure(
          1, fmt::format("no remote answered at {} within {} s{}{} (is pd-remote running, with this console's .pub in "
                         "its --allow? is --server-key the remote's .pub? a firewall in between?)",
                         s.net.endpoint, s.opt.connect_timeout_s, st.error.empty() ? "" : ": ", st.error)));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  say(stderr, "pd-console: connected to {} ({})\n", s.net.endpoint, s.link->status().peer_program);

  s.plane_depth = o.rig.plane_depth_fraction_of_reach * o.rig.reach_m;
  // The views pd-sim draws, from the frames and the model that crossed the link.
  s.view_config.predictor = {s.plane_depth, 16};
  s.view_config.selector.forced = o.forced_mode;
  s.view_config.model_keyframes = o.model_keyframes;
  s.view_config.render_all = s.opt.score_all;

  // The operator takes the master now; the motion's script starts with the stylus in the inkwell.
  s.start = clock.now();
  s.mock = std::make_unique<sim::MockOperatorRig>(o.rig, s.scene, clock, s.start, o.seed, s.opt.at_rest);
  s.op = std::make_unique<site::OperatorSite>(clock, s.mock->master, *s.link, s.mock->teleop, o.rig.home());
  s.pose_now = {o.rig.home(), clock.now()};
  s.master_thread = std::thread([&s] { s.thread_error.run("the master thread", [&s] {
    TimePoint next = s.clock.now();
    for (uint64_t k = 1; !s.stop; ++k) {
      // Behind (a loaded machine): skip the missed ticks rather than run them back to back,
      // which would keep the view waiting for the lock. The driver reads every report due.
      next = std::max(next + std::chrono::milliseconds(1), s.clock.now());
      s.clock.sleep_until(next);
      std::lock_guard lock(s.op_mutex);
      s.op->master_tick();
      if (k % 10 == 0) s.op->send_command();
      std::lock_guard pose_lock(s.pose_mutex);
      s.pose_now = {s.op->desired(), s.op->last_master_time()};
    }
  }); });
  return {};
}

// ---- The run ----

// The views: drawn, scored and written on this thread, or with --window on their own (the
// window keeps the main thread, GLFW's rule), each with its own GL context.
std::expected<void, std::string> ConsoleProgram::State::run_views() {
  auto gl = render::EglContext::create_headless();
  if (!gl) return std::unexpected("the view's renderer: " + gl.error());
  result.renderer = fmt::format("{} ({})", (*gl)->renderer(), (*gl)->platform());
  auto truth_renderer = mocks::SceneRenderer::create(scene, camera);
  if (!truth_renderer) return std::unexpected("the truth renderer: " + truth_renderer.error());
  (*truth_renderer)->set_blur(o.rig.camera_blur_sigma_px);
  auto pipeline = predict::ViewPipeline::create(camera, view_config);
  if (!pipeline) return std::unexpected(pipeline.error());
  predict::Views views;
  bool was_up = true, op_anchored_reported = false;
  TimePoint up_since = start;   // the link's last (re)connection: the remote has 2 s from it to say where the arm is
  cv::Mat truth;
  predict::Mode last_mode = predict::Mode::Delayed;
  const Duration period = from_seconds(1.0 / o.display_hz);
  const TimePoint end = start + from_seconds(o.duration_s);
  TimePoint next_view = start;
  while (!stop && clock.now() < end) {
    next_view += period;
    clock.sleep_until(next_view);
    if (auto m = slot.take_mode_request()) (*pipeline)->set_forced(*m);
    std::optional<predict::ReceivedFrame> newest;
    std::shared_ptr<const predict::SceneModel> model;
    geo::Pose desired;
    TimePoint sampled;
    bool up;
    std::vector<std::pair<TimePoint, geo::Pose>> arrived;
    {
      std::lock_guard lock(op_mutex);
      op->take_messages();
    }
    // Frames and keyframe images decoded, the model rebuilt: not under the lock the master
    // thread needs every millisecond.
    op->decode_frames();
    op->apply_model_updates();
    model = op->model();             // immutable: an update replaces it
    {
      std::lock_guard lock(op_mutex);
      op->publish_frames();
      arrived = op->take_frame_poses();
      newest = op->newest_frame();   // shares the pixels: a newer frame gets a new buffer
      desired = op->desired();       // the pose the operator wants now, as late as possible
      sampled = op->last_master_time();
      up = op->link_up();
    }
    (*pipeline)->note_frames(arrived);
    if (up != was_up) {
      const auto s = link->status();
      say(stderr, "pd-console: link {}{}{}\n", up ? "back" : "lost", s.error.empty() || up ? "" : ": ",
          up ? "" : s.error);
      if (!up) ++link_losses;
      if (up) {   // a new connection: teleop anchors again on the arm's first report after it
        up_since = clock.now();
        op_anchored_reported = false;
      }
      was_up = up;
    }
    if (up && !op_anchored_reported && clock.now() - up_since > std::chrono::seconds(2)) {
      bool anchored;
      {
        std::lock_guard lock(op_mutex);
        anchored = op->anchored();
      }
      if (!anchored) {
        say(stderr, "pd-console: connected, but the remote has not said where the arm is (is its arm running? "
            "see pd-remote's log); no command is sent until it does\n");
        op_anchored_reported = true;
      }
    }
    if (!up) ++views_link_lost;
    if (!newest) continue;
    if (newest->rgb.cols != o.width || newest->rgb.rows != o.height)
      return std::unexpected(fmt::format("the remote's camera sends {}x{} frames, this console draws {}x{} views: run "
                                         "pd-console with --size {}x{} (--window-size scales the window)",
                                         newest->rgb.cols, newest->rgb.rows, o.width, o.height, newest->rgb.cols,
                                         newest->rgb.rows));
    if (newest->local_capture_time) frame_age_ms.push_back(ms(clock.now() - *newest->local_capture_time));
    if (auto r = (*pipeline)->render(*newest, desired, model.get(), views); !r)
      return std::unexpected("the view: " + r.error());
    if (opt.window) {
      RenderedView v;
      v.shown = views.shown_rgb(*newest).clone();
      v.delayed = newest->rgb;
      v.T_world_rendered = desired;
      v.T_world_frame = newest->T_world_camera;
      v.pose_sampled = sampled;
      v.frame_captured = newest->local_capture_time;
      v.mode = views.shown;
      v.reason = views.reason;
      v.model_version = model ? model->version : 0;
      v.points = model ? model->points.size() : 0;
      v.keyframes = model ? model->keyframes.size() : 0;
      v.facets = model ? model->mesh_triangles.size() : 0;
      slot.put(std::move(v));
    }
    if (video_out.isOpened()) {
      // In real time at --display-hz: a view that took longer than a period is repeated.
      const TimePoint now = clock.now();
      if (video_written == 0) video_start = now;
      const int64_t due = 1 + int64_t(seconds(now - video_start) * o.display_hz);
      cv::Mat bgr;
      if (video_written < due) cv::cvtColor(views.shown_rgb(*newest), bgr, cv::COLOR_RGB2BGR);
      for (; video_written < due; ++video_written) video_out.write(bgr);
    }
    if (auto r = (*truth_renderer)->render(desired, truth); !r) return std::unexpected("the truth: " + r.error());
    sim::score_views(result, views, *newest, truth, sim::is_moving(desired, newest->T_world_camera));
    if (views.shown != last_mode) {
      say(stderr, "pd-console: showing {}: {}\n", predict::mode_name(views.shown), views.reason);
      last_mode = views.shown;
    }
    if (o.save_frames || result.frames % 30 == 1) {
      const std::string banner =
          up ? fmt::format("{} | age {:.0f} ms | model v{}", predict::mode_name(views.shown),
                           frame_age_ms.empty() ? 0.0 : frame_age_ms.back(), model ? model->version : 0)
             : std::string("LINK LOST: last frame");
      const std::string path =
          (fs::path(o.out_dir) / "frames" / fmt::format("frame_{:05d}.png", result.frames)).string();
      if (!cv::imwrite(path, sim::preview_sheet(truth, *newest, views, banner)))
        return std::unexpected(fmt::format("{}: could not write the PNG (disk full?)", path));
      result.saved_frames.push_back(path);
    }
  }
  return {};
}

// What the window reads from the site at each latch: the pose at once, the HUD's text no
// more than 10 times a second and never waiting for the site.
Latch ConsoleProgram::State::latch() {
  Latch l;
  {
    std::lock_guard lock(pose_mutex);
    std::tie(l.desired, l.sampled) = pose_now;
  }
  const TimePoint now = clock.now();
  std::unique_lock lock(op_mutex, std::defer_lock);
  if (now - site_hud_time < std::chrono::milliseconds(100) || !lock.try_lock()) {
    l.hud = site_hud;
    l.button2_presses = button2_presses;
    return l;
  }
  site_hud_time = now;
  const auto s = link->status();
  display::HudState& h = site_hud;
  h.link_up = op->link_up();
  h.link_state = std::string(link::link_state_name(s.state));
  h.rtt_ms = s.clock ? s.clock->rtt_ns / 1e6 : -1;
  const double run_s = seconds(now - start);
  h.down_mbit_s = run_s > 0 ? s.counters.bytes_received * 8 / run_s / 1e6 : 0;
  h.link_losses = op->counters().link_losses;
  h.lost_messages = s.counters.gaps;
  if (const auto& a = op->arm_report()) {
    h.arm_known = true;
    h.arm_lifecycle = a->lifecycle;
    h.arm_fault = a->fault;
    h.arm_powered = a->powered;
  }
  h.master_clutch = op->clutched();
  h.buttons = op->master_buttons();
  button2_presses = op->button2_presses();
  const auto mc = mock->master.counters();
  const auto& oc = op->counters();
  h.diagnostics = {
      {"master.reports", double(mc.reports)},          {"master.bad_reports", double(mc.bad_reports)},
      {"master.sequence_gaps", double(mc.sequence_gaps)}, {"master.read_errors", double(mc.read_errors)},
      {"master.reconnects", double(mc.reconnects)},    {"operator.commands_sent", double(oc.commands_sent)},
      {"operator.commands_held", double(oc.commands_held)}, {"operator.frames_received", double(oc.frames_received)},
      {"operator.frames_rejected", double(oc.frames_rejected)}, {"operator.stale_frames", double(oc.stale_frames)},
      {"link.received", double(s.counters.received)},  {"link.sent", double(s.counters.sent)},
      {"link.gaps", double(s.counters.gaps)},          {"link.late", double(s.counters.late)},
      {"link.duplicates", double(s.counters.duplicates)}, {"link.malformed", double(s.counters.malformed)},
      {"link.dropped_video", double(s.counters.dropped_video)}, {"link.disconnects", double(s.counters.disconnects)},
  };
  h.diagnostics.emplace_back("operator.bad_remote_counters", double(oc.bad_remote_counters));
  h.remote_report_age_s = -1;
  if (const auto& r = op->remote_report()) {
    h.diagnostics.insert(h.diagnostics.end(), r->counters.begin(), r->counters.end());
    h.remote_report_age_s = seconds(now - r->received);
  }
  l.hud = site_hud;
  l.button2_presses = button2_presses;
  return l;
}

// The views on their own thread, the window (or the offscreen console) on this one.
std::expected<void, ConsoleFailure> ConsoleProgram::State::run_window() {
  std::expected<void, std::string> views_done;
  std::thread view_thread([&] { thread_error.run("the view thread", [&] {
    views_done = run_views();
    stop = true;   // the run's --duration is over, or the views failed: close the window
  }); });
  JoinOnExit stop_views{stop, view_thread};
  ConsoleWindowConfig wc = opt.window_config;
  wc.out_dir = o.out_dir;
  wc.camera = camera;
  wc.plane_depth = plane_depth;
  // A window on the desktop, or the same console on a plain EGL surface where there is none.
  std::expected<std::unique_ptr<display::ConsoleDisplay>, std::string> screen;
  if (opt.offscreen) {
    auto d = display::OffscreenDisplay::open(wc.window.width, wc.window.height,
                                             wc.display_hz > 0 ? wc.display_hz : 60.0);
    if (d) screen = std::move(*d);
    else screen = std::unexpected(d.error());
  } else {
    auto d = display::WindowDisplay::open(wc.window);
    if (d) screen = std::move(*d);
    else screen = std::unexpected(d.error());
  }
  std::expected<WindowFigures, std::string> f = std::unexpected(screen ? "" : screen.error());
  if (screen) {
    f = run_console_window(wc,
                           {slot, [this] { return latch(); },
                            [this](bool on) {
                              std::lock_guard lock(op_mutex);
                              op->set_console_clutch(on);
                            },
                            sim::alignment_targets(scene)},
                           **screen, stop);
  }
  stop = true;
  view_thread.join();
  if (!f) {
    return std::unexpected(failure(1, fmt::format("the {}: {} (run without --window to write the views instead{})",
                                                  opt.offscreen ? "offscreen console" : "window", f.error(),
                                                  opt.offscreen ? "" : ", or add --offscreen")));
  }
  if (!views_done) return std::unexpected(failure(1, views_done.error()));
  shown = std::move(*f);
  return {};
}

std::expected<void, ConsoleFailure> ConsoleProgram::run() {
  State& s = *s_;
  for (const char* m : {"delayed", "plane", "structure", "model", "shown"}) s.result.modes[m];
  if (s.opt.window) return s.run_window();
  if (!s.opt.video.empty()) {
    s.video_out.open(s.opt.video, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), s.o.display_hz,
                     cv::Size(s.o.width, s.o.height));
    if (!s.video_out.isOpened()) {
      return std::unexpected(failure(
          1, fmt::format("--video: {}: could not open an MP4 writer (is the folder writable?)", s.opt.video)));
    }
  }
  if (auto r = s.run_views(); !r) return std::unexpected(failure(1, r.error()));
  s.video_out.release();
  return {};
}

// ---- The shutdown and the report ----

std::expected<void, ConsoleFailure> ConsoleProgram::shut_down() {
  State& s = *s_;
  s.stop = true;
  if (s.master_thread.joinable()) s.master_thread.join();   // before reading what the master thread wrote
  if (const std::string e = s.thread_error.error(); !e.empty())
    return std::unexpected(failure(1, fmt::format("internal error in {} (please report)", e)));
  return {};
}

nlohmann::json ConsoleProgram::metrics() const {
  const State& st = *s_;
  const auto s = st.link->status();
  sim::SimResult result = st.result;
  const auto& oc = st.op->counters();
  const auto mc = st.mock->master.counters();
  result.counters = {
      {"master.reports", double(mc.reports)},
      {"master.bad_reports", double(mc.bad_reports)},
      {"master.sequence_gaps", double(mc.sequence_gaps)},
      {"operator.commands_sent", double(oc.commands_sent)},
      {"operator.frames_received", double(oc.frames_received)},
      {"operator.frames_rejected", double(oc.frames_rejected)},
      {"operator.stale_frames", double(oc.stale_frames)},
      {"operator.model_updates", double(oc.model_updates)},
      {"operator.model_refused", double(oc.model_refused)},
      {"operator.model_resyncs", double(oc.model_resyncs)},
      {"link.up.sent", double(s.counters.sent)},
      {"link.down.received", double(s.counters.received)},
      {"link.down.bytes", double(s.counters.bytes_received)},
      {"display.frames", double(result.frames)},
      // Lines of this program's own output that could not be written (a full disk, a closed pipe).
      {"console.unwritten_log_lines", double(unwritten_lines())},
  };
  sim::SimOptions o = st.o;
  if (s.clock) o.delay_s = s.clock->rtt_ns / 1e9;
  auto metrics = sim::metrics_json(o, result);
  auto opt = [](const std::optional<link::ClockEstimate>& c, auto f) {
    return c ? nlohmann::json(f(*c)) : nlohmann::json(nullptr);
  };
  const auto& frame_age_ms = st.frame_age_ms;
  const double run_s = seconds(st.clock.now() - st.start);
  metrics["link"] = {
      {"state", std::string(link::link_state_name(s.state))},
      {"rtt_ms", opt(s.clock, [](const auto& c) { return c.rtt_ns / 1e6; })},
      {"rtt_min_ms", opt(s.clock, [](const auto& c) { return c.rtt_min_ns / 1e6; })},
      {"rtt_jitter_ms", opt(s.clock, [](const auto& c) { return c.rtt_jitter_ns / 1e6; })},
      {"offset_ms", opt(s.clock, [](const auto& c) { return c.offset_ns / 1e6; })},
      {"offset_bound_ms", opt(s.clock, [](const auto& c) { return c.offset_bound_ns / 1e6; })},
      {"frame_age_ms_p50", frame_age_ms.empty() ? nlohmann::json(nullptr) : nlohmann::json(sim::percentile(frame_age_ms, 0.5))},
      {"frame_age_ms_p99", frame_age_ms.empty() ? nlohmann::json(nullptr) : nlohmann::json(sim::percentile(frame_age_ms, 0.99))},
      {"down_mbit_s", run_s > 0 ? s.counters.bytes_received * 8 / run_s / 1e6 : 0.0},
      {"up_mbit_s", run_s > 0 ? s.counters.bytes_sent * 8 / run_s / 1e6 : 0.0},
      {"losses", st.link_losses},   // outages: the link went down this many times
      {"lost_messages", s.counters.gaps},   // messages from the remote that never arrived
      {"views_while_lost", st.views_link_lost},
      {"dropped_video", s.counters.dropped_video},
      {"malformed", s.counters.malformed},
      {"duplicates", s.counters.duplicates},
      {"late", s.counters.late},
      {"gaps", s.counters.gaps},
      {"disconnects", s.counters.disconnects},
  };
  // The model as it crossed the link, as the console holds it at the end.
  const auto held = st.op->model();
  const auto rc = st.op->model_counters();
  metrics["model"] = {
      {"version", held ? held->version : 0},
      {"points", held ? held->points.size() : 0},
      {"keyframes", held ? held->keyframes.size() : 0},
      {"facets", held ? held->mesh_triangles.size() : 0},
      {"updates", rc.updates},
      {"snapshots", rc.snapshots},
      {"refused", rc.refused},
      {"resyncs_asked", oc.model_resyncs},
  };
  if (const auto& shown = st.shown) {
    // The window: what the operator saw, and how late (the late-latched sample to the swap).
    auto pct = [](const std::vector<double>& v, double p) {
      return v.empty() ? nlohmann::json(nullptr) : nlohmann::json(sim::percentile(v, p));
    };
    metrics["display"] = {
        {"window", true},
        {"display_hz", shown->display_hz},
        {"renderer", shown->renderer},
        {"width", shown->width},
        {"height", shown->height},
        {"frames", shown->frames},
        {"fps", shown->seconds > 0 ? shown->frames / shown->seconds : 0.0},
        {"motion_to_photon_ms_p50", pct(shown->motion_to_photon_ms, 0.5)},
        {"motion_to_photon_ms_p99", pct(shown->motion_to_photon_ms, 0.99)},
        {"render_to_photon_ms_p50", pct(shown->render_to_photon_ms, 0.5)},
        {"render_to_photon_ms_p99", pct(shown->render_to_photon_ms, 0.99)},
        {"draw_ms_p50", pct(shown->draw_ms, 0.5)},
        {"screenshots", shown->screenshots},
        {"recordings", shown->recordings},
        {"trials", shown->trials},
    };
  }
  return metrics;
}

std::expected<void, ConsoleFailure> ConsoleProgram::report() {
  const State& st = *s_;
  nlohmann::json metrics = this->metrics();
  if (const auto& shown = st.shown) {
    say(stdout, "pd-console: window {}x{}: {} frames, {:.1f} fps; motion-to-photon p50 {:.1f} ms, p99 {:.1f} ms "
        "(render-to-photon p50 {:.1f} ms)\n",
        shown->width, shown->height, shown->frames, metrics["display"]["fps"].get<double>(),
        sim::percentile(shown->motion_to_photon_ms, 0.5), sim::percentile(shown->motion_to_photon_ms, 0.99),
        shown->render_to_photon_ms.empty() ? 0.0 : sim::percentile(shown->render_to_photon_ms, 0.5));
  }
  const std::string path = (fs::path(st.o.out_dir) / "metrics.json").string();
  if (auto w = sim::write_metrics(path, metrics); !w)
    return std::unexpected(failure(1, fmt::format("{} (check that the folder is writable)", w.error())));
  const auto& m = metrics["modes"];
  auto fig = [](const nlohmann::json& v) {
    return v.is_number() && std::isfinite(v.get<double>()) ? fmt::format("{:.2f}", v.get<double>()) : "n/a";
  };
  const auto held = st.op->model();
  say(stdout, "pd-console: {} views ({} moving); PSNR moving: delayed {} dB, plane {}, structure {}, model {}, shown {}; "
      "model v{} ({} points, {} keyframes, {} facets); rtt {} ms, offset {} ms (+-{}), frame age p50 {} ms; "
      "down {:.1f} Mbit/s\n",
      st.result.frames, st.result.moving_frames, fig(m["delayed"]["psnr_db_moving"]), fig(m["plane"]["psnr_db_moving"]),
      fig(m["structure"]["psnr_db_moving"]), fig(m["model"]["psnr_db_moving"]), fig(m["shown"]["psnr_db_moving"]),
      held ? held->version : 0, held ? held->points.size() : 0, held ? held->keyframes.size() : 0,
      held ? held->mesh_triangles.size() : 0,
      fig(metrics["link"]["rtt_ms"]), fig(metrics["link"]["offset_ms"]), fig(metrics["link"]["offset_bound_ms"]),
      fig(metrics["link"]["frame_age_ms_p50"]), metrics["link"]["down_mbit_s"].get<double>());
  say(stdout, "wrote {}\n", path);
  // Never fatal, but said: what of this run's own output is missing (also in metrics.json).
  if (const uint64_t n = unwritten_lines(); n > 0)
    say(stderr, "pd-console: {} lines of its own output could not be written (a full disk? a closed pipe?)\n", n);
  return {};
}

}  // namespace pd::console
