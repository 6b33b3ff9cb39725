#pragma once
// Local bundle adjustment (Ceres, Huber loss): the poses of recent keyframes and the points
// they see, with the other keyframes that see those points held fixed, and every free pose
// tied to its kinematic prior (which gives the map its metric scale and its world frame).
#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/pose.h"

namespace pd::recon {

struct BaKeyframe {
  uint32_t id = 0;
  geo::Pose T_world_camera;
  geo::Pose T_world_prior;
  bool fixed = false;
};

struct BaPoint {
  uint32_t id = 0;
  geo::Vec3 X;
};

struct BaObservation {
  size_t keyframe = 0;   // index into keyframes
  size_t point = 0;      // index into points
  Eigen::Vector2d x;     // undistorted normalized
};

struct BaConfig {
  double focal_px = 520;
  double sigma_px = 1.0;
  double huber_px = 2.0;
  double prior_sigma_m = 0.001;
  double prior_sigma_rad = 0.0035;
  int max_iterations = 15;
  // Asked between iterations; true stops the solve early, keeping what it has reached (the
  // mapper stops a global adjustment when a new keyframe waits).
  std::function<bool()> stop;
};

struct BaProblem {
  std::vector<BaKeyframe> keyframes;
  std::vector<BaPoint> points;
  std::vector<BaObservation> observations;
};

struct BaResult {
  double initial_rms_px = 0, final_rms_px = 0;
  int iterations = 0;
  bool converged = false;
  std::vector<double> error_px;   // per observation, after
};

// Solves in place.
BaResult bundle_adjust(BaProblem& problem, const BaConfig& config);

}  // namespace pd::recon
