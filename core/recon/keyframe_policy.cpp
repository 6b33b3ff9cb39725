#include "core/recon/keyframe_policy.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/recon/pose_solver.h"

namespace pd::recon {

KeyframeDecision decide_keyframe(const KeyframePolicy& policy, const std::optional<Eigen::Matrix<double, 6, 6>>& covariance,
                                 const geo::Pose& T_world_camera, double scene_depth_m,
                                 std::span<const geo::Pose> keyframes) {
  KeyframeDecision d;
  const double depth = std::max(scene_depth_m, 1e-3);
  if (covariance) {
    std::tie(d.position_95_m, d.rotation_95_rad) = confidence_95(*covariance);
    const double max_m = policy.max_position_95_fraction * depth;
    d.certain = d.position_95_m <= max_m && d.rotation_95_rad <= policy.max_rotation_95_rad;
    if (!d.certain)
      d.why = fmt::format("uncertain: 95% bounds {:.1f} mm (of {:.1f}), {:.2f} deg (of {:.2f})", d.position_95_m * 1e3,
                          max_m * 1e3, d.rotation_95_rad * 180 / 3.14159265358979,
                          policy.max_rotation_95_rad * 180 / 3.14159265358979);
  } else {
    d.position_95_m = d.rotation_95_rad = std::numeric_limits<double>::infinity();
    d.why = "uncertain: vision does not determine the pose";
  }
  // The most similar keyframe: the one whose larger normalized difference is smallest.
  const geo::Vec3 axis = T_world_camera.linear().col(2);
  double best = std::numeric_limits<double>::infinity();
  d.nearest_distance_fraction = d.nearest_angle_rad = std::numeric_limits<double>::infinity();
  for (const auto& k : keyframes) {
    const double dist = (k.translation() - T_world_camera.translation()).norm() / depth;
    const double angle = std::acos(std::clamp(axis.dot(k.linear().col(2)), -1.0, 1.0));
    const double score = std::max(dist / policy.min_distance_fraction, angle / policy.min_angle_rad);
    if (score < best) {
      best = score;
      d.nearest_distance_fraction = dist;
      d.nearest_angle_rad = angle;
    }
  }
  d.novel = best >= 1.0;
  if (!d.novel && d.why.empty())
    d.why = fmt::format("not novel: a keyframe {:.0f}% of the depth away, {:.1f} deg apart",
                        d.nearest_distance_fraction * 100, d.nearest_angle_rad * 180 / 3.14159265358979);
  return d;
}

}  // namespace pd::recon
