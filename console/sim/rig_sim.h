#pragma once
// pd-sim's engine: both sites and the whole mock rig in one process on a simulated clock.
// mock Phantom (HID reports) -> master driver -> teleop -> link (delay) -> remote site ->
// WAM driver -> simulated pucks (CAN frames) -> arm pose -> mock camera (rendered frames)
// -> link (delay) -> predictor, scored against the ground-truth view at the desired pose.
#include <expected>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "console/sim/rig_config.h"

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
  RigConfig rig;
};

struct ModeScores {
  std::vector<double> psnr, ssim, psnr_moving, ssim_moving;
};

struct SimResult {
  int frames = 0;
  int moving_frames = 0;
  std::map<std::string, ModeScores> modes;   // "delayed", "plane"
  std::map<std::string, int> mode_frames;    // frames each mode was used for
  std::vector<double> predict_ms;
  std::map<std::string, double> counters;    // driver, link and site counters, for the record
  std::string renderer;
  std::vector<std::string> saved_frames;
};

using Progress = std::function<void(double fraction)>;

std::expected<SimResult, std::string> run_simulation(const SimOptions& options, const Progress& progress = {});

}  // namespace pd::sim
