#pragma once
// The operator site's predictor: given the newest frame that arrived (with the pose it was
// taken from) and the pose the operator wants now, render what the camera would see there.
// It picks the richest mode whose inputs are good enough and says which and why. So far the
// hierarchy has the plane warp; structure and model modes slot in above it.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "core/geometry/camera_model.h"
#include "core/predict/plane_warp.h"
#include "drivers/clock.h"

namespace pd::predict {

struct ReceivedFrame {
  cv::Mat rgb;                         // as captured (distorted)
  geo::CameraIntrinsics intrinsics;
  geo::Pose T_world_camera;            // at capture
  TimePoint capture_time{};            // the remote site's clock
  uint32_t sequence = 0;
  std::optional<TimePoint> local_capture_time = {};   // capture_time in this site's clock, once the link knows the offset
};

enum class Mode { Delayed, Plane, Structure, Model };
std::string_view mode_name(Mode m);

struct Prediction {
  Mode mode = Mode::Delayed;
  std::string reason;
  cv::Mat rgb;
  uint32_t source_sequence = 0;
};

struct PredictorConfig {
  double default_plane_depth = 0.8;   // m; the paper's 80% of the arm's reach
  int warp_grid_step = 16;
};

class Predictor {
 public:
  Predictor(PredictorConfig config, const geo::CameraIntrinsics& display);
  // Known scene points (world frame): the plane is refit to them from then on.
  void set_scene_points(std::vector<geo::Vec3> points) { points_ = std::move(points); }
  Prediction predict(const ReceivedFrame& newest, const geo::Pose& T_world_desired);
  // The plane the last prediction used.
  const Plane& plane() const { return plane_; }

 private:
  PredictorConfig config_;
  PlaneWarp warp_;
  std::vector<geo::Vec3> points_;
  Plane plane_;
};

}  // namespace pd::predict
