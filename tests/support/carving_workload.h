#pragma once
// The shared carving benchmark workload (../shared/bench/carving-workload.md): a table with
// three boxes, 40k surface points with 1 mm noise, 200 keyframes on a circle at 40 deg
// elevation, and per keyframe 100 new visible points plus 300 re-observations. Used by the
// carving tests (known surface) and tests/bench/carve_bench.
#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/carve/carver.h"

namespace pd::test {

struct Box3 {
  Eigen::Vector3d lo, hi;
};

struct CarvingEvent {
  Eigen::Vector3d camera;
  std::vector<uint32_t> new_points;   // ids into CarvingWorkload::points
  std::vector<uint32_t> rays;         // point ids this keyframe observes (new ones included)
};

struct CarvingWorkload {
  std::vector<Box3> boxes;
  std::vector<Eigen::Vector3d> points;    // the pool, noisy
  std::vector<Eigen::Vector3d> normals;   // the true surface normal of each
  std::vector<CarvingEvent> events;
  // Distance from p to the true surface (the table top and the boxes' faces).
  double distance_to_surface(const Eigen::Vector3d& p) const;
  // A keyframe's new points with their positions, as Carver::add_points takes them.
  std::vector<std::pair<uint32_t, Eigen::Vector3d>> batch(const CarvingEvent& e) const;
};

CarvingWorkload make_carving_workload(uint32_t seed, int keyframes = 200);
// The scene and the cameras' circle, with room around them.
carve::WorkingVolume carving_volume();

}  // namespace pd::test
