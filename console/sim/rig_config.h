#pragma once
// The simulated rig's configuration: what the mock hardware is and where it sits. Read from
// a JSON file (`pd-sim --config FILE`; `pd-sim --print-config` prints the defaults in the
// same form). Unknown keys are errors, so a typo never silently falls back to a default.
#include <expected>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "console/common/cli.h"
#include "console/sim/kinematic_noise.h"
#include "core/geometry/pose.h"
#include "core/predict/predictor.h"

namespace pd::sim {

struct RigConfig {
  // The arm carrying the camera: "carrier6", the paper's simulated 6-DOF camera carrier.
  std::string arm = "carrier6";
  double reach_m = 1.0;
  // Camera on the arm's last link: translation (m) and rotation (roll, pitch, yaw about the
  // link's x, y, z, in degrees) of the camera in the link frame.
  geo::Vec3 hand_eye_translation_m{0.0, 0.04, 0.03};
  geo::Vec3 hand_eye_rotation_deg{1.5, -1.0, 0.0};
  // Where the camera starts: at `home_eye_m`, looking at `home_target_m` (world, z up).
  geo::Vec3 home_eye_m{0.0, 0.0, 0.85};
  geo::Vec3 home_target_m{0.0, 0.0, 0.0};
  double camera_fps = 30.0;
  double camera_noise_sigma = 2.0;   // 8-bit levels
  double camera_blur_sigma_px = 0.7;
  double teleop_translation_scale = 4.0;
  double teleop_rotation_scale = 1.0;
  double link_up_share = 0.5;        // operator -> remote share of the round trip
  int link_jpeg_quality = 80;        // video frames on the link (80: 12 Mbit/s at 640x480, 30 Hz); 0: raw RGB
  double plane_depth_fraction_of_reach = 0.8;
  // The reconstruction at the remote site, and how wrong the arm's idea of its camera pose is.
  bool recon_enabled = true;
  KinematicNoise kinematic_noise;

  geo::Pose hand_eye() const;
  geo::Pose home() const;
};

nlohmann::json to_json(const RigConfig& c);
// `where` names the source in error messages (a file name).
std::expected<RigConfig, std::string> rig_config_from_json(const nlohmann::json& j, const std::string& where);
std::expected<RigConfig, std::string> load_rig_config(const std::string& path);
// `--config FILE` for the programs that take a rig configuration.
cli::Flag rig_config_flag(std::string help, RigConfig& target);
// `--mode auto|plane|structure|model`: the mode shown whenever it can render (auto: none forced).
cli::Flag mode_flag(std::optional<predict::Mode>& target);

}  // namespace pd::sim
