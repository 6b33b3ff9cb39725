#pragma once
// Pinhole camera with the 5-parameter radial-tangential (Brown-Conrady / OpenCV) distortion.
#include <optional>

#include <Eigen/Core>

namespace pd::geo {

struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 520.0, fy = 520.0, cx = 319.5, cy = 239.5;
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0, k3 = 0.0;

  Eigen::Matrix3d K() const;
  // The same lens on a sensor read out at another resolution.
  CameraIntrinsics scaled_to(int w, int h) const;
  // A typical elbow camera: about 63 deg horizontal field of view, mild barrel distortion.
  static CameraIntrinsics elbow_camera(int w, int h);
};

// Normalized undistorted coordinates (x/z, y/z) to normalized distorted ones.
Eigen::Vector2d distort(const CameraIntrinsics& c, const Eigen::Vector2d& xu);
// The inverse, by fixed-point iteration (converges for the mild distortion of real lenses).
Eigen::Vector2d undistort(const CameraIntrinsics& c, const Eigen::Vector2d& xd);
// A point in camera coordinates to a (distorted) pixel; empty behind the camera.
std::optional<Eigen::Vector2d> project(const CameraIntrinsics& c, const Eigen::Vector3d& X);
// A pixel to the normalized undistorted coordinates of its ray.
Eigen::Vector2d pixel_to_normalized(const CameraIntrinsics& c, const Eigen::Vector2d& px);

}  // namespace pd::geo
