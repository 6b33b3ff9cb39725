#pragma once
// The paper's keyframe rule (section IV): a frame becomes a keyframe only if its pose is
// certain (the 95% confidence bound from the pose covariance within limits) and it is novel
// (no keyframe nearby is both close, relative to the mean scene depth, and looking the same way).
#include <optional>
#include <span>
#include <string>

#include <Eigen/Core>

#include "core/geometry/pose.h"

namespace pd::recon {

struct KeyframePolicy {
  // The 95% position bound, as a fraction of the scene depth: what misregisters a texture
  // is the angle the error subtends, so 1% is about 0.6 deg wherever the camera is.
  double max_position_95_fraction = 0.01;
  double max_rotation_95_rad = 0.01;    // about 0.6 deg, the same angle
  double min_distance_fraction = 0.10;  // of the mean scene depth
  double min_angle_rad = 0.17;          // about 10 deg between principal rays
};

struct KeyframeDecision {
  bool certain = false, novel = false;
  double position_95_m = 0, rotation_95_rad = 0;
  double nearest_distance_fraction = 0, nearest_angle_rad = 0;   // of the most similar keyframe
  std::string why;   // why not, when not
  bool take() const { return certain && novel; }
};

// `covariance`: of (world rotation vector, camera centre) from vision; empty when vision
// did not determine the pose. `keyframes`: the poses of the keyframes so far.
KeyframeDecision decide_keyframe(const KeyframePolicy& policy, const std::optional<Eigen::Matrix<double, 6, 6>>& covariance,
                                 const geo::Pose& T_world_camera, double scene_depth_m,
                                 std::span<const geo::Pose> keyframes);

}  // namespace pd::recon
