#pragma once
// The remote site (the robot computer): takes the operator's desired camera poses from the
// link, limits their speed, solves the arm's kinematics and drives the arm; stamps every
// camera frame with the pose it was taken from and sends it to the operator.
// control_tick() and camera_tick() may run on two threads (the arm's and the camera's).
#include <atomic>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>

#include "core/geometry/arm_kinematics.h"
#include "core/geometry/camera_model.h"
#include "core/link/transport.h"
#include "core/site/model_sync.h"
#include "core/teleop/pose_limiter.h"
#include "drivers/camera/camera.h"
#include "drivers/clock.h"
#include "drivers/wam/arm.h"

namespace pd::site {

struct RemoteConfig {
  geo::CameraIntrinsics camera;
  teleop::PoseLimits limits;
  Duration arm_state_period = std::chrono::milliseconds(100);
  Duration status_period = std::chrono::seconds(1);   // the drivers' counters, for the console's diagnostics
  Duration command_timeout = std::chrono::milliseconds(500);  // no command for this long: hold
  // How long before its timestamp a frame was exposed (a camera that stamps the end of the
  // frame, a known exposure delay): the pose is taken at capture_time - camera_latency.
  Duration camera_latency{};
  int jpeg_quality = 80;   // frames on the link; 0: raw RGB
  Duration model_period = std::chrono::milliseconds(100);   // model updates at most this often
  ModelPublisherConfig model;
};

struct RemoteCounters {
  uint64_t commands = 0;
  uint64_t stale_commands = 0;   // older sequence than one already applied
  uint64_t rejected_commands = 0; // not a finite rigid pose
  uint64_t ik_failures = 0;
  uint64_t frames_sent = 0;
  uint64_t camera_errors = 0;
  uint64_t arm_errors = 0;
  uint64_t link_errors = 0;
  uint64_t peer_holds = 0;       // the operator went away: the arm was stopped where it was
  uint64_t commands_awaiting_operator = 0;   // far from the arm after power came or a new console: not followed
  uint64_t encode_errors = 0;
  uint64_t model_updates = 0, model_snapshots = 0;
  uint64_t model_resyncs = 0;    // a console asked for a snapshot
};

class RemoteSite {
 public:
  // A solution of the inverse kinematics this far (rad, or m) from the last command in any
  // joint is refused: another branch, never a step to take in one cycle.
  static constexpr double kMaxJointStep = 0.1;
  // After power-on or a new console, commands are followed once one is this near the arm.
  static constexpr double kResumeDistance = 0.03, kResumeAngle = 0.087;
  RemoteSite(Clock& clock, drivers::Arm& arm, drivers::Camera& camera, const geo::ArmKinematics& kinematics,
             link::Transport& link, RemoteConfig config);
  std::expected<void, std::string> start();
  // The arm's control cycle (call at the arm's rate).
  void control_tick(double dt);
  // Forward any new camera frame (call often; it returns at once when there is none).
  void camera_tick();
  void stop();
  const RemoteCounters& counters() const { return counters_; }
  std::string last_error() const;
  // The camera pose from the measured joint angles at time t (interpolated).
  std::optional<geo::Pose> camera_pose_at(TimePoint t) const;
  // Called with every frame and the kinematic camera pose at its capture, on the camera
  // tick's thread (the reconstruction's input).
  using FrameObserver = std::function<void(const drivers::Frame&, const geo::Pose& T_world_camera)>;
  void set_frame_observer(FrameObserver f) { observer_ = std::move(f); }
  // Sends the console what changed in the model (a snapshot to a console that has none), at
  // most every model_period; call with the model as it stands, on the camera tick's thread.
  void publish_model(const ModelContent& now);
  const ModelPublisher& model_publisher() const { return publisher_; }

 private:
  void take_commands();
  void send_frame(const drivers::Frame& frame, const geo::Pose& pose);
  void send_status();
  Clock& clock_;
  drivers::Arm& arm_;
  drivers::Camera& camera_;
  const geo::ArmKinematics& kin_;
  link::Transport& link_;
  RemoteConfig config_;
  teleop::PoseLimiter limiter_;
  geo::Pose target_;
  uint64_t last_sequence_ = 0;
  TimePoint last_command_time_{};
  std::vector<double> q_cmd_prev_, qd_cmd_prev_;
  mutable std::mutex history_mutex_;   // the control thread writes, the camera thread reads
  std::deque<std::pair<TimePoint, std::vector<double>>> history_;
  bool holding_for_peer_ = false;
  bool powered_ = true;              // the last cycle's; the control thread's
  bool await_operator_ = false;      // power came (or a new console): wait for a command near the arm
  std::vector<double> q_measured_;   // the last cycle's joints
  uint64_t operator_session_ = 0;
  TimePoint next_arm_state_{}, next_status_{};
  // The camera thread's counters (the camera's, and the site's it keeps), copied for the
  // control thread, which sends them.
  mutable std::mutex camera_counters_mutex_;
  drivers::CameraCounters camera_counters_;
  RemoteCounters camera_side_;   // only the camera thread's fields are meaningful
  RemoteCounters counters_;
  void set_error(std::string e);
  mutable std::mutex error_mutex_;   // both threads report errors
  std::string last_error_;
  FrameObserver observer_;
  ModelPublisher publisher_;
  std::atomic<bool> model_resync_{false};   // set by the control thread, taken by the camera's
  uint64_t model_epoch_ = 0;
  TimePoint next_model_{};
};

}  // namespace pd::site
