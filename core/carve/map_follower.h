#pragma once
// The carving that follows the reconstruction: the map's events applied to a Carver as they
// come (points, their rays from the keyframes that see them, moves, removals; a loaded map
// starts it afresh). Refused events (a point outside the working volume) are counted and
// skipped; they never stop the rest.
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "core/carve/carver.h"
#include "core/recon/map.h"

namespace pd::carve {

struct FollowerCounters {
  uint64_t events = 0, refused = 0;
  uint64_t moves_applied = 0, moves_below_threshold = 0;
};

class MapFollower {
 public:
  // Moves smaller than `move_threshold_m` since the carver last saw the point are not
  // applied: bundle adjustment nudges every point a little on every pass, and the surface
  // is far coarser than that.
  explicit MapFollower(WorkingVolume volume, double move_threshold_m = 0.005);
  void apply(const std::vector<recon::MapEvent>& events);
  uint64_t last_sequence() const { return last_sequence_; }
  const Carver& carver() const { return carver_; }
  const FollowerCounters& counters() const { return counters_; }

 private:
  void add_ray(uint32_t point, const Eigen::Vector3d& origin);
  void add_rays(const std::vector<uint32_t>& points, const Eigen::Vector3d& origin);
  void add_points(const std::vector<const recon::MapEvent*>& run);
  WorkingVolume volume_;
  double move_threshold_m_;
  Carver carver_;
  std::unordered_map<uint32_t, Eigen::Vector3d> carved_at_;   // points the carver holds, where it holds them
  uint64_t last_sequence_ = 0;
  FollowerCounters counters_;
};

}  // namespace pd::carve
