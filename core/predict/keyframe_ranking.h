#pragma once
// Which keyframes texture the model best for a desired view (paper, section II.3, after its
// reference [14]): a distance that adds the gap between camera centres, the angle between
// principal viewing rays, and the gap between where those rays cross the plane at the mean
// scene depth in front of the desired camera. Weighted, so each term is in metres.
#include <cstddef>
#include <vector>

#include "core/geometry/pose.h"

namespace pd::predict {

struct KeyframeDistanceWeights {
  double centre = 1.0;       // per metre between camera centres
  double angle = 0.5;        // metres per radian between principal rays
  double plane_hit = 1.0;    // per metre between the rays' hits on the mean-depth plane
  double max_angle_rad = 1.4;   // a keyframe looking further away than this is never chosen
};

// Infinite for a keyframe beyond max_angle_rad or whose principal ray misses the plane.
double keyframe_distance(const geo::Pose& T_world_desired, const geo::Pose& T_world_keyframe, double mean_depth_m,
                         const KeyframeDistanceWeights& w = {});

// Indices of the (at most) n closest keyframes, closest first; never one at infinite distance.
std::vector<size_t> closest_keyframes(const geo::Pose& T_world_desired, const std::vector<geo::Pose>& keyframes,
                                      size_t n, double mean_depth_m, const KeyframeDistanceWeights& w = {});

}  // namespace pd::predict
