#pragma once
// Plane-warp prediction (paper, section II.1): the newest delayed frame, taken from pose
// T_world_src, transferred through a scene plane into the view from the desired pose.
// Lens distortion is honoured on both sides: output pixels are undistorted, sent through
// the plane homography, and distorted into the source image.
#include <expected>
#include <string>

#include <opencv2/core.hpp>

#include "core/geometry/camera_model.h"
#include "core/geometry/pose.h"
#include "core/predict/scene_plane.h"

namespace pd::predict {

// The homography taking normalized (undistorted) coordinates of the destination camera to
// those of the source camera, for points on `plane`.
Eigen::Matrix3d plane_homography(const geo::Pose& T_world_src, const geo::Pose& T_world_dst, const Plane& plane);

// One warp at a time per object (it keeps its working buffers); it runs its bands in parallel.
class PlaneWarp {
 public:
  // The output view's intrinsics; the exact map is computed every `grid_step` pixels and
  // interpolated between (it is smooth: a homography composed with the lens polynomial).
  explicit PlaneWarp(const geo::CameraIntrinsics& dst, int grid_step = 16);

  // Warps `src` (CV_8UC3 or CV_8UC1, taken with `src_camera`) through normalized-coordinate
  // homography H (dst -> src) into `out`. Pixels that see no part of the source are black.
  // Fails, touching nothing, when the image does not match its camera or has another type.
  std::expected<void, std::string> warp(const cv::Mat& src, const geo::CameraIntrinsics& src_camera,
                                        const Eigen::Matrix3d& H, cv::Mat& out);

  // Convenience: the whole prediction from poses and a plane.
  std::expected<void, std::string> warp(const cv::Mat& src, const geo::CameraIntrinsics& src_camera,
                                        const geo::Pose& T_world_src, const geo::Pose& T_world_dst, const Plane& plane,
                                        cv::Mat& out);

  const geo::CameraIntrinsics& destination() const { return dst_; }

 private:
  geo::CameraIntrinsics dst_;
  int step_;
  int grid_w_, grid_h_;
  std::vector<double> grid_u_, grid_v_;            // undistorted rays of the grid nodes
  std::vector<double> grid_x_, grid_y_;            // source pixel of each grid node
  static constexpr int kBandRows = 32;
  std::vector<float> up_x_, up_y_;                 // grid rows upsampled to every column
  struct BandBuffers {
    explicit BandBuffers(int width);
    cv::Mat map_x, map_y;                            // one band of the map, source pixels
  };
  void warp_band(const cv::Mat& src, int y_begin, int y_end, BandBuffers& buffers, cv::Mat& out) const;
};

}  // namespace pd::predict
