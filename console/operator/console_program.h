#pragma once
// pd-console in its parts, each of which a test can drive without a process:
//   the options   argv into a plain struct (ConsoleOptions), its combinations checked (Check);
//   the set-up    the output folder, the network link to pd-remote (ConsoleProgram::set_up),
//                 and the wait for the remote to answer (connect);
//   the run       the mock master on its thread, the views drawn and scored, and with
//                 --window the operator's window (run);
//   the shutdown  the threads stopped in order, and the report: OUT/metrics.json and the
//                 summary lines (shut_down, report).
// Each part that fails says so in one ConsoleFailure: the line pd-console prints and its exit
// status. pd_console_main.cpp only parses, runs the parts in turn and maps a failure to its exit.
#include <atomic>
#include <expected>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "console/common/cli.h"
#include "console/common/link_flags.h"
#include "console/operator/console_window.h"
#include "console/sim/rig_sim.h"

namespace pd::console {

// Why pd-console stops: `message` goes to stderr as "pd-console: MESSAGE", and the process
// exits `exit_code` (2: a flag or a file it names; 1: the run failed).
struct ConsoleFailure {
  int exit_code = 1;
  std::string message;
};

struct ConsoleOptions {
  ConsoleOptions();   // the defaults the flags' help names

  LinkFlags link;
  sim::SimOptions sim;            // the run's figures, in pd-sim's metrics.json form
  double connect_timeout_s = 30;
  bool help = false, score_all = false, at_rest = false;
  bool window = false, headless = false, offscreen = false;
  std::string video;              // headless: the shown views to this MP4 too
  ConsoleWindowConfig window_config;   // its window.width 0: --window-size not given

  // The flags' combinations (each value was checked as it was parsed): the first one refused,
  // naming its flag ("--headless: not with --window").
  std::expected<void, std::string> Check() const;
  // What the flags not given mean, once checked: --duration 10 s (with --window, until the
  // window is closed); the window the view's size.
  void apply_defaults();
};

// The flags, bound to `o` (which must outlive the parse).
std::vector<cli::Flag> console_flags(ConsoleOptions& o);
// --help's text.
std::string console_usage();
// argv into options: checked and their defaults applied, except with --help (then `help`
// alone matters). A bad flag or value, or a combination Check refuses: exit status 2.
std::expected<ConsoleOptions, ConsoleFailure> parse_console_options(int argc, char** argv);

class ConsoleProgram {
 public:
  // The output folder (OUT/frames, no metrics.json from before) and the link to the remote,
  // not connected yet. `stop` ends the run from outside (a signal), and is set by the run
  // itself when it ends (the window closed, --duration over, a thread failed).
  static std::expected<std::unique_ptr<ConsoleProgram>, ConsoleFailure> set_up(const ConsoleOptions& options,
                                                                               std::atomic<bool>& stop);
  // Stops and joins whatever threads still run (every way out, a failure's too).
  ~ConsoleProgram();
  ConsoleProgram(const ConsoleProgram&) = delete;
  ConsoleProgram& operator=(const ConsoleProgram&) = delete;

  // Waits for the remote to answer (--connect-timeout), saying so on stderr.
  std::expected<void, ConsoleFailure> connect();
  // The run: the master thread, the views (on this thread, or with --window on their own,
  // the window on this one), until --duration is over, the window is closed, or `stop`.
  std::expected<void, ConsoleFailure> run();
  // Stops the master thread; a thread that failed is reported here ("internal error in").
  std::expected<void, ConsoleFailure> shut_down();
  // After shut_down: the run's figures, in metrics.json's form (pd-sim's keys, and `link`,
  // `model`, and with --window `display`).
  nlohmann::json metrics() const;
  // Writes OUT/metrics.json and says what the run did (stdout), as pd-console ends.
  std::expected<void, ConsoleFailure> report();

 private:
  struct State;
  explicit ConsoleProgram(std::unique_ptr<State> s);
  std::unique_ptr<State> s_;
};

}  // namespace pd::console
