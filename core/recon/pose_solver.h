#pragma once
// A camera pose from 2D-3D correspondences: PnP inside RANSAC (OpenCV), then a robust
// refinement (Ceres, Huber loss) that also weighs the kinematic prior, and the covariance
// of what vision alone says about the pose (for the keyframe decision).
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/pose.h"

namespace pd::recon {

struct Correspondence {
  geo::Vec3 X;          // world point
  Eigen::Vector2d x;    // undistorted normalized observation
};

struct PosePrior {
  geo::Pose T_world_camera;
  double sigma_m = 0.001;      // of the camera centre, each axis
  double sigma_rad = 0.0035;   // of the orientation, each axis
};

struct PoseSolverConfig {
  double focal_px = 520;        // to express normalized errors in pixels
  double ransac_threshold_px = 3.0;
  int ransac_iterations = 100;
  double sigma_px = 1.0;        // of a feature's position
  double huber_px = 2.0;
  double inlier_px = 3.0;       // after refinement
  int max_iterations = 10;
};

struct PoseEstimate {
  geo::Pose T_world_camera;
  std::vector<char> inlier;      // per correspondence
  int inliers = 0;
  double rms_px = 0;             // over the inliers
  // Of (world rotation vector, camera centre), from the observations alone; empty when
  // vision alone does not determine the pose.
  std::optional<Eigen::Matrix<double, 6, 6>> covariance;
};

// The robust pose from `initial`; `prior` weighs in when given. `with_covariance` false
// skips the covariance (and the second pass without outliers): a quick estimate to refine later.
PoseEstimate refine_pose(const std::vector<Correspondence>& c, const geo::Pose& initial,
                         const std::optional<PosePrior>& prior, const PoseSolverConfig& config,
                         bool with_covariance = true);

// RANSAC over minimal PnP solutions, then refine_pose on the consensus. Empty when fewer than
// `min_inliers` agree.
std::optional<PoseEstimate> ransac_pose(const std::vector<Correspondence>& c, const std::optional<PosePrior>& prior,
                                        const PoseSolverConfig& config, int min_inliers, bool with_covariance = true);

// The 95% bound of the position (m) and orientation (rad) errors of a covariance: the
// largest axis of each 3D confidence ellipsoid (chi-square, 3 degrees of freedom).
std::pair<double, double> confidence_95(const Eigen::Matrix<double, 6, 6>& covariance);

}  // namespace pd::recon
