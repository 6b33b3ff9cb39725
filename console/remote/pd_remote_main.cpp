// pd-remote: the remote site (the robot computer) as its own program, serving one operator
// console over the network link: the arm on CAN, the camera on it, frames to the console.
// Here the rig is the mock one (the camera carrier on simulated pucks, the mock camera),
// run on the real clock.
//   pd-remote --key remote.key --allow console.pub [--listen tcp://*:5570] [--duration S]
#include <atomic>
#include <csignal>
#include <cstdio>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "console/common/cli.h"
#include "console/common/link_flags.h"
#include "console/sim/mock_remote_rig.h"
#include "console/sim/rig_config.h"
#include "core/render/egl_context.h"
#include "core/site/remote_site.h"

namespace {
std::atomic<bool> g_stop{false};
}

int main(int argc, char** argv) {
  using namespace pd;
  console::LinkFlags lf;
  sim::RigConfig rig;
  double duration = 0, clock_offset = 0, status_every = 2.0;
  int width = 640, height = 480;
  uint64_t seed = 1;
  std::string trace_path;
  bool help = false;
  std::vector<cli::Flag> flags = console::link_flags(lf, link::LinkRole::Remote);
  flags.insert(flags.end(), {
      sim::rig_config_flag("rig configuration, JSON (as pd-sim --print-config writes it)", rig),
      cli::size_flag("size", "camera image size WxH (default 640x480)", width, height, 64, 4096),
      cli::seed_flag("seed", "seed for the camera's noise (default 1)", seed),
      cli::number_flag("duration", "seconds to run (default 0: until SIGINT or SIGTERM)", duration, 0, 1e7),
      cli::number_flag("clock-offset", "seconds this site's clock reads ahead (to test the clock sync)", clock_offset, -1e6, 1e6),
      cli::number_flag("status-every", "seconds between status lines on stderr (0: none; default 2)", status_every, 0, 3600),
      cli::text_flag("trace", "every control cycle to FILE: time, link, hold, the camera's true position (CSV)", trace_path),
      cli::switch_flag("help", "this text", help),
  });
  if (auto r = cli::parse(argc, argv, flags); !r) {
    fmt::print(stderr, "pd-remote: {}\n", r.error());
    return 2;
  }
  if (help) {
    fmt::print("{}", cli::usage("pd-remote",
                                "The remote site: the arm and the camera (the mock rig), serving one operator console\n"
                                "over an encrypted, authenticated ZeroMQ link. Only consoles whose public keys are\n"
                                "listed with --allow get through.",
                                flags));
    return 0;
  }
  auto net = console::network_config(lf, link::LinkRole::Remote, "pd-remote", seed);
  if (!net) {
    fmt::print(stderr, "pd-remote: {}\n", net.error());
    return 2;
  }
  std::FILE* trace = nullptr;
  if (!trace_path.empty() && !(trace = std::fopen(trace_path.c_str(), "w"))) {
    fmt::print(stderr, "pd-remote: --trace: {}: cannot open for writing\n", trace_path);
    return 2;
  }

  OffsetClock clock(from_seconds(clock_offset));
  // The camera renders on this thread (its GL context is current here); the arm runs on its own.
  auto gl = render::EglContext::create_headless();
  if (!gl) {
    fmt::print(stderr, "pd-remote: the mock camera's renderer: {}\n", gl.error());
    return 1;
  }
  std::mutex pose_mutex;
  geo::Pose true_pose = rig.home();
  auto mock = sim::MockRemoteRig::create(rig, clock, width, height, seed, [&] {
    std::lock_guard lock(pose_mutex);
    return true_pose;
  });
  if (!mock) {
    fmt::print(stderr, "pd-remote: the mock rig: {}\n", mock.error());
    return 1;
  }
  sim::MockRemoteRig& m = **mock;
  auto link = link::ZmqLink::open(link::LinkRole::Remote, *net, clock);
  if (!link) {
    const bool bind = link.error().starts_with("bind");
    fmt::print(stderr, "pd-remote: {}{}\n", link.error(),
               bind ? " (is another pd-remote running? choose another port with --listen)" : "");
    return 1;
  }
  site::RemoteConfig rc;
  rc.camera = m.camera;
  rc.jpeg_quality = rig.link_jpeg_quality;
  site::RemoteSite remote(clock, *m.wam, *m.camera_driver, m.kinematics, **link, rc);
  if (auto r = remote.start(); !r) {
    fmt::print(stderr, "pd-remote: the arm did not start: {}\n", r.error());
    return 1;
  }
  {
    std::lock_guard lock(pose_mutex);
    true_pose = m.true_camera_pose();
  }
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  fmt::print(stderr, "pd-remote: listening on {} for {} operator key(s); the arm is held until a console commands\n",
             (*link)->endpoint(), net->allowed_operators.size());

  // The arm's control cycle at 500 Hz.
  std::atomic<uint64_t> late_cycles{0}, commands{0}, holds{0};   // the control thread's, for the status lines
  std::thread control([&] {
    const Duration period = std::chrono::milliseconds(2);
    TimePoint next = clock.now();
    if (trace) std::fputs("time_ns,link_up,holding_for_peer,commands,x,y,z\n", trace);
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
      const geo::Pose p = m.true_camera_pose();
      {
        std::lock_guard lock(pose_mutex);
        true_pose = p;
      }
      if (trace)
        fmt::print(trace, "{},{},{},{},{:.6f},{:.6f},{:.6f}\n", link::to_ns(clock.now()), (*link)->peer_present() ? 1 : 0,
                   remote.counters().peer_holds, remote.counters().commands, p.translation().x(), p.translation().y(),
                   p.translation().z());
    }
  });

  const TimePoint start = clock.now();
  TimePoint next_status = start + from_seconds(status_every);
  link::LinkState last_state = link::LinkState::Connecting;
  std::string last_refusal;
  while (!g_stop && (duration <= 0 || clock.now() - start < from_seconds(duration))) {
    remote.camera_tick();
    const auto s = (*link)->status();
    if (s.state != last_state) {
      fmt::print(stderr, "pd-remote: link {}{}{}\n", link::link_state_name(s.state), s.error.empty() ? "" : ": ",
                 s.error);
      last_state = s.state;
    }
    if (s.last_refusal != last_refusal) {   // at once: the person at the remote needs the key to list
      fmt::print(stderr, "pd-remote: {}\n", s.last_refusal);
      last_refusal = s.last_refusal;
    }
    if (status_every > 0 && clock.now() >= next_status) {
      next_status += from_seconds(status_every);
      fmt::print(stderr, "pd-remote: {} commands, {} frames sent, {} holds, link {} (sent {}, dropped video {}, refused keys {})\n",
                 commands.load(), remote.counters().frames_sent, holds.load(), link::link_state_name(s.state), s.counters.sent,
                 s.counters.dropped_video, s.counters.auth_denied);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  g_stop = true;
  control.join();
  remote.stop();
  if (trace) std::fclose(trace);
  const auto s = (*link)->status();
  const auto& c = remote.counters();
  fmt::print(stderr,
             "pd-remote: done: {} commands ({} stale, {} rejected), {} frames sent, {} holds for a lost console, {} late "
             "control cycles; link: {} sent, {} received, {} malformed, {} duplicates, {} refused keys{}{}\n",
             c.commands, c.stale_commands, c.rejected_commands, c.frames_sent, c.peer_holds, late_cycles.load(),
             s.counters.sent, s.counters.received, s.counters.malformed, s.counters.duplicates, s.counters.auth_denied,
             s.last_refusal.empty() ? "" : " (last: ", s.last_refusal.empty() ? "" : s.last_refusal + ")");
  if (m.wam->state().lifecycle == drivers::ArmLifecycle::Fault) {
    fmt::print(stderr, "pd-remote: the arm faulted: {}\n", m.wam->state().fault);
    return 1;
  }
  return 0;
}
