#include "console/sim/view_scoring.h"

#include <numbers>

#include "core/predict/image_quality.h"

namespace pd::sim {

bool is_moving(const geo::Pose& desired, const geo::Pose& frame_pose) {
  return (desired.translation() - frame_pose.translation()).norm() > 0.01 ||
         geo::rotation_angle(desired.linear(), frame_pose.linear()) > std::numbers::pi / 180.0;
}

void score(ModeScores& s, const cv::Mat& img, const cv::Mat& truth, bool moving) {
  const double p = predict::psnr_db(img, truth), q = predict::ssim(img, truth);
  s.psnr.push_back(p);
  s.ssim.push_back(q);
  if (moving) {
    s.psnr_moving.push_back(p);
    s.ssim_moving.push_back(q);
  }
}

}  // namespace pd::sim
