#pragma once
// pd-sim's engine: both sites and the whole mock rig in one process on a simulated clock.
// mock Phantom (HID reports) -> master driver -> teleop -> link (delay) -> remote site ->
// WAM driver -> simulated pucks (CAN frames) -> arm pose -> mock camera (rendered frames)
// -> link (delay) -> predictor, scored against the ground-truth view at the desired pose.
#include <expected>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "console/sim/rig_config.h"
#include "core/predict/predictor.h"
#include "core/predict/view_pipeline.h"
#include "core/site/operator_site.h"

namespace pd::sim {

struct SimOptions {
  double duration_s = 10.0;
  double delay_s = 0.3;        // round trip
  double jitter_s = 0.005;
  double loss = 0.0;
  int width = 640;
  int height = 480;
  uint64_t seed = 1;
  std::string out_dir = "pd-sim-out";
  bool save_frames = false;    // every displayed frame as a PNG side-by-side
  int preview_every = 30;      // otherwise every Nth frame (0: none)
  bool can_log = false;        // every frame on the simulated CAN bus to OUT/can.log (candump -L)
  double display_hz = 30.0;
  std::optional<predict::Mode> forced_mode;   // --mode: shown whenever it can render (default: the hierarchy chooses)
  int model_keyframes = 4;     // the n closest keyframes the model view blends
  RigConfig rig;
};

struct ModeScores {
  std::vector<double> psnr, ssim, psnr_moving, ssim_moving;
};

// The reconstruction's figures against the simulator's truth.
struct ReconFigures {
  bool enabled = false;
  double ate_cm = 0, kinematics_ate_cm = 0;   // camera trajectory error after rigid alignment
  double point_err_cm = 0;                    // median distance of map points from the surface
  size_t points = 0, keyframes = 0;
  std::vector<double> tracking_ms;            // per frame, wall time
  uint64_t frames = 0, lost_frames = 0, relocalisations = 0, bootstrap_frames = 0;
  uint64_t keyframes_skipped_busy = 0, global_adjustments = 0;
  std::vector<double> mapping_ms;             // per keyframe
  // The carved surface that follows the map.
  size_t mesh_facets = 0;
  double mesh_err_cm = 0, mesh_err_p95_cm = 0;   // distance of facet centroids from the surface: median, p95
  std::vector<double> carve_ms;               // applying each frame's map events
  uint64_t carve_refused = 0, carve_moves = 0;
  std::string mesh_path;
};

struct SimResult {
  int frames = 0;
  int moving_frames = 0;
  // "delayed", "plane", "structure", "model": each scored on the frames it could render;
  // "shown": what the hierarchy chose to show.
  std::map<std::string, ModeScores> modes;
  std::map<std::string, int> mode_frames;    // frames each mode was shown for
  std::map<std::string, std::vector<double>> render_ms;   // per mode, wall time per frame
  std::vector<double> predict_ms;
  std::map<std::string, double> counters;    // driver, link and site counters, for the record
  std::string renderer;
  std::vector<std::string> saved_frames;
  ReconFigures recon;
};

using Progress = std::function<void(double fraction)>;

// Each displayed frame, as it was drawn and scored (pd-sim --window shows it); the GL context
// the simulation renders with is current again when the observer returns. Returning false
// ends the run there (the window was closed), with the figures so far.
struct SimView {
  const predict::Views& views;
  const predict::ReceivedFrame& newest;
  const predict::SceneModel* model;   // null: none yet
  double sim_time_s;
  double frame_age_ms;                // the newest frame's capture to now, simulated time
  bool clutched;                      // the operator site's master state
  uint32_t buttons;
  const std::optional<site::ArmReport>& arm;   // what the remote last said about the arm
};
using ViewObserver = std::function<bool(const SimView&)>;

std::expected<SimResult, std::string> run_simulation(const SimOptions& options, const Progress& progress = {},
                                                     const ViewObserver& observer = {});

}  // namespace pd::sim
