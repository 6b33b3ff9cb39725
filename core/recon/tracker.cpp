#include "core/recon/tracker.h"

#include <algorithm>
#include <unordered_map>

namespace pd::recon {

const char* state_name(TrackingState s) {
  switch (s) {
    case TrackingState::Bootstrapping: return "bootstrapping";
    case TrackingState::Tracking: return "tracking";
    case TrackingState::Lost: return "lost";
  }
  return "?";
}

Keyframe make_keyframe(KeyframeId id, TimePoint capture_time, const geo::CameraIntrinsics& camera, const cv::Mat& image,
                       const cv::Mat& grey, const geo::Pose& T_world_prior, const TrackResult& r, Features features) {
  auto img = std::make_shared<KeyframeImage>();
  img->id = id;
  img->capture_time = capture_time;
  img->camera = camera;
  img->rgb = image.clone();
  img->grey = grey.clone();
  img->T_world_prior = T_world_prior;
  Keyframe kf;
  kf.T_world_camera = r.T_world_camera;
  kf.point_of.assign(features.size(), 0);
  for (const auto& [feature, point] : r.matched) kf.point_of[static_cast<size_t>(feature)] = point;
  img->features = std::move(features);
  kf.image = std::move(img);
  kf.median_depth = r.scene_depth_m;
  return kf;
}

Tracker::Tracker(TrackerConfig config) : config_(std::move(config)), extractor_(config_.features) {
  config_.solver.focal_px = config_.camera.fx;
}

std::vector<Correspondence> Tracker::match(const Features& f, const FeatureGrid& grid, const MapSnapshot& map,
                                           const geo::Pose& T_world_camera, double radius,
                                           std::vector<std::pair<int, PointId>>& pairs) const {
  const geo::Pose T_cw = T_world_camera.inverse();
  // One point per feature: the closest descriptor wins.
  std::unordered_map<int, std::pair<int, size_t>> best;   // feature -> (bits, point index)
  std::vector<int> candidates;
  const double margin = 2.0;
  for (size_t i = 0; i < map.points.size(); ++i) {
    const geo::Vec3 Xc = T_cw * map.points[i].X;
    if (Xc.z() < 0.05) continue;
    const auto px = geo::project(config_.camera, Xc);
    if (!px || px->x() < -margin || px->y() < -margin || px->x() > config_.camera.width + margin ||
        px->y() > config_.camera.height + margin)
      continue;
    grid.within(*px, radius, candidates);
    int bits = 0;
    const int j = best_match(map.points[i].descriptor, f, candidates, config_.max_match_bits, config_.match_ratio, &bits);
    if (j < 0) continue;
    auto [it, fresh] = best.try_emplace(j, bits, i);
    if (!fresh && bits < it->second.first) it->second = {bits, i};
  }
  std::vector<Correspondence> c;
  pairs.clear();
  for (const auto& [feature, m] : best) {
    c.push_back({map.points[m.second].X, f.normalized[static_cast<size_t>(feature)]});
    pairs.emplace_back(feature, map.points[m.second].id);
  }
  return c;
}

std::optional<PoseEstimate> Tracker::relocalise_by_keyframe(const Features& f, const MapSnapshot& map,
                                                            const geo::Pose& near, const PosePrior& prior,
                                                            std::vector<Correspondence>& c,
                                                            std::vector<std::pair<int, PointId>>& pairs) const {
  // The keyframe nearest the kinematic pose, its features that are map points, matched to
  // this frame's by descriptor over the whole image.
  const Keyframe* nearest = nullptr;
  double best = 1e18;
  for (const auto& k : map.keyframes) {
    const double d = (k.T_world_camera.translation() - near.translation()).norm() +
                     0.3 * geo::rotation_angle(k.T_world_camera.linear(), near.linear());
    if (d < best) {
      best = d;
      nearest = &k;
    }
  }
  if (!nearest) return std::nullopt;
  std::vector<int> all(f.size());
  for (size_t i = 0; i < f.size(); ++i) all[i] = static_cast<int>(i);
  c.clear();
  pairs.clear();
  const Features& kf = nearest->image->features;
  for (size_t i = 0; i < kf.size(); ++i) {
    const PointId id = nearest->point_of[i];
    const SnapshotPoint* p = id ? map.point(id) : nullptr;
    if (!p) continue;
    const int j = best_match(kf.descriptors[i], f, all, 50, 0.8);
    if (j < 0) continue;
    c.push_back({p->X, f.normalized[static_cast<size_t>(j)]});
    pairs.emplace_back(j, id);
  }
  PoseSolverConfig wide = config_.solver;
  wide.ransac_iterations = 300;
  auto e = ransac_pose(c, prior, wide, config_.min_inliers);
  if (!e) return std::nullopt;
  return e;
}

TrackResult Tracker::track(const cv::Mat& grey, const geo::Pose& prior, const MapSnapshot& map, Features& f) {
  f = extractor_.extract(grey, config_.camera);
  TrackResult r;
  r.features = static_cast<int>(f.size());
  // The arm's pose corrected by what vision said last.
  const geo::Pose predicted = correction_ * prior;
  r.T_world_camera = predicted;
  const PosePrior kinematic{predicted, config_.prior_sigma_m, config_.prior_sigma_rad};
  std::vector<geo::Pose> keyframe_poses;
  for (const auto& k : map.keyframes) keyframe_poses.push_back(k.T_world_camera);

  if (static_cast<int>(map.points.size()) < config_.min_map_points ||
      static_cast<int>(map.keyframes.size()) < config_.bootstrap_keyframes) {
    // No map to track against yet: the kinematics are all there is. The first keyframes are
    // taken on them (the paper's certainty test needs a map); triangulation makes the map.
    state_ = TrackingState::Bootstrapping;
    r.state = state_;
    r.scene_depth_m = map.keyframes.empty() ? config_.default_depth_m : map.keyframes.back().median_depth;
    if (r.scene_depth_m <= 0) r.scene_depth_m = config_.default_depth_m;
    r.keyframe = decide_keyframe(config_.keyframes, Eigen::Matrix<double, 6, 6>::Zero(), predicted, r.scene_depth_m,
                                 keyframe_poses);
    return r;
  }

  const bool was_lost = state_ == TrackingState::Lost;
  std::vector<std::pair<int, PointId>> pairs;
  const FeatureGrid grid(f, config_.camera.width, config_.camera.height);
  auto c = match(f, grid, map, predicted, was_lost ? config_.relocalise_radius_px : config_.search_radius_px, pairs);
  r.matches = static_cast<int>(c.size());
  // The consensus pose only seeds the fine pass; its covariance would be thrown away.
  std::optional<PoseEstimate> e = ransac_pose(c, kinematic, config_.solver, config_.min_inliers, false);
  if (!e && was_lost) {
    e = relocalise_by_keyframe(f, map, predicted, kinematic, c, pairs);
    r.by_keyframe = e.has_value();
  }
  if (e) {
    // Coarse to fine: match again in a small window around the estimate, and refine.
    std::vector<std::pair<int, PointId>> fine_pairs;
    auto fine = match(f, grid, map, e->T_world_camera, config_.fine_radius_px, fine_pairs);
    if (static_cast<int>(fine.size()) >= config_.min_inliers) {
      PoseEstimate e2 = refine_pose(fine, e->T_world_camera, kinematic, config_.solver);
      if (e2.inliers >= config_.min_inliers) {
        e = std::move(e2);
        c = std::move(fine);
        pairs = std::move(fine_pairs);
        r.matches = static_cast<int>(c.size());
      }
    }
  }
  if (e && !e->covariance) {
    // The fine pass failed: the consensus pose, refined once more for its covariance.
    *e = refine_pose(c, e->T_world_camera, kinematic, config_.solver);
    if (e->inliers < config_.min_inliers) e.reset();
  }
  if (!e) {
    state_ = TrackingState::Lost;
    r.state = state_;
    r.keyframe.why = "lost";
    return r;
  }
  r.tracked = true;
  r.relocalised = was_lost;
  state_ = TrackingState::Tracking;
  r.state = state_;
  r.T_world_camera = e->T_world_camera;
  r.inliers = e->inliers;
  correction_ = e->T_world_camera * prior.inverse();
  std::vector<double> depths;
  const geo::Pose T_cw = e->T_world_camera.inverse();
  for (size_t i = 0; i < c.size(); ++i)
    if (e->inlier[i]) {
      r.matched.push_back(pairs[i]);
      depths.push_back((T_cw * c[i].X).z());
    }
  std::nth_element(depths.begin(), depths.begin() + static_cast<long>(depths.size() / 2), depths.end());
  r.scene_depth_m = depths.empty() ? config_.default_depth_m : depths[depths.size() / 2];
  r.keyframe = decide_keyframe(config_.keyframes, e->covariance, e->T_world_camera, r.scene_depth_m, keyframe_poses);
  return r;
}

}  // namespace pd::recon
