#include "core/site/model_sync.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_set>

#include <fmt/format.h>

#include "core/link/codec.h"
#include "core/link/frame_codec.h"

namespace pd::site {

VertexTriple canonical_facet(VertexTriple t) {
  const auto m = std::min_element(t.begin(), t.end());
  std::rotate(t.begin(), m, t.end());
  return t;
}

namespace {

void add_xyz(google::protobuf::RepeatedField<float>* out, const Eigen::Vector3f& v) {
  out->Add(v.x());
  out->Add(v.y());
  out->Add(v.z());
}

// What the replica refuses is never sent: it would refuse the whole update, and every
// snapshot after it.
bool sendable(const Eigen::Vector3f& x) { return x.allFinite(); }

// Points (or mesh vertices) new or moved by more than `threshold` since sent, within
// `budget` entries (the rest wait for the next update), and those gone.
bool diff_points(const std::vector<std::pair<uint32_t, geo::Vec3>>& now, double threshold,
                 std::unordered_map<uint32_t, Eigen::Vector3f>& sent, google::protobuf::RepeatedField<uint32_t>* ids,
                 google::protobuf::RepeatedField<float>* xyz, google::protobuf::RepeatedField<uint32_t>* removed,
                 size_t& budget) {
  bool held_back = false;
  std::unordered_set<uint32_t> seen;
  seen.reserve(now.size());
  for (const auto& [id, X] : now) {
    const Eigen::Vector3f x = X.cast<float>();
    if (!sendable(x)) continue;
    seen.insert(id);
    auto it = sent.find(id);
    if (it != sent.end() && (it->second - x).norm() <= threshold) continue;
    if (budget == 0) {
      held_back = true;
      continue;
    }
    --budget;
    ids->Add(id);
    add_xyz(xyz, x);
    sent[id] = x;
  }
  for (auto it = sent.begin(); it != sent.end();) {
    if (seen.contains(it->first)) {
      ++it;
      continue;
    }
    removed->Add(it->first);
    it = sent.erase(it);
  }
  return held_back;
}

}  // namespace

void ModelPublisher::reset() {
  snapshot_due_ = true;
  diffed_ = UINT64_MAX;
}

std::optional<link::msg::ModelUpdate> ModelPublisher::update(const ModelContent& now) {
  if (!pending() && now.version == diffed_) return std::nullopt;
  const bool snapshot = snapshot_due_;
  if (snapshot) {
    points_.clear();
    keyframes_.clear();
    mesh_vertices_.clear();
    facets_.clear();
  }
  link::msg::ModelUpdate u;
  u.set_snapshot(snapshot);
  u.set_base_version(version_);
  // Points and mesh entries are 12-16 bytes each: what stays under the bound goes now, the
  // rest in the next updates (a large map's snapshot arrives in parts, never over the
  // link's message bound).
  size_t budget = config_.max_update_bytes / 16;
  held_back_ = diff_points(now.points, config_.point_move_m, points_, u.mutable_point_ids(), u.mutable_point_xyz(),
                           u.mutable_points_removed(), budget);

  int images = 0;
  std::set<uint32_t> keyframes_seen;
  for (const auto& k : now.keyframes) {
    if (!link::is_rigid_pose(link::to_msg(k.T_world_camera)) || !link::is_plausible_camera(k.camera)) continue;
    keyframes_seen.insert(k.id);
    auto it = keyframes_.find(k.id);
    if (it == keyframes_.end()) {
      if (images >= config_.keyframes_per_update) {
        held_back_ = true;
        continue;
      }
      auto* f = u.add_keyframes_added();
      f->set_sequence(k.id);
      f->set_capture_time_ns(link::to_ns(k.capture_time));
      *f->mutable_camera_pose() = link::to_msg(k.T_world_camera);
      *f->mutable_intrinsics() = link::to_msg(k.camera);
      cv::Mat rgb = k.rgb;
      std::optional<std::string> fetch_failed;
      if (rgb.empty() && now.fetch) {
        auto got = now.fetch(k.id);
        if (got)
          rgb = std::move(*got);
        else
          fetch_failed = got.error();
      }
      const bool packed = rgb.type() == CV_8UC3 && rgb.isContinuous() && rgb.cols == k.camera.width &&
                          rgb.rows == k.camera.height;
      auto px = packed ? link::set_frame_pixels(*f, {rgb.data, rgb.total() * 3}, rgb.cols, rgb.rows, config_.jpeg_quality)
                       : std::unexpected(std::string("not a packed RGB image of the camera's size"));
      if (!px) {
        // Not sent, and not marked sent: it is tried again with the next change.
        if (fetch_failed) {
          ++counters_.fetch_errors;
          counters_.last_fetch_error = fmt::format("keyframe {}: {}", k.id, *fetch_failed);
        } else {
          ++counters_.encode_errors;
        }
        u.mutable_keyframes_added()->RemoveLast();
        keyframes_seen.erase(k.id);
        continue;
      }
      keyframes_[k.id] = k.T_world_camera;
      ++images;
      ++counters_.keyframes_sent;
      continue;
    }
    if (it->second.matrix() == k.T_world_camera.matrix()) continue;
    const geo::Pose d = it->second.inverse() * k.T_world_camera;
    if (d.translation().norm() <= config_.pose_move_m && Eigen::AngleAxisd(d.linear()).angle() <= config_.pose_turn_rad)
      continue;
    auto* m = u.add_keyframes_moved();
    m->set_id(k.id);
    *m->mutable_pose() = link::to_msg(k.T_world_camera);
    it->second = k.T_world_camera;
  }
  for (auto it = keyframes_.begin(); it != keyframes_.end();) {
    if (keyframes_seen.contains(it->first)) {
      ++it;
      continue;
    }
    u.add_keyframes_removed(it->first);
    it = keyframes_.erase(it);
  }

  // The mesh exactly as carved: any vertex move is sent, or a facet would not join its neighbours.
  held_back_ |= diff_points(now.mesh_vertices, 0.0, mesh_vertices_, u.mutable_mesh_vertex_ids(),
                            u.mutable_mesh_vertex_xyz(), u.mutable_mesh_vertices_removed(), budget);
  // Facets on vertices the console has (or gets in this update); the others wait for theirs.
  FacetSet facets;
  facets.reserve(now.facets.size());
  for (const auto& t : now.facets)
    if (mesh_vertices_.contains(t[0]) && mesh_vertices_.contains(t[1]) && mesh_vertices_.contains(t[2]))
      facets.insert(canonical_facet(t));
  for (auto it = facets_.begin(); it != facets_.end();) {
    if (facets.contains(*it)) {
      ++it;
      continue;
    }
    u.mutable_facets_removed()->Add(it->begin(), it->end());
    it = facets_.erase(it);
  }
  for (const auto& t : facets) {
    if (facets_.contains(t)) continue;
    if (budget == 0) {
      held_back_ = true;
      continue;
    }
    --budget;
    u.mutable_facets_added()->Add(t.begin(), t.end());
    facets_.insert(t);
  }

  diffed_ = now.version;
  const bool empty = u.point_ids_size() == 0 && u.points_removed_size() == 0 && u.keyframes_added_size() == 0 &&
                     u.keyframes_moved_size() == 0 && u.keyframes_removed_size() == 0 &&
                     u.mesh_vertex_ids_size() == 0 && u.mesh_vertices_removed_size() == 0 &&
                     u.facets_added_size() == 0 && u.facets_removed_size() == 0;
  if (empty && !snapshot) return std::nullopt;
  u.set_version(++version_);
  snapshot_due_ = false;
  ++counters_.updates;
  if (snapshot) ++counters_.snapshots;
  return u;
}

void ModelReplica::clear() {
  synced_ = false;
  version_ = 0;
  state_ = {};
  model_.reset();
}

std::expected<void, std::string> ModelReplica::apply(const link::msg::ModelUpdate& u) {
  if (!u.snapshot()) {
    if (!synced_) {
      ++counters_.ignored;
      return std::unexpected(fmt::format("model update {}: waiting for a snapshot", u.version()));
    }
    if (u.base_version() != version_) {
      synced_ = false;
      ++counters_.refused;
      return std::unexpected(
          fmt::format("model update {} -> {} does not follow version {}: a gap", u.base_version(), u.version(), version_));
    }
  }
  auto refuse = [&](std::string why) -> std::expected<void, std::string> {
    synced_ = false;
    ++counters_.refused;
    return std::unexpected(fmt::format("model update {}: {}", u.version(), why));
  };
  if (u.point_xyz_size() != 3 * u.point_ids_size())
    return refuse(fmt::format("{} coordinates for {} points", u.point_xyz_size(), u.point_ids_size()));
  if (u.mesh_vertex_xyz_size() != 3 * u.mesh_vertex_ids_size())
    return refuse(fmt::format("{} coordinates for {} mesh vertices", u.mesh_vertex_xyz_size(), u.mesh_vertex_ids_size()));
  if (u.facets_added_size() % 3 || u.facets_removed_size() % 3) return refuse("facet ids not in threes");
  // Images are decoded before anything is applied: bound what one update may make us hold.
  if (u.keyframes_added_size() > kMaxKeyframesPerUpdate)
    return refuse(fmt::format("{} keyframes in one update (at most {})", u.keyframes_added_size(), kMaxKeyframesPerUpdate));
  uint64_t pixels_in = 0;
  for (const auto& f : u.keyframes_added()) pixels_in += uint64_t{f.intrinsics().width()} * f.intrinsics().height();
  if (pixels_in > kMaxPixelsPerUpdate)
    return refuse(fmt::format("keyframe images of {} pixels in one update (at most {})", pixels_in, kMaxPixelsPerUpdate));
  for (float v : u.point_xyz())
    if (!std::isfinite(v)) return refuse("a point is not finite");
  for (float v : u.mesh_vertex_xyz())
    if (!std::isfinite(v)) return refuse("a mesh vertex is not finite");

  // Checked whole against the state before any of it is applied: a refused update changes
  // nothing. (Applying to a copy would cost a copy of the whole model per update.)
  const bool snap = u.snapshot();
  const State empty;
  const State& base = snap ? empty : state_;
  std::unordered_set<uint32_t> seen;
  for (uint32_t id : u.points_removed())
    if (!snap && (!base.points.contains(id) || !seen.insert(id).second))
      return refuse(fmt::format("removes point {}, which it does not have", id));

  std::vector<uint8_t> pixels;
  std::vector<std::pair<uint32_t, Keyframe>> added;
  std::set<uint32_t> keyframes_after;
  for (const auto& [id, k] : base.keyframes) keyframes_after.insert(id);
  for (const auto& f : u.keyframes_added()) {
    const geo::CameraIntrinsics k = link::from_msg(f.intrinsics());
    if (!link::is_plausible_camera(k)) return refuse(fmt::format("keyframe {}: implausible intrinsics", f.sequence()));
    if (!f.has_camera_pose() || !link::is_rigid_pose(f.camera_pose()))
      return refuse(fmt::format("keyframe {}: pose is not a finite rigid pose", f.sequence()));
    if (auto px = link::frame_pixels(f, pixels); !px) return refuse(fmt::format("keyframe {}: {}", f.sequence(), px.error()));
    Keyframe kf;
    kf.capture_time = link::from_ns(f.capture_time_ns());
    kf.view.id = f.sequence();
    kf.view.intrinsics = k;
    kf.view.T_world_camera = link::from_msg(f.camera_pose());
    kf.view.rgb.create(k.height, k.width, CV_8UC3);
    std::memcpy(kf.view.rgb.data, pixels.data(), pixels.size());
    added.emplace_back(f.sequence(), std::move(kf));
    keyframes_after.insert(f.sequence());
  }
  for (const auto& m : u.keyframes_moved()) {
    if (!keyframes_after.contains(m.id())) return refuse(fmt::format("moves keyframe {}, which it does not have", m.id()));
    if (!link::is_rigid_pose(m.pose())) return refuse(fmt::format("keyframe {}: pose is not a finite rigid pose", m.id()));
  }
  for (uint32_t id : u.keyframes_removed())
    if (!keyframes_after.erase(id)) return refuse(fmt::format("removes keyframe {}, which it does not have", id));

  // The mesh: every facet removed is there, every facet kept or added has its vertices.
  seen.clear();
  for (uint32_t id : u.mesh_vertices_removed())
    if (!snap && (!base.mesh_vertices.contains(id) || !seen.insert(id).second))
      return refuse(fmt::format("removes mesh vertex {}, which it does not have", id));
  std::unordered_set<uint32_t> vertices_added(u.mesh_vertex_ids().begin(), u.mesh_vertex_ids().end());
  auto vertex_after = [&](uint32_t id) {
    return vertices_added.contains(id) || (base.mesh_vertices.contains(id) && !seen.contains(id));
  };
  std::unordered_map<uint32_t, uint32_t> released;   // per vertex removed: facets removed on it
  FacetSet facets_removed;
  for (int i = 0; i < u.facets_removed_size(); i += 3) {
    const VertexTriple t = canonical_facet({u.facets_removed(i), u.facets_removed(i + 1), u.facets_removed(i + 2)});
    if (snap) continue;
    if (!base.facets.contains(t) || !facets_removed.insert(t).second)
      return refuse(fmt::format("removes facet {} {} {}, which it does not have", t[0], t[1], t[2]));
    for (uint32_t id : t)
      if (seen.contains(id)) ++released[id];
  }
  for (int i = 0; i < u.facets_added_size(); i += 3)
    for (int j = 0; j < 3; ++j)
      if (!vertex_after(u.facets_added(i + j)))
        return refuse(fmt::format("facet {} {} {} has no vertex {}", u.facets_added(i), u.facets_added(i + 1),
                                  u.facets_added(i + 2), u.facets_added(i + j)));
  for (uint32_t id : seen) {
    if (vertices_added.contains(id)) continue;   // removed and given again: moved
    const auto use = base.vertex_use.find(id);
    if (use != base.vertex_use.end() && use->second > released[id])
      return refuse(fmt::format("removes mesh vertex {} under {} facets it keeps", id, use->second - released[id]));
  }

  // All of it holds: apply.
  if (snap) state_ = {};
  State& next = state_;
  for (uint32_t id : u.points_removed()) next.points.erase(id);
  for (int i = 0; i < u.point_ids_size(); ++i)
    next.points[u.point_ids(i)] = {u.point_xyz(3 * i), u.point_xyz(3 * i + 1), u.point_xyz(3 * i + 2)};
  for (auto& [id, kf] : added) next.keyframes[id] = std::move(kf);
  for (const auto& m : u.keyframes_moved()) next.keyframes[m.id()].view.T_world_camera = link::from_msg(m.pose());
  for (uint32_t id : u.keyframes_removed()) next.keyframes.erase(id);
  for (uint32_t id : u.mesh_vertices_removed()) next.mesh_vertices.erase(id);
  for (int i = 0; i < u.mesh_vertex_ids_size(); ++i)
    next.mesh_vertices[u.mesh_vertex_ids(i)] = {u.mesh_vertex_xyz(3 * i), u.mesh_vertex_xyz(3 * i + 1),
                                                u.mesh_vertex_xyz(3 * i + 2)};
  for (const auto& t : facets_removed) {
    next.facets.erase(t);
    for (uint32_t id : t)
      if (--next.vertex_use[id] == 0) next.vertex_use.erase(id);
  }
  for (int i = 0; i < u.facets_added_size(); i += 3)
    if (next.facets.insert(canonical_facet({u.facets_added(i), u.facets_added(i + 1), u.facets_added(i + 2)})).second)
      for (int j = 0; j < 3; ++j) ++next.vertex_use[u.facets_added(i + j)];

  const bool mesh_changed = u.snapshot() || u.mesh_vertex_ids_size() || u.mesh_vertices_removed_size() ||
                            u.facets_added_size() || u.facets_removed_size();
  const bool keyframes_changed =
      u.snapshot() || u.keyframes_added_size() || u.keyframes_moved_size() || u.keyframes_removed_size();
  version_ = u.version();
  synced_ = true;
  ++counters_.updates;
  if (u.snapshot()) ++counters_.snapshots;
  rebuild(mesh_changed, keyframes_changed);
  return {};
}

void ModelReplica::rebuild(bool mesh_changed, bool keyframes_changed) {
  auto m = std::make_shared<predict::SceneModel>();
  m->version = version_;
  m->points.reserve(state_.points.size());
  for (const auto& [id, X] : state_.points) m->points.push_back(X.cast<double>());
  const predict::SceneModel* old = model_.get();
  if (mesh_changed || !old) {
    m->mesh_version = ++mesh_serial_;
    std::unordered_map<uint32_t, uint32_t> index;
    index.reserve(state_.mesh_vertices.size());
    m->mesh_vertices.reserve(state_.mesh_vertices.size());
    for (const auto& [id, v] : state_.mesh_vertices) {
      index[id] = static_cast<uint32_t>(m->mesh_vertices.size());
      m->mesh_vertices.push_back(v);
    }
    m->mesh_triangles.reserve(state_.facets.size());
    for (const auto& t : state_.facets) {
      const auto a = index.find(t[0]), b = index.find(t[1]), c = index.find(t[2]);
      if (a != index.end() && b != index.end() && c != index.end())   // always, as apply() checked
        m->mesh_triangles.push_back({a->second, b->second, c->second});
    }
  } else {
    m->mesh_version = old->mesh_version;
    m->mesh_vertices = old->mesh_vertices;
    m->mesh_triangles = old->mesh_triangles;
  }
  if (keyframes_changed || !old) {
    m->keyframes_version = ++keyframes_serial_;
    for (const auto& [id, k] : state_.keyframes) {
      m->keyframes.push_back(k.view);
      m->keyframe_capture_times.push_back(k.capture_time);
    }
  } else {
    m->keyframes_version = old->keyframes_version;
    m->keyframes = old->keyframes;
    m->keyframe_capture_times = old->keyframe_capture_times;
  }
  model_ = std::move(m);
}

}  // namespace pd::site
