#pragma once
// Scoring the reconstruction against the simulator's truth, and the kinematic noise it is
// given: the rig's arm does not know its camera pose exactly (encoder and link errors, a
// hand-eye calibration that is a little off), so neither does the simulated one.
#include <random>
#include <vector>

#include "core/geometry/pose.h"
#include "core/recon/map.h"
#include "mocks/scene/synthetic_scene.h"

namespace pd::sim {

struct KinematicNoise {
  double sigma_m = 0.001;          // per axis, per frame
  double sigma_deg = 0.2;          // per axis, per frame
  double hand_eye_error_m = 0.003; // a fixed offset of the camera on the link
  double hand_eye_error_deg = 0.3;
};

class NoisyKinematics {
 public:
  NoisyKinematics(KinematicNoise noise, uint64_t seed);
  // The pose the arm's kinematics would report when the camera is truly at `T_world_camera`.
  geo::Pose report(const geo::Pose& T_world_camera);

 private:
  KinematicNoise noise_;
  std::mt19937_64 rng_;
  geo::Pose hand_eye_error_;
};

// The RMS camera-centre error after the rigid alignment (Umeyama, no scale) that fits best.
double trajectory_error_m(const std::vector<geo::Vec3>& estimated, const std::vector<geo::Vec3>& truth);

// Distances of the map's points from the scene's surface, m.
std::vector<double> point_errors_m(const recon::MapSnapshot& map, const mocks::SyntheticScene& scene);

double median(std::vector<double> v);
double percentile(std::vector<double> v, double p);

}  // namespace pd::sim
