#pragma once
// Scoring a displayed view against the true view at the desired pose, the same in pd-sim and
// pd-console (on the mock rig, where the truth is known).
#include <string>

#include <opencv2/core.hpp>

#include "console/sim/rig_sim.h"
#include "core/geometry/pose.h"
#include "core/predict/view_pipeline.h"

namespace pd::sim {

// The desired view differs from the newest frame's enough that prediction matters.
bool is_moving(const geo::Pose& desired, const geo::Pose& frame_pose);
void score(ModeScores& s, const cv::Mat& img, const cv::Mat& truth, bool moving);
// One displayed frame: each mode scored on the frames it rendered (the plane warp's fallbacks
// to the delayed image counted, not hidden), the shown view, and the mode shown counted.
void score_views(SimResult& r, const predict::Views& v, const predict::ReceivedFrame& newest, const cv::Mat& truth,
                 bool moving);
// Ground truth | delayed | plane | structure | model | shown, labelled (a mode that could not
// render is a black tile), with an optional banner over the first; BGR, for imwrite.
cv::Mat preview_sheet(const cv::Mat& truth, const predict::ReceivedFrame& newest, const predict::Views& v,
                      const std::string& banner = {});

}  // namespace pd::sim
