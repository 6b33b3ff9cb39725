#include "core/predict/predictor.h"

#include <fmt/format.h>

namespace pd::predict {

std::string_view mode_name(Mode m) {
  switch (m) {
    case Mode::Delayed: return "delayed";
    case Mode::Plane: return "plane";
    case Mode::Structure: return "structure";
    case Mode::Model: return "model";
  }
  return "unknown";
}

Predictor::Predictor(PredictorConfig config, const geo::CameraIntrinsics& display)
    : config_(config), warp_(display, config.warp_grid_step) {}

Prediction Predictor::predict(const ReceivedFrame& f, const geo::Pose& desired) {
  Prediction p;
  p.source_sequence = f.sequence;
  std::optional<Plane> fitted;
  if (!points_.empty()) fitted = fit_plane(points_, f.T_world_camera);
  plane_ = fitted ? *fitted : fronto_parallel_plane(f.T_world_camera, config_.default_plane_depth);
  // The plane must be in front of both cameras, else the transfer is meaningless.
  const double ahead_src = plane_.offset - plane_.normal.dot(f.T_world_camera.translation());
  const double ahead_dst = plane_.offset - plane_.normal.dot(desired.translation());
  if (ahead_src <= 0 || ahead_dst <= 0) {
    p.mode = Mode::Delayed;
    p.reason = "scene plane is behind a camera";
    p.rgb = f.rgb;
    return p;
  }
  if (auto w = warp_.warp(f.rgb, f.intrinsics, f.T_world_camera, desired, plane_, p.rgb); !w) {
    p.mode = Mode::Delayed;
    p.reason = w.error();
    p.rgb = f.rgb;
    return p;
  }
  p.mode = Mode::Plane;
  p.reason = fitted ? fmt::format("plane fit to {} scene points", points_.size())
                    : fmt::format("fronto-parallel plane at {:.2f} m (no scene points yet)", config_.default_plane_depth);
  return p;
}

}  // namespace pd::predict
