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
  // The master at rest: the camera stays at home (bench checks, the console's screenshot test).
  static StandardMotion hold(const geo::Pose& home);
  // The pose from which the motion aligns with the index-th letter target (the alignment task's).
  static geo::Pose letter_alignment(const mocks::LetterTarget& target, int index);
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
