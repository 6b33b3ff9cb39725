#pragma once
// Scoring a displayed view against the true view at the desired pose, the same in pd-sim and
// pd-console (on the mock rig, where the truth is known).
#include <opencv2/core.hpp>

#include "console/sim/rig_sim.h"
#include "core/geometry/pose.h"

namespace pd::sim {

// The desired view differs from the newest frame's enough that prediction matters.
bool is_moving(const geo::Pose& desired, const geo::Pose& frame_pose);
void score(ModeScores& s, const cv::Mat& img, const cv::Mat& truth, bool moving);

}  // namespace pd::sim
