#include "core/recon/mapper.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include "core/recon/triangulation.h"

namespace pd::recon {

std::vector<KeyframeId> Mapper::nearest_keyframes(const Map& map, const Keyframe& kf, int n) const {
  // Near in space and looking the same way: a camera 10 deg apart counts as ~ 0.1 m away.
  std::vector<std::pair<double, KeyframeId>> d;
  const geo::Vec3 axis = kf.T_world_camera.linear().col(2);
  for (const auto& k : map.keyframes()) {
    if (k.id() == kf.id()) continue;
    const double angle = std::acos(std::clamp(axis.dot(k.T_world_camera.linear().col(2)), -1.0, 1.0));
    d.emplace_back((k.T_world_camera.translation() - kf.T_world_camera.translation()).norm() + 0.6 * angle, k.id());
  }
  std::sort(d.begin(), d.end());
  std::vector<KeyframeId> out;
  for (size_t i = 0; i < d.size() && static_cast<int>(i) < n; ++i) out.push_back(d[i].second);
  return out;
}

int Mapper::triangulate_with(Map& map, KeyframeId a_id, KeyframeId b_id, std::vector<PointId>& created) {
  Keyframe* a = map.keyframe(a_id);
  Keyframe* b = map.keyframe(b_id);
  if (!a || !b) return 0;
  const Features& fa = a->image->features;
  const Features& fb = b->image->features;
  const double f = a->image->camera.fx;
  const geo::Mat3 E = essential_matrix(a->T_world_camera, b->T_world_camera);
  std::vector<int> free_b;
  for (size_t j = 0; j < fb.size(); ++j)
    if (!b->point_of[j]) free_b.push_back(static_cast<int>(j));
  const double max_line = config_.max_epipolar_px / f;
  int made = 0;
  std::unordered_set<int> used_b;
  std::vector<int> on_line;
  for (size_t i = 0; i < fa.size(); ++i) {
    if (a->point_of[i] || static_cast<int>(map.points().size()) >= config_.point_limit) continue;
    geo::Vec3 l = E * fa.normalized[i].homogeneous();
    const double n = l.head<2>().norm();
    if (n < 1e-15) continue;
    l /= n;
    // b's free features on the epipolar line, then the best descriptor among them.
    on_line.clear();
    for (int j : free_b) {
      const auto& xb = fb.normalized[static_cast<size_t>(j)];
      if (std::abs(l.x() * xb.x() + l.y() * xb.y() + l.z()) <= max_line) on_line.push_back(j);
    }
    const int best = best_match(fa.descriptors[i], fb, on_line, config_.max_match_bits, config_.match_ratio);
    if (best < 0 || used_b.contains(best)) continue;
    const auto tri = triangulate(a->T_world_camera, fa.normalized[i], b->T_world_camera,
                                 fb.normalized[static_cast<size_t>(best)]);
    if (!tri || tri->parallax_rad < config_.min_parallax_rad) continue;
    if (tri->error_a * f > config_.max_triangulation_px || tri->error_b * f > config_.max_triangulation_px) continue;
    if (tri->depth_a < config_.min_depth_m || tri->depth_a > config_.max_depth_m) continue;
    used_b.insert(best);
    created.push_back(map.add_point(tri->X, fa.descriptors[i], {{a_id, static_cast<int>(i)}, {b_id, best}}));
    // add_point may not move the keyframes, but keep the pointers honest.
    a = map.keyframe(a_id);
    b = map.keyframe(b_id);
    ++made;
  }
  return made;
}

int Mapper::fuse(Map& map, const std::vector<PointId>& created, const std::vector<KeyframeId>& local) {
  int fused = 0;
  std::vector<int> candidates;
  for (KeyframeId kid : local) {
    Keyframe* k = map.keyframe(kid);
    if (!k) continue;
    const Features& f = k->image->features;
    const FeatureGrid grid(f, k->image->camera.width, k->image->camera.height);
    const geo::Pose T_cw = k->T_world_camera.inverse();
    for (PointId id : created) {
      auto it = map.points().find(id);
      if (it == map.points().end()) continue;
      const MapPoint& p = it->second;
      if (std::any_of(p.observations.begin(), p.observations.end(), [&](const Observation& o) { return o.keyframe == kid; }))
        continue;
      const geo::Vec3 Xc = T_cw * p.X;
      if (Xc.z() < config_.min_depth_m) continue;
      const auto px = geo::project(k->image->camera, Xc);
      if (!px) continue;
      grid.within(*px, config_.fuse_radius_px, candidates);
      std::erase_if(candidates, [&](int j) { return k->point_of[static_cast<size_t>(j)] != 0; });
      const int j = best_match(p.descriptor, f, candidates, config_.max_match_bits, 1.0);
      if (j < 0) continue;
      fused += map.add_observation(id, {kid, j});
    }
  }
  return fused;
}

void Mapper::adjust_and_cull(Map& map, const std::vector<KeyframeId>& local, const BaConfig& config, MappingStats& stats) {
  BaProblem p;
  std::unordered_map<KeyframeId, size_t> kf_index;
  std::unordered_map<PointId, size_t> point_index;
  auto add_kf = [&](KeyframeId id, bool fixed) {
    auto [it, fresh] = kf_index.try_emplace(id, p.keyframes.size());
    if (fresh) {
      const Keyframe* k = map.keyframe(id);
      p.keyframes.push_back({id, k->T_world_camera, k->image->T_world_prior, fixed});
    }
    return it->second;
  };
  for (KeyframeId id : local)
    if (map.keyframe(id)) add_kf(id, false);
  for (KeyframeId id : local) {
    const Keyframe* k = map.keyframe(id);
    if (!k) continue;
    for (PointId pid : k->point_of)
      if (pid && !point_index.contains(pid)) {
        point_index[pid] = p.points.size();
        p.points.push_back({pid, map.points().at(pid).X});
      }
  }
  std::vector<std::pair<PointId, KeyframeId>> obs_ids;
  for (const auto& bp : p.points) {
    for (const auto& o : map.points().at(bp.id).observations) {
      const Keyframe* k = map.keyframe(o.keyframe);
      if (!k) continue;
      const size_t ki = add_kf(o.keyframe, true);
      p.observations.push_back({ki, point_index[bp.id], k->image->features.normalized[static_cast<size_t>(o.feature)]});
      obs_ids.emplace_back(bp.id, o.keyframe);
    }
  }
  if (p.observations.empty()) return;
  BaConfig ba = config;
  ba.focal_px = map.keyframe(local.front())->image->camera.fx;
  stats.ba = bundle_adjust(p, ba);

  for (const auto& k : p.keyframes)
    if (!k.fixed) {
      map.set_keyframe_pose(k.id, k.T_world_camera);
    }
  for (const auto& q : p.points)
    if ((map.points().at(q.id).X - q.X).norm() > 1e-4) map.move_point(q.id, q.X);
  // Observations the adjustment could not explain go; a point left with fewer than two goes.
  for (size_t i = 0; i < obs_ids.size(); ++i)
    if (stats.ba.error_px[i] > config_.cull_error_px) {
      map.remove_observation(obs_ids[i].first, obs_ids[i].second);
      ++stats.culled_observations;
    }
  for (const auto& q : p.points) {
    auto it = map.points().find(q.id);
    if (it == map.points().end()) continue;
    if (it->second.observations.size() < 2) {
      map.remove_point(q.id);
      ++stats.culled_points;
    }
  }
  for (KeyframeId id : local) map.refresh_depth(id);
}

MappingStats Mapper::add_keyframe(Map& map, Keyframe kf) {
  const auto t0 = std::chrono::steady_clock::now();
  MappingStats stats;
  const KeyframeId id = kf.id();
  if (!map.add_keyframe(std::move(kf))) return stats;   // its id is taken: nothing to map
  const Keyframe& k = *map.keyframe(id);
  const auto neighbours = nearest_keyframes(map, k, std::max(config_.local_keyframes - 1, config_.triangulation_neighbours));
  std::vector<PointId> created;
  for (size_t i = 0; i < neighbours.size() && static_cast<int>(i) < config_.triangulation_neighbours; ++i)
    stats.triangulated += triangulate_with(map, id, neighbours[i], created);
  std::vector<KeyframeId> local{id};
  for (size_t i = 0; i < neighbours.size() && static_cast<int>(local.size()) < config_.local_keyframes; ++i)
    local.push_back(neighbours[i]);
  stats.fused = fuse(map, created, local);
  if (map.keyframes().size() >= 2) adjust_and_cull(map, local, config_.ba, stats);
  stats.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

MappingStats Mapper::adjust_globally(Map& map, std::function<bool()> stop) {
  const auto t0 = std::chrono::steady_clock::now();
  MappingStats stats;
  std::vector<KeyframeId> all;
  for (const auto& k : map.keyframes()) all.push_back(k.id());
  if (all.size() >= 2) {
    BaConfig ba = config_.ba;
    ba.max_iterations = config_.global_iterations;
    ba.stop = std::move(stop);
    adjust_and_cull(map, all, ba, stats);
  }
  stats.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

}  // namespace pd::recon
