// pd-console: the operator site as its own program: the master, the predictor and the view,
// connected to pd-remote over the network link. Here the master is the mock Phantom moved by
// the scripted hand through the standard motion; on the mock rig each view is scored against
// the truth. With --window the views are shown in the operator's window (late-latched, with
// the HUD); without, they are written (frames, an MP4 with --video).
//   pd-console --key console.key --server-key remote.pub [--connect tcp://HOST:5570] [--out DIR] [--window]
// The program's parts (options, set-up, run, shutdown and report) are in console_program.h.
#include <atomic>
#include <csignal>

#include "console/common/heap_tuning.h"
#include "console/common/program.h"
#include "console/operator/console_program.h"

namespace {
std::atomic<bool> g_stop{false};

int fail(const pd::console::ConsoleFailure& f) {
  pd::console::say(stderr, "pd-console: {}\n", f.message);
  return f.exit_code;
}

int run(int argc, char** argv) {
  using pd::console::ConsoleProgram;
  // This process reads the master: its own output must never end it (see console::say).
  pd::console::ignore_sigpipe();
  pd::console::reuse_large_buffers();
  const auto options = pd::console::parse_console_options(argc, argv);
  if (!options) return fail(options.error());
  if (options->help) {
    pd::console::say(stdout, "{}", pd::console::console_usage());
    return 0;
  }
  auto program = ConsoleProgram::set_up(*options, g_stop);
  if (!program) return fail(program.error());
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  // The remote answers, the run, its end in order, its report: the first failure ends it.
  for (auto part : {&ConsoleProgram::connect, &ConsoleProgram::run, &ConsoleProgram::shut_down,
                    &ConsoleProgram::report})
    if (auto r = ((**program).*part)(); !r) return fail(r.error());
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return pd::console::run_main("pd-console", run, argc, argv); }
