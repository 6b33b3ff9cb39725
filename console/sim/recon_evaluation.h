#pragma once
// Scoring the reconstruction against the simulator's truth.
#include <vector>

#include "console/sim/kinematic_noise.h"
#include "console/sim/statistics.h"
#include "core/geometry/pose.h"
#include "core/recon/map.h"
#include "mocks/scene/synthetic_scene.h"

namespace pd::sim {

// The RMS camera-centre error after the rigid alignment (Umeyama, no scale) that fits best.
double trajectory_error_m(const std::vector<geo::Vec3>& estimated, const std::vector<geo::Vec3>& truth);

// Distances of the map's points from the scene's surface, m.
std::vector<double> point_errors_m(const recon::MapSnapshot& map, const mocks::SyntheticScene& scene);

}  // namespace pd::sim
