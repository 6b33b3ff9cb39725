#include "core/recon/map.h"

#include <algorithm>

namespace pd::recon {

const char* event_name(MapEventKind k) {
  switch (k) {
    case MapEventKind::PointAdded: return "point_added";
    case MapEventKind::PointMoved: return "point_moved";
    case MapEventKind::PointRemoved: return "point_removed";
    case MapEventKind::KeyframeAdded: return "keyframe_added";
    case MapEventKind::PoseRefined: return "pose_refined";
    case MapEventKind::ObservationAdded: return "observation_added";
    case MapEventKind::ObservationRemoved: return "observation_removed";
    case MapEventKind::MapReset: return "map_reset";
  }
  return "?";
}

const SnapshotPoint* MapSnapshot::point(PointId id) const {
  auto it = point_index.find(id);
  return it == point_index.end() ? nullptr : &points[it->second];
}

MapEvent& Map::emit(MapEventKind k, uint32_t id) {
  MapEvent e;
  e.sequence = ++sequence_;
  e.kind = k;
  e.id = id;
  pending_.push_back(std::move(e));
  return pending_.back();
}

PointId Map::add_point(const geo::Vec3& X, const Descriptor& d, std::vector<Observation> obs) {
  MapPoint p;
  p.id = next_point_++;
  p.X = X;
  p.descriptor = d;
  MapEvent& e = emit(MapEventKind::PointAdded, p.id);
  e.position = X;
  for (const auto& o : obs) {
    if (Keyframe* kf = keyframe(o.keyframe)) {
      kf->point_of[static_cast<size_t>(o.feature)] = p.id;
      e.observers.push_back(kf->T_world_camera.translation());
    }
  }
  p.observations = std::move(obs);
  points_.emplace(p.id, std::move(p));
  return next_point_ - 1;
}

void Map::move_point(PointId id, const geo::Vec3& X) {
  auto it = points_.find(id);
  if (it == points_.end()) return;
  it->second.X = X;
  emit(MapEventKind::PointMoved, id).position = X;
}

void Map::remove_point(PointId id) {
  auto it = points_.find(id);
  if (it == points_.end()) return;
  for (const auto& o : it->second.observations)
    if (Keyframe* kf = keyframe(o.keyframe)) {
      auto& slot = kf->point_of[static_cast<size_t>(o.feature)];
      if (slot == id) slot = 0;
    }
  points_.erase(it);
  emit(MapEventKind::PointRemoved, id);
}

bool Map::add_keyframe(Keyframe kf) {
  const KeyframeId id = kf.id();
  if (keyframe_index_.contains(id) || kf.point_of.size() != kf.image->features.size()) return false;
  next_keyframe_ = std::max(next_keyframe_, id + 1);
  MapEvent& e = emit(MapEventKind::KeyframeAdded, id);
  e.keyframe = id;
  e.position = kf.T_world_camera.translation();
  // Features the tracker matched to existing points: those points gain an observation.
  for (size_t i = 0; i < kf.point_of.size(); ++i) {
    const PointId p = kf.point_of[i];
    if (!p) continue;
    auto it = points_.find(p);
    if (it == points_.end()) {
      kf.point_of[i] = 0;   // removed by the mapper since the tracker matched it
      continue;
    }
    it->second.observations.push_back({id, static_cast<int>(i)});
    it->second.descriptor = kf.image->features.descriptors[i];
    e.points.push_back(p);
  }
  keyframe_index_[id] = keyframes_.size();
  keyframes_.push_back(std::move(kf));
  refresh_depth(id);
  return true;
}

bool Map::add_observation(PointId id, Observation o) {
  auto it = points_.find(id);
  Keyframe* kf = keyframe(o.keyframe);
  if (it == points_.end() || !kf || o.feature < 0 || static_cast<size_t>(o.feature) >= kf->point_of.size() ||
      kf->point_of[static_cast<size_t>(o.feature)] != 0)
    return false;
  kf->point_of[static_cast<size_t>(o.feature)] = id;
  it->second.observations.push_back(o);
  MapEvent& e = emit(MapEventKind::ObservationAdded, id);
  e.keyframe = o.keyframe;
  e.position = kf->T_world_camera.translation();
  return true;
}

void Map::remove_observation(PointId id, KeyframeId kf_id) {
  auto it = points_.find(id);
  if (it == points_.end()) return;
  auto& obs = it->second.observations;
  bool removed = false;
  for (auto o = obs.begin(); o != obs.end();) {
    if (o->keyframe == kf_id) {
      if (Keyframe* kf = keyframe(kf_id)) {
        auto& slot = kf->point_of[static_cast<size_t>(o->feature)];
        if (slot == id) slot = 0;
      }
      o = obs.erase(o);
      removed = true;
    } else {
      ++o;
    }
  }
  if (removed) emit(MapEventKind::ObservationRemoved, id).keyframe = kf_id;
}

void Map::set_keyframe_pose(KeyframeId id, const geo::Pose& T) {
  Keyframe* kf = keyframe(id);
  if (!kf) return;
  kf->T_world_camera = T;
  MapEvent& e = emit(MapEventKind::PoseRefined, id);
  e.keyframe = id;
  e.position = T.translation();
}

void Map::refresh_depth(KeyframeId id) {
  Keyframe* kf = keyframe(id);
  if (!kf) return;
  std::vector<double> depths;
  const geo::Pose T_cw = kf->T_world_camera.inverse();
  for (PointId p : kf->point_of)
    if (p)
      if (auto it = points_.find(p); it != points_.end()) depths.push_back((T_cw * it->second.X).z());
  if (depths.empty()) return;
  std::nth_element(depths.begin(), depths.begin() + static_cast<long>(depths.size() / 2), depths.end());
  kf->median_depth = depths[depths.size() / 2];
}

const Keyframe* Map::keyframe(KeyframeId id) const {
  auto it = keyframe_index_.find(id);
  return it == keyframe_index_.end() ? nullptr : &keyframes_[it->second];
}
Keyframe* Map::keyframe(KeyframeId id) {
  auto it = keyframe_index_.find(id);
  return it == keyframe_index_.end() ? nullptr : &keyframes_[it->second];
}

std::vector<MapEvent> Map::take_events() { return std::exchange(pending_, {}); }

bool Map::drop_pixels(KeyframeId id) {
  Keyframe* kf = keyframe(id);
  if (!kf || (kf->image->rgb.empty() && kf->image->grey.empty())) return false;
  auto lean = std::make_shared<KeyframeImage>(*kf->image);   // the features copied, the pixels shared
  lean->rgb.release();
  lean->grey.release();
  kf->image = std::move(lean);
  ++pixels_dropped_;
  return true;
}

std::shared_ptr<const MapSnapshot> Map::snapshot() const {
  auto s = std::make_shared<MapSnapshot>();
  s->version = sequence_;
  s->pixels_dropped = pixels_dropped_;
  s->points.reserve(points_.size());
  for (const auto& [id, p] : points_) {
    s->point_index[id] = s->points.size();
    s->points.push_back({id, p.X, p.descriptor, static_cast<uint32_t>(p.observations.size())});
  }
  s->keyframes = keyframes_;
  return s;
}

Map Map::restore(std::vector<Keyframe> keyframes, std::vector<MapPoint> points, uint64_t sequence) {
  Map m;
  m.sequence_ = sequence;
  for (auto& kf : keyframes) {
    m.next_keyframe_ = std::max(m.next_keyframe_, kf.id() + 1);
    m.keyframe_index_[kf.id()] = m.keyframes_.size();
    m.keyframes_.push_back(std::move(kf));
  }
  for (auto& p : points) {
    m.next_point_ = std::max(m.next_point_, p.id + 1);
    m.points_.emplace(p.id, std::move(p));
  }
  return m;
}

void Map::emit_reset() {
  emit(MapEventKind::MapReset, 0);
  for (const auto& kf : keyframes_) {
    MapEvent& e = emit(MapEventKind::KeyframeAdded, kf.id());
    e.keyframe = kf.id();
    e.position = kf.T_world_camera.translation();
  }
  for (const auto& [id, p] : points_) {
    MapEvent& e = emit(MapEventKind::PointAdded, id);
    e.position = p.X;
    for (const auto& o : p.observations)
      if (const Keyframe* kf = keyframe(o.keyframe)) e.observers.push_back(kf->T_world_camera.translation());
  }
}

}  // namespace pd::recon
