#include "core/site/remote_model.h"

#include <chrono>

namespace pd::site {

RemoteModel::RemoteModel(RemoteModelConfig config) : recon_(config.recon), carving_(config.volume) {}

recon::TrackResult RemoteModel::process(const cv::Mat& image, TimePoint capture_time, const geo::Pose& T_world_prior) {
  auto r = recon_.process(image, capture_time, T_world_prior);
  follow();
  return r;
}

std::optional<double> RemoteModel::follow() {
  auto events = recon_.events_since(carving_.last_sequence());
  // None: the log no longer reaches back that far (a quarter of a million events behind,
  // which the camera thread, following every frame, never is).
  if (!events || events->empty()) return std::nullopt;
  const auto t0 = std::chrono::steady_clock::now();
  carving_.apply(*events);
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::shared_ptr<const ModelContent> RemoteModel::content() {
  auto snap = recon_.snapshot();
  const uint64_t mesh_version = carving_.carver().version();
  // A snapshot whose keyframes lost their pixels says the same, but the old content would
  // keep those pixels alive: it is rebuilt (under the same version: nothing to send).
  const bool same = content_ && snap->version == map_version_ && mesh_version == mesh_version_;
  if (same && snap->pixels_dropped == pixels_dropped_) return content_;
  auto c = std::make_shared<ModelContent>();
  c->version = same ? content_->version : ++content_version_;
  c->fetch = image_source_;
  c->points.reserve(snap->points.size());
  for (const auto& p : snap->points) c->points.emplace_back(p.id, p.X);
  for (const auto& k : snap->keyframes)
    c->keyframes.push_back({k.id(), k.image->capture_time, k.image->camera, k.T_world_camera, k.image->rgb});
  if (mesh_version == mesh_version_ && content_) {
    c->mesh_vertices = content_->mesh_vertices;
    c->facets = content_->facets;
  } else {
    const carve::Mesh mesh = carving_.carver().mesh();
    c->mesh_vertices.reserve(mesh.vertices.size());
    for (size_t i = 0; i < mesh.vertices.size(); ++i) c->mesh_vertices.emplace_back(mesh.point_ids[i], mesh.vertices[i]);
    c->facets.reserve(mesh.triangles.size());
    for (const auto& t : mesh.triangles) c->facets.push_back({mesh.point_ids[t[0]], mesh.point_ids[t[1]], mesh.point_ids[t[2]]});
  }
  map_version_ = snap->version;
  mesh_version_ = mesh_version;
  pixels_dropped_ = snap->pixels_dropped;
  content_ = std::move(c);
  return content_;
}

std::expected<void, std::string> RemoteModel::load(const std::string& path, const recon::KeyframeImages* images) {
  if (auto r = recon_.load(path, images); !r) return r;
  follow();   // the load's reset event: the carving starts again from the loaded map
  return {};
}

}  // namespace pd::site
