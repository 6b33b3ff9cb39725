#include "core/predict/keyframe_ranking.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pd::predict {

double keyframe_distance(const geo::Pose& T_wd, const geo::Pose& T_wk, double depth, const KeyframeDistanceWeights& w) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const geo::Vec3 cd = T_wd.translation(), ck = T_wk.translation();
  const geo::Vec3 zd = T_wd.linear().col(2).normalized(), zk = T_wk.linear().col(2).normalized();
  const double cos_angle = std::clamp(zd.dot(zk), -1.0, 1.0);
  const double angle = std::acos(cos_angle);
  if (angle > w.max_angle_rad) return kInf;
  // The plane n = zd at `depth` in front of the desired camera: zd . (X - cd) = depth.
  if (cos_angle < 1e-3) return kInf;
  const double s = (depth - zd.dot(ck - cd)) / cos_angle;
  if (s <= 0) return kInf;   // the keyframe is beyond the plane or looks away from it
  const geo::Vec3 hit_d = cd + depth * zd, hit_k = ck + s * zk;
  return w.centre * (cd - ck).norm() + w.angle * angle + w.plane_hit * (hit_d - hit_k).norm();
}

std::vector<size_t> closest_keyframes(const geo::Pose& T_wd, const std::vector<geo::Pose>& keyframes, size_t n,
                                      double depth, const KeyframeDistanceWeights& w) {
  std::vector<std::pair<double, size_t>> d;
  for (size_t i = 0; i < keyframes.size(); ++i) {
    const double di = keyframe_distance(T_wd, keyframes[i], depth, w);
    if (std::isfinite(di)) d.emplace_back(di, i);
  }
  const size_t k = std::min(n, d.size());
  std::partial_sort(d.begin(), d.begin() + static_cast<long>(k), d.end());
  std::vector<size_t> out;
  for (size_t i = 0; i < k; ++i) out.push_back(d[i].second);
  return out;
}

}  // namespace pd::predict
