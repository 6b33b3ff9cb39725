#include "core/predict/view_pipeline.h"

#include <algorithm>
#include <chrono>

#include "core/predict/keyframe_ranking.h"
#include "core/predict/point_surface.h"

namespace pd::predict {
namespace {

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

const cv::Mat& Views::shown_rgb(const ReceivedFrame& newest) const {
  switch (shown) {
    case Mode::Model: return model;
    case Mode::Structure: return structure;
    case Mode::Plane: return plane.rgb;
    case Mode::Delayed: break;
  }
  return newest.rgb;
}

ViewPipeline::ViewPipeline(ViewPipelineConfig config, const geo::CameraIntrinsics& display)
    : config_(config), predictor_(config.predictor, display), selector_(config.selector) {}

std::expected<std::unique_ptr<ViewPipeline>, std::string> ViewPipeline::create(const geo::CameraIntrinsics& display,
                                                                               ViewPipelineConfig config) {
  std::unique_ptr<ViewPipeline> p(new ViewPipeline(config, display));
  // Structure: the newest frame through the surface (one texture slot, new every frame).
  ModelRenderConfig structure_config;
  structure_config.texture_slots = 1;
  auto s = ModelRenderer::create(display, structure_config);
  if (!s) return std::unexpected("structure view: " + s.error());
  auto m = ModelRenderer::create(display);
  if (!m) return std::unexpected("model view: " + m.error());
  p->structure_view_ = std::move(*s);
  p->model_view_ = std::move(*m);
  return p;
}

void ViewPipeline::note_frames(const std::vector<std::pair<TimePoint, geo::Pose>>& frames) {
  for (const auto& f : frames) {
    if (!received_.empty() && received_.back().first >= f.first) continue;   // kept in capture order
    received_.push_back(f);
    if (received_.size() > 4096) received_.pop_front();
  }
}

void ViewPipeline::follow_keyframes(const SceneModel& model) {
  if (model.keyframes_version == keyframes_seen_) return;
  keyframes_seen_ = model.keyframes_version;
  geo::Vec3 dt = geo::Vec3::Zero(), dr = geo::Vec3::Zero();
  int n = 0;
  for (size_t i = 0; i < model.keyframes.size(); ++i) {
    const TimePoint t = model.keyframe_capture_times[i];
    const auto it = std::lower_bound(received_.begin(), received_.end(), t,
                                     [](const auto& e, TimePoint x) { return e.first < x; });
    if (it == received_.end() || it->first != t) continue;
    const geo::Pose d = it->second.inverse() * model.keyframes[i].T_world_camera;
    dt += d.translation();
    dr += geo::log_rotation(d.linear());
    ++n;
  }
  // The mean offset (small: millimetres and tenths of a degree), once a few keyframes say.
  if (n >= 3) {
    T_link_map_ = geo::Pose::Identity();
    T_link_map_.linear() = geo::exp_rotation(dr / n);
    T_link_map_.translation() = dt / n;
  }
}

std::expected<void, std::string> ViewPipeline::render(const ReceivedFrame& newest, const geo::Pose& desired,
                                                      const SceneModel* model, Views& out) {
  note_frames({{newest.capture_time, newest.T_world_camera}});
  auto t = std::chrono::steady_clock::now();
  out.plane = predictor_.predict(newest, desired);
  out.plane_ms = ms_since(t);
  out.structure.release();
  out.model.release();
  out.structure_ms = out.model_ms = -1;
  out.offer = {};
  out.offer.plane = out.plane.mode == Mode::Plane;

  if (model) {
    follow_keyframes(*model);
    // Pixels a view does not texture show the plane warp.
    auto composite = [&](cv::Mat& view, const cv::Mat& covered) {
      cv::Mat filled = out.plane.rgb.clone();
      view.copyTo(filled, covered);
      view = filled;
    };
    // An id above any the reconstruction gives: the newest frame textures the views too, in
    // the map's convention like the mesh.
    const ModelKeyframe newest_kf{0x80000000u | newest.sequence, newest.rgb, newest.intrinsics,
                                  newest.T_world_camera * T_link_map_};
    const bool carved = model->mesh_triangles.size() >= config_.selector.min_facets;
    if (carved && model->mesh_version != uploaded_mesh_) {
      if (auto e = structure_view_->set_mesh(model->mesh_vertices, model->mesh_triangles); !e) return e;
      if (auto e = model_view_->set_mesh(model->mesh_vertices, model->mesh_triangles); !e) return e;
      uploaded_mesh_ = model->mesh_version;
    }
    if (carved) {
      out.offer.mesh_facets = model->mesh_triangles.size();
      // Only keyframes taken no later than the newest frame: the model never shows what the
      // operator has not seen arrive.
      std::vector<geo::Pose> poses;
      std::vector<size_t> known;
      for (size_t i = 0; i < model->keyframes.size(); ++i)
        if (model->keyframe_capture_times[i] <= newest.capture_time) {
          poses.push_back(model->keyframes[i].T_world_camera);
          known.push_back(i);
        }
      // The newest frame is a candidate too: it is often the closest of all, and then it
      // dominates the blend.
      poses.push_back(newest_kf.T_world_camera);
      std::vector<const ModelKeyframe*> chosen;
      for (size_t i : closest_keyframes(desired * T_link_map_, poses, static_cast<size_t>(config_.model_keyframes),
                                        config_.predictor.default_plane_depth))
        chosen.push_back(i < known.size() ? &model->keyframes[known[i]] : &newest_kf);
      out.offer.keyframes_near = chosen.size() - std::count(chosen.begin(), chosen.end(), &newest_kf);
      t = std::chrono::steady_clock::now();
      auto mv = model_view_->render(desired * T_link_map_, chosen, out.model, &model_covered_);
      if (!mv) return std::unexpected("model view: " + mv.error());
      out.offer.model_coverage = mv->coverage;
      composite(out.model, model_covered_);
      out.model_ms = ms_since(t);
    }
    // Structure: through the carved mesh, or before there is one, through the map points the
    // newest frame sees, triangulated in its image. Where the model view covers enough to
    // stay up, a display has no use for it.
    const bool model_enough = out.offer.model_coverage >= config_.selector.keep_coverage &&
                              out.offer.keyframes_near >= config_.selector.min_keyframes;
    t = std::chrono::steady_clock::now();
    const bool structure_forced = config_.selector.forced == Mode::Structure;
    bool surface = carved && (config_.render_all || !model_enough || structure_forced);
    if (!carved && !model->points.empty()) {
      const auto ps = triangulate_in_view(model->points, newest_kf.T_world_camera, newest.intrinsics);
      out.offer.mesh_facets = ps.triangles.size();
      surface = !ps.triangles.empty();
      if (surface) {
        if (auto e = structure_view_->set_mesh(ps.vertices, ps.triangles); !e) return e;
        uploaded_mesh_ = 0;   // the structure view no longer holds the carved mesh
      }
    }
    if (surface) {
      auto st = structure_view_->render(desired * T_link_map_, {&newest_kf}, out.structure, &covered_);
      if (!st) return std::unexpected("structure view: " + st.error());
      out.offer.structure_coverage = st->coverage;
      composite(out.structure, covered_);
      out.structure_ms = ms_since(t);
    }
  }
  out.shown = selector_.choose(out.offer);
  out.reason = selector_.reason();
  return {};
}

}  // namespace pd::predict
