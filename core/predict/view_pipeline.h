#pragma once
// The operator's views, one call per displayed frame: the plane warp of the newest frame,
// the structure warp through the model's surface, the model view from the closest keyframes,
// and the hierarchy's choice among them (paper, section II). pd-sim and pd-console draw
// through this one pipeline, so what the simulator scores is what the console shows.
//
// The map's keyframe poses are refined by vision, the poses frames arrive with come from the
// arm's kinematics; the two differ by the camera's mounting error. The pipeline estimates
// that offset from the keyframes whose frames it also received, and renders every model
// view in the map's convention. Needs a current GL context.
#include <deque>
#include <expected>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/predict/mode_selector.h"
#include "core/predict/model_renderer.h"
#include "core/predict/predictor.h"
#include "core/predict/scene_model.h"

namespace pd::predict {

struct ViewPipelineConfig {
  PredictorConfig predictor;
  ModeSelectorConfig selector;
  int model_keyframes = 4;   // the n closest keyframes the model view blends
  // Every mode every frame (pd-sim scores them all). Otherwise the structure warp is drawn
  // only where the model view cannot be shown, which is all a display needs.
  bool render_all = true;
};

struct Views {
  Prediction plane;          // the plane warp (or the delayed frame where it could not warp)
  cv::Mat structure, model;  // empty where the mode could not render this frame
  ModeOffer offer;
  Mode shown = Mode::Delayed;
  std::string reason;        // why the hierarchy chose it
  double plane_ms = 0, structure_ms = -1, model_ms = -1;   // wall time; < 0: not rendered
  // The image of the chosen mode.
  const cv::Mat& shown_rgb(const ReceivedFrame& newest) const;
};

class ViewPipeline {
 public:
  static std::expected<std::unique_ptr<ViewPipeline>, std::string> create(const geo::CameraIntrinsics& display,
                                                                          ViewPipelineConfig config = {});
  // The views of T_world_desired from the newest frame and the model (null: none yet).
  std::expected<void, std::string> render(const ReceivedFrame& newest, const geo::Pose& T_world_desired,
                                          const SceneModel* model, Views& out);
  // Frames that arrived but were not drawn: their poses align the model with the link's.
  void note_frames(const std::vector<std::pair<TimePoint, geo::Pose>>& frames);
  const geo::Pose& link_to_map() const { return T_link_map_; }
  // The operator forces a mode (the console's keys), or hands the choice back (nullopt).
  void set_forced(std::optional<Mode> m) {
    config_.selector.forced = m;
    selector_.set_forced(m);
  }

 private:
  ViewPipeline(ViewPipelineConfig config, const geo::CameraIntrinsics& display);
  void follow_keyframes(const SceneModel& model);
  ViewPipelineConfig config_;
  Predictor predictor_;
  std::unique_ptr<ModelRenderer> structure_view_, model_view_;
  ModeSelector selector_;
  uint64_t uploaded_mesh_ = 0;         // the model's mesh_version both renderers hold (0: none)
  uint64_t keyframes_seen_ = 0;        // the keyframes_version the offset was estimated on
  std::deque<std::pair<TimePoint, geo::Pose>> received_;   // the poses frames arrived with, by capture time
  geo::Pose T_link_map_ = geo::Pose::Identity();          // link pose -> map pose, in the camera frame
  cv::Mat covered_, model_covered_;
};

}  // namespace pd::predict
