#include "console/remote/remote_program.h"

#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "console/common/program.h"
#include "console/sim/kinematic_noise.h"
#include "console/sim/mock_remote_rig.h"
#include "core/link/zmq_link.h"
#include "core/render/egl_context.h"
#include "core/site/remote_site.h"

namespace pd::console {

std::vector<cli::Flag> remote_flags(RemoteOptions& o) {
  std::vector<cli::Flag> flags = link_flags(o.link, link::LinkRole::Remote);
  flags.insert(flags.end(), {
      sim::rig_config_flag("rig configuration, JSON (as pd-sim --print-config writes it)", o.rig),
      cli::size_flag("size", "camera image size WxH (default 640x480)", o.width, o.height, 64, 4096),
      cli::seed_flag("seed", "seed for the camera's noise (default 1)", o.seed),
      cli::number_flag("duration", "seconds to run (default 0: until SIGINT or SIGTERM)", o.duration_s, 0, 1e7),
      cli::number_flag("clock-offset", "seconds this site's clock reads ahead (to test the clock sync)", o.clock_offset_s,
                       -1e6, 1e6),
      cli::number_flag("status-every", "seconds between status lines on stderr (0: none; default 2)", o.status_every_s, 0,
                       3600),
      cli::text_flag("map", "the map file: loaded at start when it exists, saved as the map grows and at exit",
                     o.map.map_path),
      cli::text_flag("keyframes", "with --map: the keyframe store, a folder (default: the map's file name + .keyframes); "
                     "each keyframe's image is written there once, as soon as the mapper takes it", o.map.keyframe_dir),
      cli::number_flag("keyframe-memory", "MB of keyframe images the store keeps decoded in memory (default 64)",
                       o.keyframe_memory_mb, 1, 1 << 20),
      cli::number_flag("save-every", "seconds between saves of a map that changed with no new keyframe (default 5; a "
                       "new keyframe is saved at once)", o.map.save_every_s, 0.1, 3600),
      cli::text_flag("can", "the real WAM on this SocketCAN interface (with --camera; default: the mock rig)",
                     o.real.can_interface),
      {"arm", true, "the real arm: wam4 (default) or wam7", [&o](const std::string& v) -> std::expected<void, std::string> {
         if (v != "wam4" && v != "wam7") return std::unexpected(fmt::format("'{}' is not wam4 or wam7", v));
         o.real.arm = v;
         return {};
       }},
      cli::number_flag("control-hz", "the real arm's control rate (default 500; lower, down to 60, on a machine that "
                       "cannot keep it)", o.real.control_hz, remote::kMinControlHz, 1000),
      cli::text_flag("camera", "the real elbow camera: a V4L2 device, /dev/videoN or /dev/v4l/by-id/... (with --can)",
                     o.real.camera_device),
      cli::text_flag("trace", "every control cycle to FILE: time, link, hold, the camera's true position (CSV)",
                     o.trace_path),
      cli::switch_flag("help", "this text", o.help),
  });
  return flags;
}

std::string remote_usage() {
  RemoteOptions o;
  return cli::usage("pd-remote",
                    "The remote site: the arm, the camera and the reconstruction (the mock rig, or the\n"
                    "WAM and the elbow camera with --can and --camera), serving one operator console over an\n"
                    "encrypted, authenticated ZeroMQ link. Only consoles whose public keys are listed with\n"
                    "--allow get through.",
                    remote_flags(o));
}

std::expected<void, std::string> RemoteOptions::Check() const {
  if (real.can_interface.empty() != real.camera_device.empty())
    return std::unexpected(fmt::format("{}: the real rig needs both --can and --camera",
                                       real.can_interface.empty() ? "--can" : "--camera"));
  if (!map.keyframe_dir.empty() && map.map_path.empty())
    return std::unexpected("--keyframes: needs --map (the map file names the store's keyframes)");
  if (!map.map_path.empty()) {
    if (auto r = site::check_map_path(map.map_path); !r) return std::unexpected("--map: " + r.error());
    if (auto r = map.Check(); !r) return std::unexpected("--keyframes: " + r.error());
    if (!rig.recon_enabled)
      return std::unexpected(
          "--map: the rig configuration turns the reconstruction off (recon.enabled is false): no map to keep");
  }
  return {};
}

std::expected<RemoteOptions, RemoteFailure> parse_remote_options(int argc, char** argv) {
  RemoteOptions o;
  {
    auto flags = remote_flags(o);
    if (auto r = cli::parse(argc, argv, flags); !r) return std::unexpected(RemoteFailure{2, r.error()});
  }
  if (o.help) return o;
  o.real.width = o.width;
  o.real.height = o.height;
  o.map.keyframe_memory_bytes = static_cast<size_t>(o.keyframe_memory_mb * (1 << 20));
  if (auto r = o.Check(); !r) return std::unexpected(RemoteFailure{2, r.error()});
  return o;
}

struct RemoteProgram::State {
  explicit State(const RemoteOptions& o, std::atomic<bool>& s)
      : options(o), stop(s), clock(from_seconds(o.clock_offset_s)), noisy(o.rig.kinematic_noise, o.seed) {}
  RemoteOptions options;
  std::atomic<bool>& stop;
  OffsetClock clock;
  std::unique_ptr<LineLog> trace;
  // The mock camera renders on the set-up's thread (its GL context is current there); the
  // arm runs on its own. The real rig needs no GL.
  std::unique_ptr<render::EglContext> gl;
  std::mutex pose_mutex;
  geo::Pose true_pose = geo::Pose::Identity();
  std::unique_ptr<sim::MockRemoteRig> mock;
  std::unique_ptr<remote::WamRig> wam_rig;
  drivers::WamDriver* wam = nullptr;
  drivers::CameraDriver* camera_driver = nullptr;
  const geo::ArmKinematics* kinematics = nullptr;
  geo::CameraIntrinsics camera;
  std::unique_ptr<link::ZmqLink> link;
  size_t allowed_operators = 0;
  std::unique_ptr<site::RemoteSite> remote;
  std::unique_ptr<site::RemoteModel> model;
  std::unique_ptr<site::MapKeeper> keeper;
  sim::NoisyKinematics noisy;

  // Threads: an exception out of one would abort at once; caught, it stops the run in order
  // (the arm held and stopped) and is reported at the end.
  std::mutex thread_error_mutex;
  std::string thread_error;
  std::atomic<uint64_t> late_cycles{0}, commands{0}, holds{0};
  std::atomic<uint64_t> saves{0}, save_failures{0};
  std::mutex save_mutex;
  std::condition_variable save_cv;
  std::atomic<bool> threads_stop{false};
  std::thread control, saver;
  bool started = false, shut = false;

  geo::Pose camera_now() const { return mock ? mock->true_camera_pose() : kinematics->camera_pose(wam->state().q); }
  void guarded(const char* what, const std::function<void()>& body);
  bool said(const std::expected<site::KeeperSave, std::string>& r);
  std::string unwritten() const;
  void control_loop();
  void join_threads();
};

void RemoteProgram::State::guarded(const char* what, const std::function<void()>& body) {
  try {
    body();
  } catch (const std::exception& e) {
    std::lock_guard lock(thread_error_mutex);
    if (thread_error.empty()) thread_error = fmt::format("{}: {}", what, e.what());
    stop = true;
  } catch (...) {
    std::lock_guard lock(thread_error_mutex);
    if (thread_error.empty()) thread_error = fmt::format("{}: an exception that is not a std::exception", what);
    stop = true;
  }
}

bool RemoteProgram::State::said(const std::expected<site::KeeperSave, std::string>& r) {
  if (!r) {
    ++save_failures;
    say(stderr, "pd-remote: saving the map: {} (the last save stays as it was; retried)\n", r.error());
    return false;
  }
  if (!r->written) return true;
  ++saves;
  // Said only once on disk: what this line counts survives a crash from now on.
  const std::string& map_path = options.map.map_path;
  if (!r->stored.empty())
    say(stderr, "pd-remote: keyframes stored: {} (in {}); map saved to {}: {} keyframes, {} points\n",
        fmt::join(r->stored, " "), options.map.keyframes(), map_path, r->keyframes, r->points);
  else
    say(stderr, "pd-remote: map saved to {}: {} keyframes, {} points\n", map_path, r->keyframes, r->points);
  return true;
}

// What could not be written, for the status and done lines ("" when all was).
std::string RemoteProgram::State::unwritten() const {
  std::string out;
  if (trace && trace->lost() > 0)
    out += fmt::format("; trace: {} of {} lines not written ({}: {})", trace->lost(), trace->lines(), trace->path(),
                       trace->error());
  if (const uint64_t n = unwritten_lines(); n > 0) out += fmt::format("; {} log lines not written", n);
  return out;
}

// The arm's control cycle at 500 Hz (the real rig: --control-hz).
void RemoteProgram::State::control_loop() {
  const Duration period = options.real_rig() ? from_seconds(1.0 / options.real.control_hz) : std::chrono::milliseconds(2);
  TimePoint next = clock.now();
  if (trace) trace->line("time_ns,link_up,holding_for_peer,commands,x,y,z");
  while (!stop && !threads_stop) {
    next += period;
    clock.sleep_until(next);
    if (clock.now() > next + period) {
      ++late_cycles;
      next = clock.now();   // never try to catch up with a burst of cycles
    }
    remote->control_tick(seconds(period));
    commands = remote->counters().commands;
    holds = remote->counters().peer_holds;
    const geo::Pose p = camera_now();
    {
      std::lock_guard lock(pose_mutex);
      true_pose = p;
    }
    if (trace)
      trace->line(fmt::format("{},{},{},{},{:.6f},{:.6f},{:.6f}", link::to_ns(clock.now()), link->peer_present() ? 1 : 0,
                              remote->counters().peer_holds, remote->counters().commands, p.translation().x(),
                              p.translation().y(), p.translation().z()));
  }
}

void RemoteProgram::State::join_threads() {
  threads_stop = true;
  if (control.joinable()) control.join();
  if (saver.joinable()) {
    {
      std::lock_guard lock(save_mutex);   // the saver is waiting, or finishing a save
    }
    save_cv.notify_all();
    saver.join();
  }
}

RemoteProgram::RemoteProgram(std::unique_ptr<State> s) : s_(std::move(s)) {}

RemoteProgram::~RemoteProgram() {
  if (!s_) return;
  s_->join_threads();
  if (s_->started && !s_->shut) s_->remote->stop();
}

std::string RemoteProgram::endpoint() const { return s_->link->endpoint(); }

std::expected<std::unique_ptr<RemoteProgram>, RemoteFailure> RemoteProgram::set_up(const RemoteOptions& options,
                                                                                    std::atomic<bool>& stop) {
  auto s = std::make_unique<State>(options, stop);
  const RemoteOptions& o = s->options;
  auto net = network_config(o.link, link::LinkRole::Remote, "pd-remote", o.seed);
  if (!net) return std::unexpected(RemoteFailure{2, net.error()});
  // The trace is written from the control cycle; a write that fails (a full disk) loses its
  // lines, counted in the status and done lines, and never stops the arm.
  if (!o.trace_path.empty()) {
    auto t = LineLog::open(o.trace_path);
    if (!t) return std::unexpected(RemoteFailure{2, "--trace: " + t.error()});
    s->trace = std::move(*t);
  }
  s->true_pose = o.rig.home();
  State* st = s.get();
  if (o.real_rig()) {
    auto r = remote::open_wam_rig(o.real, s->clock);
    if (!r)
      return std::unexpected(RemoteFailure{
          1, fmt::format("the real rig: {} (is the interface up, `ip link set {} up type can bitrate 1000000`? is the "
                         "camera there, `pd-diag camera list`?)",
                         r.error(), o.real.can_interface)});
    s->wam_rig = std::move(*r);
    s->wam = s->wam_rig->wam.get();
    s->camera_driver = s->wam_rig->camera_driver.get();
    s->kinematics = s->wam_rig->kinematics.get();
    s->camera = s->wam_rig->camera;
  } else {
    auto context = render::EglContext::create_headless();
    if (!context) return std::unexpected(RemoteFailure{1, "the mock camera's renderer: " + context.error()});
    s->gl = std::move(*context);
    auto m = sim::MockRemoteRig::create(o.rig, s->clock, o.width, o.height, o.seed, [st] {
      std::lock_guard lock(st->pose_mutex);
      return st->true_pose;
    });
    if (!m) return std::unexpected(RemoteFailure{1, "the mock rig: " + m.error()});
    s->mock = std::move(*m);
    s->wam = s->mock->wam.get();
    s->camera_driver = s->mock->camera_driver.get();
    s->kinematics = &s->mock->kinematics;
    s->camera = s->mock->camera;
  }
  auto link = link::ZmqLink::open(link::LinkRole::Remote, *net, s->clock);
  if (!link) {
    const bool bind = link.error().starts_with("bind");
    return std::unexpected(RemoteFailure{
        1, link.error() + (bind ? " (is another pd-remote running? choose another port with --listen)" : "")});
  }
  s->link = std::move(*link);
  s->allowed_operators = net->allowed_operators.size();
  site::RemoteConfig rc;
  rc.camera = s->camera;
  rc.jpeg_quality = o.rig.link_jpeg_quality;
  s->remote = std::make_unique<site::RemoteSite>(s->clock, *s->wam, *s->camera_driver, *s->kinematics, *s->link, rc);

  // The reconstruction on every frame, with the arm's idea of the camera pose (on the mock
  // rig with the arm's kinematic errors, as pd-sim has them); its model goes to the console.
  if (o.rig.recon_enabled) {
    s->model = std::make_unique<site::RemoteModel>(sim::remote_model_config(o.rig, s->camera));
    if (!o.map.map_path.empty()) {
      auto k = site::MapKeeper::open(o.map, *s->model);
      if (!k) return std::unexpected(RemoteFailure{1, "--keyframes: " + k.error()});
      s->keeper = std::move(*k);
      // A map that does not read is kept as it is, and nothing starts on top of it: saving
      // over it would lose what it holds.
      auto loaded = s->keeper->load();
      if (!loaded) return std::unexpected(RemoteFailure{1, "--map: " + loaded.error() + " (move it aside to start a new map)"});
      if (*loaded) {
        const auto snap = s->model->reconstruction().snapshot();
        say(stderr, "pd-remote: loaded {}: {} keyframes, {} points (keyframe images in {})\n", o.map.map_path,
            snap->keyframes.size(), snap->points.size(), o.map.keyframes());
      }
    }
    s->remote->set_frame_observer([st](const drivers::Frame& f, const geo::Pose& T_kinematic) {
      const cv::Mat rgb(f.image.height, f.image.width, f.image.channels == 3 ? CV_8UC3 : CV_8UC1,
                        const_cast<uint8_t*>(f.image.pixels.data()));
      st->model->process(rgb, f.capture_time, st->mock ? st->noisy.report(T_kinematic) : T_kinematic);
      st->remote->publish_model(*st->model->content());
    });
  }
  return std::unique_ptr<RemoteProgram>(new RemoteProgram(std::move(s)));
}

std::expected<void, RemoteFailure> RemoteProgram::start() {
  State& s = *s_;
  if (auto r = s.remote->start(); !r) return std::unexpected(RemoteFailure{1, "the arm did not start: " + r.error()});
  s.started = true;
  {
    std::lock_guard lock(s.pose_mutex);
    s.true_pose = s.camera_now();
  }
  say(stderr, "pd-remote: listening on {} for {} operator key(s); the arm is held until a console commands\n",
      s.link->endpoint(), s.allowed_operators);
  s.control = std::thread([&s] { s.guarded("the control cycle", [&s] { s.control_loop(); }); });
  // The map kept on its own thread: a new keyframe's image goes to the store, and the map
  // file naming it is rewritten, as soon as the mapper has taken it; the camera never waits.
  if (s.keeper)
    s.saver = std::thread([&s] {
      s.guarded("saving the map", [&s] {
        std::unique_lock lock(s.save_mutex);
        while (!s.save_cv.wait_for(lock, std::chrono::milliseconds(100), [&s] { return s.stop || s.threads_stop; }))
          if (auto r = s.keeper->tick(std::chrono::steady_clock::now())) s.said(*r);
      });
    });
  return {};
}

void RemoteProgram::run() {
  State& s = *s_;
  const TimePoint start = s.clock.now();
  TimePoint next_status = start + from_seconds(s.options.status_every_s);
  link::LinkState last_state = link::LinkState::Connecting;
  std::string last_refusal;
  const double duration = s.options.duration_s;
  while (!s.stop && (duration <= 0 || s.clock.now() - start < from_seconds(duration))) {
    s.remote->camera_tick();
    const auto st = s.link->status();
    if (st.state != last_state) {
      say(stderr, "pd-remote: link {}{}{}\n", link::link_state_name(st.state), st.error.empty() ? "" : ": ", st.error);
      last_state = st.state;
    }
    if (st.last_refusal != last_refusal) {   // at once: the person at the remote needs the key to list
      say(stderr, "pd-remote: {}\n", st.last_refusal);
      last_refusal = st.last_refusal;
    }
    if (s.options.status_every_s > 0 && s.clock.now() >= next_status) {
      next_status += from_seconds(s.options.status_every_s);
      std::string model_status;
      if (s.model) {
        const auto c = s.model->content();
        model_status = fmt::format("; model v{}: {} points, {} keyframes, {} facets, {} updates sent, {} map saves",
                                   s.remote->model_publisher().version(), c->points.size(), c->keyframes.size(),
                                   c->facets.size(), s.remote->counters().model_updates, s.saves.load());
        if (s.keeper)
          model_status += fmt::format(", {:.0f} MiB of keyframe images in memory",
                                      static_cast<double>(s.keeper->image_memory_bytes()) / (1 << 20));
      }
      say(stderr, "pd-remote: {} commands, {} frames sent, {} holds, link {} (sent {}, dropped video {}, refused keys {}){}{}\n",
          s.commands.load(), s.remote->counters().frames_sent, s.holds.load(), link::link_state_name(st.state),
          st.counters.sent, st.counters.dropped_video, st.counters.auth_denied, model_status, s.unwritten());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  s.stop = true;
}

std::expected<RemoteReport, RemoteFailure> RemoteProgram::shut_down() {
  State& s = *s_;
  s.stop = true;
  s.join_threads();
  if (s.started) s.remote->stop();
  s.shut = true;
  bool last_save_ok = true;
  if (s.keeper) {
    s.model->reconstruction().wait_idle();   // the last keyframes mapped, then saved
    last_save_ok = s.said(s.keeper->finish());
  }
  const bool trace_ok = !s.trace || s.trace->close();
  const auto st = s.link->status();
  const auto& c = s.remote->counters();
  say(stderr,
      "pd-remote: done: {} commands ({} stale, {} rejected), {} frames sent, {} holds for a lost console, {} late "
      "control cycles, {} poses out of the arm's reach, {} arm errors, {} CAN frames the kernel dropped{}{}; link: {} "
      "sent, {} received, {} malformed, {} duplicates, {} refused keys{}{}{}\n",
      c.commands, c.stale_commands, c.rejected_commands, c.frames_sent, c.peer_holds, s.late_cycles.load(), c.ik_failures,
      c.arm_errors, s.wam->counters().bus_rx_overflows, s.remote->last_error().empty() ? "" : " (last error: ",
      s.remote->last_error().empty() ? "" : s.remote->last_error() + ")", st.counters.sent, st.counters.received,
      st.counters.malformed, st.counters.duplicates, st.counters.auth_denied, st.last_refusal.empty() ? "" : " (last: ",
      st.last_refusal.empty() ? "" : st.last_refusal + ")", s.unwritten());
  RemoteReport report;
  report.commands = c.commands;
  report.frames_sent = c.frames_sent;
  report.peer_holds = c.peer_holds;
  report.late_cycles = s.late_cycles;
  report.map_saves = s.saves;
  report.map_save_failures = s.save_failures;
  report.keyframes_stored = s.keeper ? s.keeper->counters().keyframes_stored : 0;
  report.arm_faulted = s.wam->state().lifecycle == drivers::ArmLifecycle::Fault;
  {
    std::lock_guard lock(s.thread_error_mutex);
    report.thread_error = s.thread_error;
  }
  // Every reason the exit status is 1 is said; the first one is the failure's message.
  std::vector<std::string> reasons;
  if (!report.thread_error.empty())
    reasons.push_back(fmt::format("internal error in {} (please report); the arm was stopped", report.thread_error));
  if (!last_save_ok)
    reasons.push_back(fmt::format("the map's last changes are not on disk ({} failed saves; see above)",
                                  s.save_failures.load()));
  if (!trace_ok)   // the run itself went on: a trace is never worth stopping the arm for
    reasons.push_back(fmt::format("--trace: {} is incomplete: {} of {} lines not written ({})", s.trace->path(),
                                  s.trace->lost(), s.trace->lines(), s.trace->error()));
  if (report.arm_faulted) reasons.push_back("the arm faulted: " + s.wam->state().fault);
  if (reasons.empty()) return report;
  for (size_t i = 1; i < reasons.size(); ++i) say(stderr, "pd-remote: {}\n", reasons[i - 1]);
  return std::unexpected(RemoteFailure{1, reasons.back()});
}

}  // namespace pd::console
