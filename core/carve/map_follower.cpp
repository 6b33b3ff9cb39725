#include "core/carve/map_follower.h"

namespace pd::carve {

MapFollower::MapFollower(WorkingVolume volume, double move_threshold_m)
    : volume_(volume), move_threshold_m_(move_threshold_m), carver_(volume) {}

void MapFollower::add_ray(uint32_t point, const Eigen::Vector3d& origin) {
  if (!carved_at_.contains(point)) return;   // refused when it was added
  if (!carver_.add_ray(point, origin)) ++counters_.refused;
}

void MapFollower::apply(const std::vector<recon::MapEvent>& events) {
  using K = recon::MapEventKind;
  for (const auto& e : events) {
    if (e.sequence <= last_sequence_) continue;   // already applied
    last_sequence_ = e.sequence;
    ++counters_.events;
    switch (e.kind) {
      case K::MapReset:
        carver_ = Carver(volume_);
        carved_at_.clear();
        break;
      case K::PointAdded:
        if (carver_.add_point(e.id, e.position)) {
          carved_at_[e.id] = e.position;
          for (const auto& o : e.observers) add_ray(e.id, o);
        } else {
          ++counters_.refused;
        }
        break;
      case K::KeyframeAdded:
        for (uint32_t p : e.points) add_ray(p, e.position);
        break;
      case K::ObservationAdded:
        add_ray(e.id, e.position);
        break;
      case K::PointMoved: {
        auto it = carved_at_.find(e.id);
        if (it == carved_at_.end()) break;
        if ((it->second - e.position).norm() < move_threshold_m_) {
          ++counters_.moves_below_threshold;
          break;
        }
        if (carver_.move_point(e.id, e.position)) {
          it->second = e.position;
          ++counters_.moves_applied;
        } else {
          ++counters_.refused;   // moved out of the volume: it stays where it was
        }
        break;
      }
      case K::PointRemoved:
        if (carved_at_.erase(e.id) && !carver_.remove_point(e.id)) ++counters_.refused;
        break;
      case K::PoseRefined:
        break;   // rays keep the origin they were carved from; the next observations use the new one
      case K::ObservationRemoved:
        break;   // the carver has no single-ray removal; the ray stays until its point goes
    }
  }
}

}  // namespace pd::carve
