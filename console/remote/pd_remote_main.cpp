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
// The parts (options, set-up, start, run, shutdown and its report) are in remote_program.h;
// this file only parses, runs them in turn and maps a failure to its exit status.
#include <atomic>
#include <csignal>

#include "console/common/heap_tuning.h"
#include "console/common/program.h"
#include "console/remote/remote_program.h"

namespace {

std::atomic<bool> g_stop{false};

int run(int argc, char** argv) {
  using namespace pd::console;
  // This process drives the arm: its own output must never end it (see say).
  ignore_sigpipe();
  reuse_large_buffers();
  auto fail = [](const RemoteFailure& f) {
    say(stderr, "pd-remote: {}\n", f.message);
    return f.exit_code;
  };
  auto options = parse_remote_options(argc, argv);
  if (!options) return fail(options.error());
  if (options->help) {
    say(stdout, "{}", remote_usage());
    return 0;
  }
  auto program = RemoteProgram::set_up(*options, g_stop);
  if (!program) return fail(program.error());
  if (auto r = (*program)->start(); !r) return fail(r.error());
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  (*program)->run();
  auto report = (*program)->shut_down();
  return report ? 0 : fail(report.error());
}

}  // namespace

int main(int argc, char** argv) { return pd::console::run_main("pd-remote", run, argc, argv); }
