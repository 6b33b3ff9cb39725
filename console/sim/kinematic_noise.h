#pragma once
// The kinematic noise the reconstruction is given: the rig's arm does not know its camera
// pose exactly (encoder and link errors, a hand-eye calibration that is a little off), so
// neither does the simulated one.
#include <cstdint>
#include <random>

#include "core/geometry/pose.h"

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

}  // namespace pd::sim
