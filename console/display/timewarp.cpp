#include "console/display/timewarp.h"

namespace pd::display {

Eigen::Matrix3d timewarp_homography(const geo::CameraIntrinsics& camera, const geo::Pose& T_world_rendered,
                                    const geo::Pose& T_world_shown, double plane_depth) {
  // X_rendered = R X_shown + t; on the plane n.X_shown = d, so X_rendered = (R + t n^T / d) X_shown.
  const geo::Pose T_rendered_shown = T_world_rendered.inverse() * T_world_shown;
  const Eigen::Vector3d n(0, 0, 1);
  const Eigen::Matrix3d K = camera.K();
  const Eigen::Matrix3d H =
      K * (T_rendered_shown.linear() + T_rendered_shown.translation() * n.transpose() / plane_depth) * K.inverse();
  return H / H(2, 2);
}

}  // namespace pd::display
