// pd-remote: the remote site (the robot computer) as its own program, serving one operator
// console over the network link: the arm on CAN, the camera on it, frames to the console.
// The rig is the mock one (the camera carrier on simulated pucks, the mock camera, on the
// real clock), or with --can and --camera the real one: the WAM on SocketCAN and the elbow
// camera on V4L2. The reconstruction runs on the camera's frames and its model goes
// to the console; with --map the map (the points and the keyframes) is saved as it grows and
// loaded back when pd-remote starts again, the keyframes' images in a keyframe store beside it
// (FILE.keyframes/, or --keyframes DIR): each written once, as soon as the mapper takes it.
//   pd-remote --key remote.key --allow console.pub [--listen tcp://*:5570] [--map FILE [--keyframes DIR]] [--duration S]
//             [--can can0 --arm wam4|wam7 --camera /dev/video0]
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "console/common/cli.h"
#include "console/common/heap_tuning.h"
#include "console/common/link_flags.h"
#include "console/common/program.h"
#include "console/sim/kinematic_noise.h"
#include "console/sim/mock_remote_rig.h"
#include "console/remote/wam_rig.h"
#include "console/sim/rig_config.h"
#include "core/render/egl_context.h"
#include "core/site/map_keeper.h"
#include "core/site/remote_site.h"

namespace {
std::atomic<bool> g_stop{false};

// A joinable thread left at exit aborts the process: every way out of run(), an exception
// too, stops and joins the control and saver threads first.
struct JoinOnExit {
  std::thread& thread;
  std::function<void()> wake;   // what the thread may be waiting on
  ~JoinOnExit() {
    g_stop = true;
    if (wake) wake();
    if (thread.joinable()) thread.join();
  }
};

int run(int argc, char** argv) {
  using namespace pd;
  // This process drives the arm: its own output must never end it (see console::say).
  console::ignore_sigpipe();
  console::reuse_large_buffers();
  console::LinkFlags lf;
  sim::RigConfig rig;
  double duration = 0, clock_offset = 0, status_every = 2.0;
  int width = 640, height = 480;
  uint64_t seed = 1;
  std::string trace_path;
  site::MapKeeperConfig keep;
  double keyframe_memory_mb = 64;
  remote::WamRigOptions real;
  bool help = false;
  std::vector<cli::Flag> flags = console::link_flags(lf, link::LinkRole::Remote);
  flags.insert(flags.end(), {
      sim::rig_config_flag("rig configuration, JSON (as pd-sim --print-config writes it)", rig),
      cli::size_flag("size", "camera image size WxH (default 640x480)", width, height, 64, 4096),
      cli::seed_flag("seed", "seed for the camera's noise (default 1)", seed),
      cli::number_flag("duration", "seconds to run (default 0: until SIGINT or SIGTERM)", duration, 0, 1e7),
      cli::number_flag("clock-offset", "seconds this site's clock reads ahead (to test the clock sync)", clock_offset, -1e6, 1e6),
      cli::number_flag("status-every", "seconds between status lines on stderr (0: none; default 2)", status_every, 0, 3600),
      cli::text_flag("map", "the map file: loaded at start when it exists, saved as the map grows and at exit", keep.map_path),
      cli::text_flag("keyframes", "with --map: the keyframe store, a folder (default: the map's file name + .keyframes); "
                     "each keyframe's image is written there once, as soon as the mapper takes it", keep.keyframe_dir),
      cli::number_flag("keyframe-memory", "MB of keyframe images the store keeps decoded in memory (default 64)",
                       keyframe_memory_mb, 1, 1 << 20),
      cli::number_flag("save-every", "seconds between saves of a map that changed with no new keyframe (default 5; a "
                       "new keyframe is saved at once)", keep.save_every_s, 0.1, 3600),
      cli::text_flag("can", "the real WAM on this SocketCAN interface (with --camera; default: the mock rig)",
                     real.can_interface),
      {"arm", true, "the real arm: wam4 (default) or wam7", [&](const std::string& v) -> std::expected<void, std::string> {
         if (v != "wam4" && v != "wam7") return std::unexpected(fmt::format("'{}' is not wam4 or wam7", v));
         real.arm = v;
         return {};
       }},
      cli::number_flag("control-hz", "the real arm's control rate (default 500; lower, down to 60, on a machine that "
                       "cannot keep it)", real.control_hz, remote::kMinControlHz, 1000),
      cli::text_flag("camera", "the real elbow camera: a V4L2 device, /dev/videoN or /dev/v4l/by-id/... (with --can)",
                     real.camera_device),
      cli::text_flag("trace", "every control cycle to FILE: time, link, hold, the camera's true position (CSV)", trace_path),
      cli::switch_flag("help", "this text", help),
  });
  if (auto r = cli::parse(argc, argv, flags); !r) {
    console::say(stderr, "pd-remote: {}\n", r.error());
    return 2;
  }
  if (help) {
    console::say(stdout, "{}",
                 cli::usage("pd-remote",
                            "The remote site: the arm, the camera and the reconstruction (the mock rig, or the\n"
                            "WAM and the elbow camera with --can and --camera), serving one operator console over an\n"
                            "encrypted, authenticated ZeroMQ link. Only consoles whose public keys are listed with\n"
                            "--allow get through.",
                            flags));
    return 0;
  }
  if (real.can_interface.empty() != real.camera_device.empty()) {
    console::say(stderr, "pd-remote: {}: the real rig needs both --can and --camera\n",
                 real.can_interface.empty() ? "--can" : "--camera");
    return 2;
  }
  const bool real_rig = !real.can_interface.empty();
  real.width = width;
  real.height = height;
  auto net = console::network_config(lf, link::LinkRole::Remote, "pd-remote", seed);
  if (!net) {
    console::say(stderr, "pd-remote: {}\n", net.error());
    return 2;
  }
  const std::string& map_path = keep.map_path;
  keep.keyframe_memory_bytes = static_cast<size_t>(keyframe_memory_mb * (1 << 20));
  if (!keep.keyframe_dir.empty() && map_path.empty()) {
    console::say(stderr, "pd-remote: --keyframes: needs --map (the map file names the store's keyframes)\n");
    return 2;
  }
  if (!map_path.empty()) {
    if (auto r = site::check_map_path(map_path); !r) {
      console::say(stderr, "pd-remote: --map: {}\n", r.error());
      return 2;
    }
    if (auto r = keep.Check(); !r) {
      console::say(stderr, "pd-remote: --keyframes: {}\n", r.error());
      return 2;
    }
  }
  // The trace is written from the control cycle; a write that fails (a full disk) loses its
  // lines, counted in the status and done lines, and never stops the arm.
  std::unique_ptr<console::LineLog> trace;
  if (!trace_path.empty()) {
    auto t = console::LineLog::open(trace_path);
    if (!t) {
      console::say(stderr, "pd-remote: --trace: {}\n", t.error());
      return 2;
    }
    trace = std::move(*t);
  }

  OffsetClock clock(from_seconds(clock_offset));
  // The mock camera renders on this thread (its GL context is current here); the arm runs on
  // its own. The real rig needs no GL.
  std::unique_ptr<render::EglContext> gl;
  std::mutex pose_mutex;
  geo::Pose true_pose = rig.home();
  std::unique_ptr<sim::MockRemoteRig> mock;
  std::unique_ptr<remote::WamRig> wam_rig;
  drivers::WamDriver* wam = nullptr;
  drivers::CameraDriver* camera_driver = nullptr;
  const geo::ArmKinematics* kinematics = nullptr;
  geo::CameraIntrinsics camera;
  if (real_rig) {
    auto r = remote::open_wam_rig(real, clock);
    if (!r) {
      console::say(stderr, "pd-remote: the real rig: {} (is the interface up, `ip link set {} up type can bitrate "
                   "1000000`? is the camera there, `pd-diag camera list`?)\n",
                   r.error(), real.can_interface);
      return 1;
    }
    wam_rig = std::move(*r);
    wam = wam_rig->wam.get();
    camera_driver = wam_rig->camera_driver.get();
    kinematics = wam_rig->kinematics.get();
    camera = wam_rig->camera;
  } else {
    auto context = render::EglContext::create_headless();
    if (!context) {
      console::say(stderr, "pd-remote: the mock camera's renderer: {}\n", context.error());
      return 1;
    }
    gl = std::move(*context);
    auto m = sim::MockRemoteRig::create(rig, clock, width, height, seed, [&] {
      std::lock_guard lock(pose_mutex);
      return true_pose;
    });
    if (!m) {
      console::say(stderr, "pd-remote: the mock rig: {}\n", m.error());
      return 1;
    }
    mock = std::move(*m);
    wam = mock->wam.get();
    camera_driver = mock->camera_driver.get();
    kinematics = &mock->kinematics;
    camera = mock->camera;
  }
  // Where the camera is: the mock's truth, or on the real rig what the joints say.
  auto camera_now = [&] { return mock ? mock->true_camera_pose() : kinematics->camera_pose(wam->state().q); };
  auto link = link::ZmqLink::open(link::LinkRole::Remote, *net, clock);
  if (!link) {
    const bool bind = link.error().starts_with("bind");
    console::say(stderr, "pd-remote: {}{}\n", link.error(),
                 bind ? " (is another pd-remote running? choose another port with --listen)" : "");
    return 1;
  }
  site::RemoteConfig rc;
  rc.camera = camera;
  rc.jpeg_quality = rig.link_jpeg_quality;
  site::RemoteSite remote(clock, *wam, *camera_driver, *kinematics, **link, rc);

  // The reconstruction on every frame, with the arm's idea of the camera pose (on the mock
  // rig with the arm's kinematic errors, as pd-sim has them); its model goes to the console.
  std::unique_ptr<site::RemoteModel> model;
  std::unique_ptr<site::MapKeeper> keeper;
  sim::NoisyKinematics noisy(rig.kinematic_noise, seed);
  if (rig.recon_enabled) {
    model = std::make_unique<site::RemoteModel>(sim::remote_model_config(rig, camera));
    if (!map_path.empty()) {
      auto k = site::MapKeeper::open(keep, *model);
      if (!k) {
        console::say(stderr, "pd-remote: --keyframes: {}\n", k.error());
        return 1;
      }
      keeper = std::move(*k);
      // A map that does not read is kept as it is, and nothing starts on top of it: saving
      // over it would lose what it holds.
      auto loaded = keeper->load();
      if (!loaded) {
        console::say(stderr, "pd-remote: --map: {} (move it aside to start a new map)\n", loaded.error());
        return 1;
      }
      if (*loaded) {
        const auto snap = model->reconstruction().snapshot();
        console::say(stderr, "pd-remote: loaded {}: {} keyframes, {} points (keyframe images in {})\n", map_path,
                     snap->keyframes.size(), snap->points.size(), keep.keyframes());
      }
    }
    remote.set_frame_observer([&](const drivers::Frame& f, const geo::Pose& T_kinematic) {
      const cv::Mat rgb(f.image.height, f.image.width, f.image.channels == 3 ? CV_8UC3 : CV_8UC1,
                        const_cast<uint8_t*>(f.image.pixels.data()));
      model->process(rgb, f.capture_time, mock ? noisy.report(T_kinematic) : T_kinematic);
      remote.publish_model(*model->content());
    });
  } else if (!map_path.empty()) {
    console::say(stderr, "pd-remote: --map: the rig configuration turns the reconstruction off (recon.enabled is false): no map to keep\n");
    return 2;
  }
  if (auto r = remote.start(); !r) {
    console::say(stderr, "pd-remote: the arm did not start: {}\n", r.error());
    return 1;
  }
  {
    std::lock_guard lock(pose_mutex);
    true_pose = camera_now();
  }
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  console::say(stderr, "pd-remote: listening on {} for {} operator key(s); the arm is held until a console commands\n",
               (*link)->endpoint(), net->allowed_operators.size());

  // An exception out of a thread would abort at once; caught, it stops the run in order (the
  // arm held and stopped) and is reported at the end.
  std::mutex thread_error_mutex;
  std::string thread_error;
  auto guarded = [&](const char* what, const std::function<void()>& body) {
    try {
      body();
    } catch (const std::exception& e) {
      std::lock_guard lock(thread_error_mutex);
      if (thread_error.empty()) thread_error = fmt::format("{}: {}", what, e.what());
      g_stop = true;
    } catch (...) {
      std::lock_guard lock(thread_error_mutex);
      if (thread_error.empty()) thread_error = fmt::format("{}: an exception that is not a std::exception", what);
      g_stop = true;
    }
  };
  // What could not be written, for the status and done lines ("" when all was).
  auto unwritten = [&] {
    std::string out;
    if (trace && trace->lost() > 0)
      out += fmt::format("; trace: {} of {} lines not written ({}: {})", trace->lost(), trace->lines(), trace->path(),
                         trace->error());
    if (const uint64_t n = console::unwritten_lines(); n > 0) out += fmt::format("; {} log lines not written", n);
    return out;
  };

  // The arm's control cycle at 500 Hz.
  std::atomic<uint64_t> late_cycles{0}, commands{0}, holds{0};   // the control thread's, for the status lines
  std::thread control([&] { guarded("the control cycle", [&] {
    const Duration period = real_rig ? from_seconds(1.0 / real.control_hz) : std::chrono::milliseconds(2);
    TimePoint next = clock.now();
    if (trace) trace->line("time_ns,link_up,holding_for_peer,commands,x,y,z");
    while (!g_stop) {
      next += period;
      clock.sleep_until(next);
      if (clock.now() > next + period) {
        ++late_cycles;
        next = clock.now();   // never try to catch up with a burst of cycles
      }
      remote.control_tick(seconds(period));
      commands = remote.counters().commands;
      holds = remote.counters().peer_holds;
      const geo::Pose p = camera_now();
      {
        std::lock_guard lock(pose_mutex);
        true_pose = p;
      }
      if (trace)
        trace->line(fmt::format("{},{},{},{},{:.6f},{:.6f},{:.6f}", link::to_ns(clock.now()), (*link)->peer_present() ? 1 : 0,
                                remote.counters().peer_holds, remote.counters().commands, p.translation().x(),
                                p.translation().y(), p.translation().z()));
    }
  }); });
  JoinOnExit join_control{control, nullptr};

  // The map kept on its own thread: a new keyframe's image goes to the store, and the map file
  // naming it is rewritten, as soon as the mapper has taken it; the camera never waits for it.
  std::mutex save_mutex;
  std::condition_variable save_cv;
  std::atomic<uint64_t> saves{0}, save_failures{0};
  auto said = [&](const std::expected<site::KeeperSave, std::string>& r) {
    if (!r) {
      ++save_failures;
      console::say(stderr, "pd-remote: saving the map: {} (the last save stays as it was; retried)\n", r.error());
      return false;
    }
    if (!r->written) return true;
    ++saves;
    // Said only once on disk: what this line counts survives a crash from now on.
    if (!r->stored.empty())
      console::say(stderr, "pd-remote: keyframes stored: {} (in {}); map saved to {}: {} keyframes, {} points\n",
                   fmt::join(r->stored, " "), keep.keyframes(), map_path, r->keyframes, r->points);
    else
      console::say(stderr, "pd-remote: map saved to {}: {} keyframes, {} points\n", map_path, r->keyframes, r->points);
    return true;
  };
  std::thread saver;
  if (keeper) {
    saver = std::thread([&] { guarded("saving the map", [&] {
      std::unique_lock lock(save_mutex);
      while (!save_cv.wait_for(lock, std::chrono::milliseconds(100), [] { return g_stop.load(); }))
        if (auto r = keeper->tick(std::chrono::steady_clock::now())) said(*r);
    }); });
  }
  JoinOnExit join_saver{saver, [&] {
                          std::lock_guard lock(save_mutex);   // the saver is waiting, or finishing a save
                          save_cv.notify_all();
                        }};

  const TimePoint start = clock.now();
  TimePoint next_status = start + from_seconds(status_every);
  link::LinkState last_state = link::LinkState::Connecting;
  std::string last_refusal;
  while (!g_stop && (duration <= 0 || clock.now() - start < from_seconds(duration))) {
    remote.camera_tick();
    const auto s = (*link)->status();
    if (s.state != last_state) {
      console::say(stderr, "pd-remote: link {}{}{}\n", link::link_state_name(s.state), s.error.empty() ? "" : ": ",
                   s.error);
      last_state = s.state;
    }
    if (s.last_refusal != last_refusal) {   // at once: the person at the remote needs the key to list
      console::say(stderr, "pd-remote: {}\n", s.last_refusal);
      last_refusal = s.last_refusal;
    }
    if (status_every > 0 && clock.now() >= next_status) {
      next_status += from_seconds(status_every);
      std::string model_status;
      if (model) {
        const auto c = model->content();
        model_status = fmt::format("; model v{}: {} points, {} keyframes, {} facets, {} updates sent, {} map saves",
                                   remote.model_publisher().version(), c->points.size(), c->keyframes.size(),
                                   c->facets.size(), remote.counters().model_updates, saves.load());
      }
      console::say(stderr, "pd-remote: {} commands, {} frames sent, {} holds, link {} (sent {}, dropped video {}, refused keys {}){}{}\n",
                   commands.load(), remote.counters().frames_sent, holds.load(), link::link_state_name(s.state), s.counters.sent,
                   s.counters.dropped_video, s.counters.auth_denied, model_status, unwritten());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  g_stop = true;
  control.join();
  remote.stop();
  if (saver.joinable()) {
    {
      std::lock_guard lock(save_mutex);   // the saver is waiting, or finishing a save
    }
    save_cv.notify_all();
    saver.join();
  }
  bool last_save_ok = true;
  if (keeper) {
    model->reconstruction().wait_idle();   // the last keyframes mapped, then saved
    last_save_ok = said(keeper->finish());
  }
  const bool trace_ok = !trace || trace->close();
  const auto s = (*link)->status();
  const auto& c = remote.counters();
  console::say(stderr,
               "pd-remote: done: {} commands ({} stale, {} rejected), {} frames sent, {} holds for a lost console, {} late "
               "control cycles, {} poses out of the arm's reach, {} arm errors, {} CAN frames the kernel dropped{}{}; link: {} "
               "sent, {} received, {} malformed, {} duplicates, {} refused keys{}{}{}\n",
               c.commands, c.stale_commands, c.rejected_commands, c.frames_sent, c.peer_holds, late_cycles.load(),
               c.ik_failures, c.arm_errors, wam->counters().bus_rx_overflows, remote.last_error().empty() ? "" : " (last error: ",
               remote.last_error().empty() ? "" : remote.last_error() + ")", s.counters.sent, s.counters.received,
               s.counters.malformed, s.counters.duplicates, s.counters.auth_denied,
               s.last_refusal.empty() ? "" : " (last: ", s.last_refusal.empty() ? "" : s.last_refusal + ")", unwritten());
  int status = 0;
  if (!thread_error.empty()) {
    console::say(stderr, "pd-remote: internal error in {} (please report); the arm was stopped\n", thread_error);
    status = 1;
  }
  if (!last_save_ok) {
    console::say(stderr, "pd-remote: the map's last changes are not on disk ({} failed saves; see above)\n",
                 save_failures.load());
    status = 1;
  }
  if (!trace_ok) {
    // The run itself went on: a trace is never worth stopping the arm for.
    console::say(stderr, "pd-remote: --trace: {} is incomplete: {} of {} lines not written ({})\n", trace->path(),
                 trace->lost(), trace->lines(), trace->error());
    status = 1;
  }
  if (wam->state().lifecycle == drivers::ArmLifecycle::Fault) {
    console::say(stderr, "pd-remote: the arm faulted: {}\n", wam->state().fault);
    status = 1;
  }
  return status;
}

}  // namespace

int main(int argc, char** argv) { return pd::console::run_main("pd-remote", run, argc, argv); }
