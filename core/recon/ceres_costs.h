#pragma once
// Ceres cost functions shared by pose refinement and bundle adjustment. Include only from
// the .cpp files that run Ceres (its headers are heavy).
//
// A pose is a rotation correction `delta` (a rotation vector, zero at the start) on a fixed
// starting orientation R0 of R_camera_world, and the camera centre in the world:
// X_camera = exp(delta) R0 (X_world - centre). The correction stays small, so the rotation
// vector is never near its singularity at 180 degrees (a camera looking down is close to it).
#include <ceres/rotation.h>

#include "core/geometry/pose.h"

namespace pd::recon {

struct PoseParams {
  geo::Mat3 R0_cw = geo::Mat3::Identity();
  Eigen::Vector3d delta = Eigen::Vector3d::Zero();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
};

inline PoseParams to_params(const geo::Pose& T_world_camera) {
  PoseParams p;
  p.R0_cw = T_world_camera.linear().transpose();
  p.centre = T_world_camera.translation();
  return p;
}

inline geo::Pose from_params(const PoseParams& p) {
  const geo::Mat3 R_cw = geo::exp_rotation(p.delta) * p.R0_cw;
  return geo::make_pose(R_cw.transpose(), p.centre);
}

template <typename T>
void to_camera(const geo::Mat3& R0, const T* delta, const T* centre, const T* X, T* out) {
  T d[3] = {X[0] - centre[0], X[1] - centre[1], X[2] - centre[2]};
  T y[3];
  for (int r = 0; r < 3; ++r) y[r] = T(R0(r, 0)) * d[0] + T(R0(r, 1)) * d[1] + T(R0(r, 2)) * d[2];
  ceres::AngleAxisRotatePoint(delta, y, out);
}

// Reprojection on the normalized plane, in pixels over one sigma for every feature (a
// corner from a coarser pyramid level is weighed the same as one from the full image).
struct PointCost {
  PointCost(const geo::Mat3& R0, const Eigen::Vector2d& x, double scale) : R0(R0), x(x), scale(scale) {}
  template <typename T>
  bool operator()(const T* delta, const T* centre, const T* X, T* r) const {
    T p[3];
    to_camera(R0, delta, centre, X, p);
    if (p[2] < T(1e-6)) p[2] = T(1e-6);   // behind the camera: a large residual, not a NaN
    r[0] = (p[0] / p[2] - T(x.x())) * T(scale);
    r[1] = (p[1] / p[2] - T(x.y())) * T(scale);
    return true;
  }
  geo::Mat3 R0;
  Eigen::Vector2d x;
  double scale;
};

// The same with the point held fixed (tracking).
struct FixedPointCost {
  FixedPointCost(const geo::Mat3& R0, const geo::Vec3& X, const Eigen::Vector2d& x, double scale)
      : point(R0, x, scale), X(X) {}
  template <typename T>
  bool operator()(const T* delta, const T* centre, T* r) const {
    const T Xt[3] = {T(X.x()), T(X.y()), T(X.z())};
    return point(delta, centre, Xt, r);
  }
  PointCost point;
  geo::Vec3 X;
};

// The kinematic prior: the camera centre and orientation the arm says, with their sigmas.
struct PosePriorCost {
  PosePriorCost(const geo::Mat3& R0_cw, const geo::Pose& T_world_prior, double sigma_m, double sigma_rad)
      : E0(R0_cw * T_world_prior.linear()), c(T_world_prior.translation()), inv_m(1.0 / sigma_m),
        inv_rad(1.0 / sigma_rad) {}
  template <typename T>
  bool operator()(const T* delta, const T* centre, T* r) const {
    // exp(delta) R0 R_prior_cw^T = exp(delta) E0 with E0 = R0 R_world_prior.
    T D[9];
    ceres::AngleAxisToRotationMatrix(delta, ceres::RowMajorAdapter3x3(D));
    T M[9];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        M[3 * i + j] = D[3 * i + 0] * T(E0(0, j)) + D[3 * i + 1] * T(E0(1, j)) + D[3 * i + 2] * T(E0(2, j));
    ceres::RotationMatrixToAngleAxis(ceres::RowMajorAdapter3x3(static_cast<const T*>(M)), r);
    for (int i = 0; i < 3; ++i) {
      r[i] *= T(inv_rad);
      r[3 + i] = (centre[i] - T(c[i])) * T(inv_m);
    }
    return true;
  }
  geo::Mat3 E0;
  geo::Vec3 c;
  double inv_m, inv_rad;
};

}  // namespace pd::recon
