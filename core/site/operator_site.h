#pragma once
// The operator site: reads the master, maps it to a desired camera pose, sends commands, and
// keeps the newest frame from the remote site for the predictor.
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "core/link/transport.h"
#include "core/predict/predictor.h"
#include "core/site/model_sync.h"
#include "core/teleop/teleop_mapping.h"
#include "drivers/clock.h"
#include "drivers/phantom/master_device.h"

namespace pd::site {

struct OperatorCounters {
  uint64_t master_samples = 0;
  uint64_t master_errors = 0;      // bad reports and disconnections
  uint64_t master_reconnects = 0;
  uint64_t master_reanchors = 0;   // a gap in a position master's reports re-anchored teleop
  uint64_t commands_sent = 0;
  uint64_t frames_received = 0;
  uint64_t frames_rejected = 0;   // wrong size or encoding
  uint64_t stale_frames = 0;      // older than one already held
  uint64_t commands_held = 0;     // not sent: no remote, or it has not said where the arm is
  uint64_t link_losses = 0;
  uint64_t power_waits = 0;       // the arm lost (or had not yet) motor power: teleop re-anchors when it comes
  uint64_t model_updates = 0;
  uint64_t model_refused = 0;     // a gap or a malformed update
  uint64_t model_resyncs = 0;     // snapshots asked for
  uint64_t bad_remote_counters = 0;   // in RemoteStatus: a foreign or over-long name, not finite, or over the cap
};

// What the remote last said about the arm, as the console's HUD shows it.
struct ArmReport {
  TimePoint received{};
  std::string lifecycle;   // "idle", "active", "fault"
  std::string fault;
  bool powered = false;
};

// The remote's counters by name (its drivers and site), for the diagnostics window. Only
// names of the remote's own ("arm.", "camera.", "remote.") are kept, so a remote cannot pass
// its figures off as the console's, and at most kMaxCounters of them.
struct RemoteReport {
  static constexpr size_t kMaxCounters = 256, kMaxName = 64;
  TimePoint received{};
  std::vector<std::pair<std::string, double>> counters;
  std::string last_error;
};

class OperatorSite {
 public:
  OperatorSite(Clock& clock, drivers::MasterDevice& master, link::Transport& link, teleop::TeleopConfig teleop,
               const geo::Pose& initial_camera);
  // A rate master's last deflection counts this long without a fresh report.
  static constexpr Duration kRateStaleAfter = std::chrono::milliseconds(250);
  // More reports lost than this between two position samples and teleop re-anchors (20 ms at 1 kHz).
  static constexpr uint32_t kMaxContinuousGap = 20;
  // Reads every master report that is due; call at the master's rate.
  void master_tick();
  void send_command();
  // Takes what the link delivered and decodes its frames: take_messages(), decode_frames(),
  // publish_frames() in one, for a caller with one thread.
  void receive();
  // The same in three steps, so that a console whose master thread shares this site's lock
  // decodes frames (milliseconds each) without holding it: take_messages() and
  // publish_frames() under the lock, decode_frames() (like apply_model_updates()) outside.
  // Model updates and frames are only queued by take_messages() (cheap).
  void take_messages();
  void decode_frames();
  void publish_frames();
  // Applies the queued model updates (decoding keyframe images, rebuilding the model: some
  // milliseconds), and asks for a snapshot when the model cannot follow. Safe to call on
  // another thread than master_tick() and without the lock that guards the rest.
  void apply_model_updates();
  const geo::Pose& desired() const { return teleop_.desired(); }
  bool clutched() const { return clutched_; }
  // The console's own clutch (a key): holds the camera where it is while the master moves
  // freely, as the master's clutch button does; teleop re-anchors on release.
  void set_console_clutch(bool on) { console_clutch_ = on; }
  bool console_clutch() const { return console_clutch_; }
  uint32_t master_buttons() const { return buttons_; }   // bit k: button k+1 held
  // Presses of the master's second button (the first is the clutch), counted so that a
  // reader polling now and then misses none: the console starts the next trial on each.
  uint64_t button2_presses() const { return button2_presses_; }
  const std::optional<ArmReport>& arm_report() const { return arm_report_; }
  const std::optional<RemoteReport>& remote_report() const { return remote_report_; }
  const std::optional<predict::ReceivedFrame>& newest_frame() const { return newest_; }
  // The capture time and pose of every frame received since the last call (a view that
  // shows only the newest still learns the poses of all, to align the model with them).
  std::vector<std::pair<TimePoint, geo::Pose>> take_frame_poses() { return std::exchange(frame_poses_, {}); }
  const OperatorCounters& counters() const { return counters_; }
  const std::string& last_error() const { return last_error_; }
  TimePoint last_master_time() const { return last_master_time_; }
  // Whether the remote site is connected (a network link knows; the simulated one always is).
  bool link_up() const { return link_.peer_present(); }
  // Whether the remote has reported where the arm is since the link last came up (until then
  // no command is sent).
  bool anchored() const { return anchored_; }
  // The remote's model as replicated here; null until its first snapshot arrived.
  std::shared_ptr<const predict::SceneModel> model() const;
  ModelReplicaCounters model_counters() const;
  std::string model_error() const;
  // Asks for a snapshot again when one asked for has not come by then.
  static constexpr Duration kResyncRetry = std::chrono::seconds(1);

 private:
  Clock& clock_;
  drivers::MasterDevice& master_;
  link::Transport& link_;
  teleop::TeleopMapping teleop_;
  bool clutched_ = true;
  uint32_t buttons_ = 0;
  uint64_t button2_presses_ = 0;
  bool console_clutch_ = false;
  std::optional<ArmReport> arm_report_;
  std::optional<RemoteReport> remote_report_;
  uint64_t sequence_ = 0;
  TimePoint last_master_time_{};
  uint32_t epoch_ = 0;
  Eigen::Matrix<double, 6, 1> rate_ = Eigen::Matrix<double, 6, 1>::Zero();
  TimePoint rate_time_{};
  std::optional<TimePoint> last_tick_;
  std::optional<predict::ReceivedFrame> newest_;
  std::vector<uint8_t> pixels_;   // decoded frame, reused
  std::vector<std::pair<TimePoint, geo::Pose>> frame_poses_;
  uint64_t remote_session_ = 0;
  bool anchored_ = false;   // teleop starts from the arm's reported pose, after every (re)connection
  uint64_t anchor_epoch_ = 0;
  // Frames between take_messages() and publish_frames(): as they came, then decoded.
  struct DecodedFrame {
    uint64_t session = 0;   // the remote's, when it came: one from before a restart is dropped
    std::optional<predict::ReceivedFrame> frame;
    std::string error;      // why it was rejected
  };
  std::mutex frames_mutex_;
  std::vector<std::pair<uint64_t, link::msg::Envelope>> queued_frames_;
  std::vector<DecodedFrame> decoded_frames_;
  mutable std::mutex model_mutex_;   // the replica and what belongs to it
  std::vector<link::msg::ModelUpdate> pending_model_;
  bool clear_model_ = false;
  ModelReplica replica_;
  std::optional<TimePoint> last_resync_, unsynced_since_;
  std::string model_error_;
  OperatorCounters counters_;
  std::string last_error_;
};

}  // namespace pd::site
