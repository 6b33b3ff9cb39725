#include "console/sim/view_scoring.h"

#include <numbers>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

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

void score_views(SimResult& r, const predict::Views& v, const predict::ReceivedFrame& newest, const cv::Mat& truth,
                 bool moving) {
  ++r.frames;
  if (moving) ++r.moving_frames;
  score(r.modes["delayed"], newest.rgb, truth, moving);
  score(r.modes["plane"], v.plane.rgb, truth, moving);
  if (!v.structure.empty()) score(r.modes["structure"], v.structure, truth, moving);
  if (!v.model.empty()) score(r.modes["model"], v.model, truth, moving);
  score(r.modes["shown"], v.shown_rgb(newest), truth, moving);
  ++r.mode_frames[std::string(predict::mode_name(v.shown))];
  r.predict_ms.push_back(v.plane_ms);
  r.render_ms["plane"].push_back(v.plane_ms);
  if (v.structure_ms >= 0) r.render_ms["structure"].push_back(v.structure_ms);
  if (v.model_ms >= 0) r.render_ms["model"].push_back(v.model_ms);
}

cv::Mat preview_sheet(const cv::Mat& truth, const predict::ReceivedFrame& newest, const predict::Views& v,
                      const std::string& banner) {
  const std::vector<std::pair<std::string, const cv::Mat*>> views{
      {"delayed", &newest.rgb},
      {"plane", &v.plane.rgb},
      {"structure", &v.structure},
      {"model", &v.model},
      {fmt::format("shown: {}", predict::mode_name(v.shown)), &v.shown_rgb(newest)}};
  std::vector<cv::Mat> tiles{truth.clone()};
  std::vector<std::string> labels{banner.empty() ? "ground truth" : banner};
  for (const auto& [name, img] : views) {
    tiles.push_back(img && !img->empty() ? img->clone() : cv::Mat::zeros(truth.size(), truth.type()));
    labels.push_back(img && !img->empty() ? name : name + ": n/a");
  }
  while (tiles.size() % 3) tiles.push_back(cv::Mat::zeros(truth.size(), truth.type())), labels.emplace_back();
  for (size_t i = 0; i < tiles.size(); ++i)
    cv::putText(tiles[i], labels[i], {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {255, 255, 0}, 2);
  std::vector<cv::Mat> rows;
  for (size_t i = 0; i < tiles.size(); i += 3) {
    cv::Mat row;
    cv::hconcat(std::vector<cv::Mat>{tiles[i], tiles[i + 1], tiles[i + 2]}, row);
    rows.push_back(row);
  }
  cv::Mat out;
  cv::vconcat(rows, out);
  cv::cvtColor(out, out, cv::COLOR_RGB2BGR);
  return out;
}

}  // namespace pd::sim
