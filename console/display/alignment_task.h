#pragma once
// The alignment task of the paper's experiment: the operator brings the camera to the pose
// from which a target letter in the scene lines up with a white outline drawn over the view.
// A trial runs from its start until the camera itself (the pose of the newest frame from the
// remote, not the pose commanded) has stayed within tolerance for a hold time: aligned means
// the arm got there, as the video confirms. Both 6-D residuals, the commanded pose's and the
// camera's, are kept for the whole trial and written as its result.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/geometry/camera_model.h"
#include "core/geometry/pose.h"
#include "drivers/clock.h"

namespace pd::display {

struct AlignmentTarget {
  char letter = 'A';
  geo::Pose T_world_camera = geo::Pose::Identity();   // the pose to match
  std::vector<std::vector<geo::Vec3>> outline;        // the letter's outline in the world, closed polylines
};

struct AlignmentTolerance {
  double position_m = 0.01;
  double angle_rad = 0.035;   // 2 degrees
  double hold_s = 0.5;        // within both for this long
};

// Target to current camera, in the target camera's frame: (dx dy dz) in metres, then the
// rotation vector in radians.
using Residual = Eigen::Matrix<double, 6, 1>;
Residual alignment_residual(const geo::Pose& T_world_target, const geo::Pose& T_world_current);

// The outline as seen from the target pose: where the letter is in a view that is aligned.
// Polylines in view pixels (points behind the camera dropped).
std::vector<std::vector<Eigen::Vector2d>> outline_in_view(const AlignmentTarget& target,
                                                          const geo::CameraIntrinsics& camera);

class AlignmentTask {
 public:
  AlignmentTask(std::vector<AlignmentTarget> targets, AlignmentTolerance tolerance)
      : targets_(std::move(targets)), tolerance_(tolerance) {}

  bool empty() const { return targets_.empty(); }
  // Starts the next letter in turn (abandoning a running trial).
  void start_next(TimePoint now);
  void abort(TimePoint now);
  // Once per displayed frame, with the pose the operator commands, the camera's pose at the
  // newest frame (none yet: nullopt) and the mode the view was drawn in. Returns a finished
  // trial's result (aligned or aborted), once.
  std::optional<nlohmann::json> update(TimePoint now, const geo::Pose& T_world_commanded,
                                       const std::optional<geo::Pose>& T_world_camera, std::string_view mode);

  const AlignmentTarget* active() const { return active_ ? &targets_[*active_] : nullptr; }
  double elapsed_s(TimePoint now) const;
  const Residual& last_residual() const { return last_; }            // the camera's
  const Residual& last_commanded_residual() const { return last_commanded_; }
  bool within() const { return within_since_.has_value(); }
  const AlignmentTolerance& tolerance() const { return tolerance_; }
  int trials_started() const { return trial_; }
  // The camera's residual over the running trial: time since its start, |position| m, angle rad.
  const std::vector<Eigen::Vector3d>& history() const { return history_; }

 private:
  nlohmann::json finish(TimePoint now, bool aligned);
  std::vector<AlignmentTarget> targets_;
  AlignmentTolerance tolerance_;
  std::optional<size_t> active_;
  size_t next_ = 0;
  int trial_ = 0;
  TimePoint started_{};
  std::optional<TimePoint> within_since_;
  Residual last_ = Residual::Zero(), last_commanded_ = Residual::Zero();
  bool seen_camera_ = false;   // a frame's pose has come during this trial
  std::vector<Eigen::Vector3d> history_;
  nlohmann::json samples_;
  std::optional<nlohmann::json> finished_;
};

}  // namespace pd::display
