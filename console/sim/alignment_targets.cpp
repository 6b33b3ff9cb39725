#include "console/sim/alignment_targets.h"

#include <opencv2/imgproc.hpp>

#include "console/sim/standard_motion.h"

namespace pd::sim {

std::vector<display::AlignmentTarget> alignment_targets(const mocks::SyntheticScene& scene) {
  std::vector<display::AlignmentTarget> out;
  int index = 0;
  for (const auto& t : scene.targets) {
    display::AlignmentTarget a;
    a.letter = t.letter;
    a.T_world_camera = StandardMotion::letter_alignment(t, index++);
    const std::string name = std::string("letter ") + t.letter;
    for (const auto& box : scene.boxes) {
      if (box.what != name) continue;
      const cv::Mat& tex = scene.textures.at(box.top_texture);
      // The glyph: dark ink inside the card's printed frame.
      cv::Mat grey, ink;
      cv::cvtColor(tex, grey, cv::COLOR_RGB2GRAY);
      ink = grey < 100;
      const int frame = tex.cols / 16;
      ink(cv::Rect(0, 0, ink.cols, frame)).setTo(0);
      ink(cv::Rect(0, ink.rows - frame, ink.cols, frame)).setTo(0);
      ink(cv::Rect(0, 0, frame, ink.rows)).setTo(0);
      ink(cv::Rect(ink.cols - frame, 0, frame, ink.rows)).setTo(0);
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(ink, contours, cv::RETR_LIST, cv::CHAIN_APPROX_SIMPLE);
      // The renderer maps a top face's texture with columns along +x and rows along -y.
      const double sx = (box.max.x() - box.min.x()) / tex.cols, sy = (box.max.y() - box.min.y()) / tex.rows;
      for (const auto& c : contours) {
        if (cv::contourArea(c) < 20) continue;
        std::vector<geo::Vec3> line;
        for (const auto& p : c)
          line.emplace_back(box.min.x() + (p.x + 0.5) * sx, box.max.y() - (p.y + 0.5) * sy, box.max.z());
        line.push_back(line.front());
        a.outline.push_back(std::move(line));
      }
    }
    out.push_back(std::move(a));
  }
  return out;
}

}  // namespace pd::sim
