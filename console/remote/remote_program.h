#pragma once
// pd-remote in its parts, each of which a test can drive without a process:
//   the options   argv into a plain struct (RemoteOptions), its combinations checked (Check);
//   the set-up    the trace, the rig (the mock one, or the WAM and the camera), the link,
//                 the reconstruction and the map with its keyframe store (RemoteProgram::set_up);
//   the start     the arm started, the control cycle and the map keeper on their threads (start);
//   the run       the camera, the link's state and the status lines, until --duration is
//                 over or `stop` (run);
//   the shutdown  the threads stopped in order, the arm stopped, the map's last save, and the
//                 report: the done line and the exit status (shut_down).
// A part that fails says so in one RemoteFailure: the line pd-remote prints and its exit
// status. pd_remote_main.cpp only parses, runs the parts in turn and maps a failure to its exit.
#include <atomic>
#include <expected>
#include <memory>
#include <string>
#include <vector>

#include "console/common/cli.h"
#include "console/common/link_flags.h"
#include "console/remote/wam_rig.h"
#include "console/sim/rig_config.h"
#include "core/site/map_keeper.h"

namespace pd::console {

// Why pd-remote stops: `message` goes to stderr as "pd-remote: MESSAGE", and the process exits
// `exit_code` (2: a flag or a file it names; 1: the run failed).
struct RemoteFailure {
  int exit_code = 1;
  std::string message;
};

struct RemoteOptions {
  LinkFlags link;
  sim::RigConfig rig;
  double duration_s = 0;          // 0: until stopped
  double clock_offset_s = 0;
  double status_every_s = 2;
  int width = 640, height = 480;
  uint64_t seed = 1;
  std::string trace_path;
  site::MapKeeperConfig map;      // map.map_path empty: no map kept
  double keyframe_memory_mb = 64;
  remote::WamRigOptions real;     // real.can_interface empty: the mock rig
  bool help = false;

  bool real_rig() const { return !real.can_interface.empty(); }
  // The flags' combinations and the files they name (each value was checked as it was
  // parsed): the first one refused, naming its flag ("--camera: the real rig needs both ...").
  std::expected<void, std::string> Check() const;
};

// The flags, bound to `o` (which must outlive the parse).
std::vector<cli::Flag> remote_flags(RemoteOptions& o);
std::string remote_usage();
// argv into options, checked (except with --help). Refused: exit status 2.
std::expected<RemoteOptions, RemoteFailure> parse_remote_options(int argc, char** argv);

// What the run did, for the done line and for tests.
struct RemoteReport {
  uint64_t commands = 0, frames_sent = 0, peer_holds = 0, late_cycles = 0, map_saves = 0, map_save_failures = 0;
  uint64_t keyframes_stored = 0;
  std::string thread_error;       // an exception a thread stopped on ("" when none)
  bool arm_faulted = false;
};

class RemoteProgram {
 public:
  // Everything the run needs, nothing moving yet: the arm not started, the map loaded.
  // `stop` ends the run from outside (a signal); the run sets it when a thread fails.
  static std::expected<std::unique_ptr<RemoteProgram>, RemoteFailure> set_up(const RemoteOptions& options,
                                                                              std::atomic<bool>& stop);
  // Stops and joins whatever threads still run (every way out, a failure's too).
  ~RemoteProgram();
  RemoteProgram(const RemoteProgram&) = delete;
  RemoteProgram& operator=(const RemoteProgram&) = delete;

  // The arm started (held until a console commands), the control and map threads running.
  std::expected<void, RemoteFailure> start();
  // Until --duration is over or `stop`: the camera's frames, the link's state, status lines.
  void run();
  // The threads stopped, the arm stopped, the map's last save, the done line on stderr;
  // the exit status's reason when the run did not end well (a thread's error, the map's last
  // changes not on disk, an incomplete trace, an arm fault).
  std::expected<RemoteReport, RemoteFailure> shut_down();

  std::string endpoint() const;   // where the link listens

 private:
  struct State;
  explicit RemoteProgram(std::unique_ptr<State> s);
  std::unique_ptr<State> s_;
};

}  // namespace pd::console
