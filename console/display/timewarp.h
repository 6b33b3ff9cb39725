#pragma once
// The late latch's correction (VR timewarp): a view rendered for one pose, shown for a pose
// sampled later, is re-projected through the plane at the scene's mean depth. For the
// milliseconds between the two samples the pose moves little, so one homography is a close
// and cheap stand-in for rendering again; the lens's distortion is left out for the same reason.
#include <Eigen/Core>

#include "core/geometry/camera_model.h"
#include "core/geometry/pose.h"

namespace pd::display {

// Maps a pixel of the view shown at T_world_shown (homogeneous, pixel centres at integers)
// to the pixel of the view rendered at T_world_rendered that sees the same point of the
// fronto-parallel plane `plane_depth` metres in front of the shown camera.
Eigen::Matrix3d timewarp_homography(const geo::CameraIntrinsics& camera, const geo::Pose& T_world_rendered,
                                    const geo::Pose& T_world_shown, double plane_depth);

}  // namespace pd::display
