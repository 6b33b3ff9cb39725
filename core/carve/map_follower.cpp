#include "core/carve/map_follower.h"

#include <unordered_set>

namespace pd::carve {

MapFollower::MapFollower(WorkingVolume volume, double move_threshold_m)
    : volume_(volume), move_threshold_m_(move_threshold_m), carver_(volume) {}

void MapFollower::add_ray(uint32_t point, const Eigen::Vector3d& origin) {
  if (!carved_at_.contains(point)) return;   // refused when it was added
  if (!carver_.add_ray(point, origin)) ++counters_.refused;
}

// A keyframe's rays as one batch: one version, one surface update.
void MapFollower::add_rays(const std::vector<uint32_t>& points, const Eigen::Vector3d& origin) {
  std::vector<uint32_t> held;
  for (uint32_t p : points)
    if (carved_at_.contains(p)) held.push_back(p);   // the others were refused when added
  if (!held.empty()) counters_.refused += carver_.add_rays(origin, held).size();
}

// A run of new points goes in as one batch, then their rays.
void MapFollower::add_points(const std::vector<const recon::MapEvent*>& run) {
  std::vector<std::pair<uint32_t, Eigen::Vector3d>> batch;
  for (const auto* e : run) batch.emplace_back(e->id, e->position);
  const auto refused = carver_.add_points(batch);
  counters_.refused += refused.size();
  std::unordered_set<uint32_t> out;
  for (const auto& [id, why] : refused) out.insert(id);
  for (const auto* e : run) {
    if (out.contains(e->id)) continue;
    carved_at_[e->id] = e->position;
    for (const auto& o : e->observers) add_ray(e->id, o);
  }
}

void MapFollower::apply(const std::vector<recon::MapEvent>& events) {
  using K = recon::MapEventKind;
  std::vector<const recon::MapEvent*> run;
  for (const auto& e : events) {
    if (e.sequence <= last_sequence_) continue;   // already applied
    last_sequence_ = e.sequence;
    ++counters_.events;
    if (e.kind == K::PointAdded) {
      run.push_back(&e);
      continue;
    }
    if (!run.empty()) add_points(run);
    run.clear();
    switch (e.kind) {
      case K::MapReset:
        carver_ = Carver(volume_);
        carved_at_.clear();
        break;
      case K::PointAdded:
        break;   // batched above
      case K::KeyframeAdded:
        add_rays(e.points, e.position);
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
  if (!run.empty()) add_points(run);
}

}  // namespace pd::carve
