#pragma once
// The standard scripted operator motion: sweeps over the bench, approaches to each letter
// target with a fine alignment, and holds. Smooth (minimum-jerk) between waypoints, paced
// to stay within what the arm may do, so runs compare across versions.
#include <vector>

#include "core/geometry/pose.h"
#include "mocks/scene/synthetic_scene.h"

namespace pd::sim {

class StandardMotion {
 public:
  static StandardMotion make(const mocks::SyntheticScene& scene, const geo::Pose& home);
  // Desired camera pose at t seconds from the start; the motion repeats after length().
  geo::Pose at(double t) const;
  double length() const { return segments_.empty() ? 0.0 : segments_.back().start + segments_.back().duration; }

 private:
  struct Segment {
    double start, duration;
    geo::Pose from, to;
  };
  void move_to(const geo::Pose& to, double hold_s);
  std::vector<Segment> segments_;
};

}  // namespace pd::sim
