#include "core/recon/features.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace pd::recon {

struct FeatureExtractor::Impl {
  cv::Ptr<cv::ORB> orb;   // for the descriptors only: detection is ours, on a grid
  std::vector<int> u_max; // the half-widths of the circular patch's rows
};

namespace {

constexpr int kPatchRadius = 15;   // ORB's 31-pixel patch
constexpr int kBorder = 19;        // ORB's edge threshold: no descriptor nearer the edge

// The orientation of the intensity centroid over the circular patch (Rosin; ORB's own).
float centroid_angle(const cv::Mat& img, cv::Point2f pt, const std::vector<int>& u_max) {
  const int cx = cvRound(pt.x), cy = cvRound(pt.y);
  int m01 = 0, m10 = 0;
  for (int v = -kPatchRadius; v <= kPatchRadius; ++v) {
    const uint8_t* row = img.ptr<uint8_t>(cy + v);
    const int w = u_max[static_cast<size_t>(std::abs(v))];
    int sum = 0, moment = 0;
    for (int u = -w; u <= w; ++u) {
      const int value = row[cx + u];
      sum += value;
      moment += u * value;
    }
    m10 += moment;
    m01 += v * sum;
  }
  return cv::fastAtan2(static_cast<float>(m01), static_cast<float>(m10));
}

}  // namespace

FeatureExtractor::FeatureExtractor(FeatureConfig config) : config_(config), impl_(std::make_unique<Impl>()) {
  impl_->orb = cv::ORB::create(config_.max_features, config_.scale_factor, config_.levels, kBorder, 0, 2,
                               cv::ORB::FAST_SCORE, 2 * kPatchRadius + 1, config_.fast_threshold);
  for (int v = 0; v <= kPatchRadius; ++v)
    impl_->u_max.push_back(static_cast<int>(std::floor(std::sqrt((kPatchRadius + 0.5) * (kPatchRadius + 0.5) - v * v))));
}
FeatureExtractor::~FeatureExtractor() = default;
FeatureExtractor::FeatureExtractor(FeatureExtractor&&) noexcept = default;

Features FeatureExtractor::extract(const cv::Mat& grey, const geo::CameraIntrinsics& camera) const {
  // FAST on each level of the pyramid (the same levels ORB builds for its descriptors), each
  // corner with its level, its level-0 position and its centroid orientation.
  const int cells = config_.grid_cols * config_.grid_rows;
  const int per_cell = std::max(1, config_.max_features / cells);
  std::vector<std::vector<cv::KeyPoint>> binned(static_cast<size_t>(cells));
  std::vector<cv::Mat> levels(static_cast<size_t>(config_.levels));
  std::vector<cv::KeyPoint> found;
  for (int l = 0; l < config_.levels; ++l) {
    const double scale = std::pow(config_.scale_factor, l);
    cv::Mat& level = levels[static_cast<size_t>(l)];
    if (l == 0)
      level = grey;
    else
      cv::resize(levels[static_cast<size_t>(l - 1)], level, cv::Size(cvRound(grey.cols / scale), cvRound(grey.rows / scale)),
                 0, 0, cv::INTER_LINEAR_EXACT);
    // Corners at the working threshold; cells of the full-size image that get far too few
    // (a dim or low-contrast part of the view) are searched again at the low one.
    cv::FAST(level, found, config_.fast_threshold, true);
    const int cols = config_.grid_cols, rows = config_.grid_rows;
    auto cell_of = [&](const cv::Point2f& p) {
      const int cx = std::clamp(static_cast<int>(p.x * cols / level.cols), 0, cols - 1);
      const int cy = std::clamp(static_cast<int>(p.y * rows / level.rows), 0, rows - 1);
      return cy * cols + cx;
    };
    std::vector<int> count(static_cast<size_t>(cells), 0);
    for (const auto& k : found) ++count[static_cast<size_t>(cell_of(k.pt))];
    std::vector<char> redo(static_cast<size_t>(cells), 0);
    std::vector<cv::KeyPoint> extra, local;
    for (int c = 0; l == 0 && c < cells && config_.min_fast_threshold < config_.fast_threshold; ++c) {
      if (count[static_cast<size_t>(c)] >= per_cell / 4) continue;
      redo[static_cast<size_t>(c)] = 1;
      const int x0 = (c % cols) * level.cols / cols, x1 = (c % cols + 1) * level.cols / cols;
      const int y0 = (c / cols) * level.rows / rows, y1 = (c / cols + 1) * level.rows / rows;
      // 3 pixels more on each side: FAST's circle needs them.
      const cv::Rect roi(cv::Point(std::max(0, x0 - 3), std::max(0, y0 - 3)),
                         cv::Point(std::min(level.cols, x1 + 3), std::min(level.rows, y1 + 3)));
      cv::FAST(level(roi), local, config_.min_fast_threshold, true);
      for (auto k : local) {
        k.pt += cv::Point2f(static_cast<float>(roi.x), static_cast<float>(roi.y));
        if (k.pt.x >= x0 && k.pt.x < x1 && k.pt.y >= y0 && k.pt.y < y1) extra.push_back(k);
      }
    }
    std::erase_if(found, [&](const cv::KeyPoint& k) { return redo[static_cast<size_t>(cell_of(k.pt))] != 0; });
    found.insert(found.end(), extra.begin(), extra.end());
    for (auto& k : found) {
      if (k.pt.x < kBorder || k.pt.y < kBorder || k.pt.x >= level.cols - kBorder || k.pt.y >= level.rows - kBorder)
        continue;
      k.octave = l;
      k.size = static_cast<float>((2 * kPatchRadius + 1) * scale);
      k.pt *= static_cast<float>(scale);
      binned[static_cast<size_t>(cell_of(k.pt / static_cast<float>(scale)))].push_back(k);
    }
  }
  std::vector<cv::KeyPoint> kept;
  kept.reserve(static_cast<size_t>(config_.max_features));
  for (auto& b : binned) {
    cv::KeyPointsFilter::retainBest(b, per_cell);
    kept.insert(kept.end(), b.begin(), b.end());
  }
  for (auto& k : kept) {
    const float scale = std::pow(config_.scale_factor, static_cast<float>(k.octave));
    k.angle = centroid_angle(levels[static_cast<size_t>(k.octave)], k.pt / scale, impl_->u_max);
  }
  cv::Mat desc;
  impl_->orb->compute(grey, kept, desc);   // may drop keypoints near the border

  Features f;
  const size_t n = kept.size();
  f.pixels.resize(n);
  f.descriptors.resize(n);
  f.octave.resize(n);
  std::vector<cv::Point2f> px(n), und;
  for (size_t i = 0; i < n; ++i) {
    f.pixels[i] = {kept[i].pt.x, kept[i].pt.y};
    f.octave[i] = kept[i].octave;
    std::memcpy(f.descriptors[i].data(), desc.ptr(static_cast<int>(i)), 32);
    px[i] = kept[i].pt;
  }
  f.normalized.resize(n);
  if (n > 0) {
    cv::Mat K = (cv::Mat_<double>(3, 3) << camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
    cv::Mat D = (cv::Mat_<double>(1, 5) << camera.k1, camera.k2, camera.p1, camera.p2, camera.k3);
    cv::undistortPoints(px, und, K, D, cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10, 1e-9));
    for (size_t i = 0; i < n; ++i) f.normalized[i] = {und[i].x, und[i].y};
  }
  return f;
}

FeatureGrid::FeatureGrid(const Features& f, int width, int height, int cell_px)
    : features_(f), cell_(cell_px), cols_((width + cell_px - 1) / cell_px), rows_((height + cell_px - 1) / cell_px),
      cells_(static_cast<size_t>(cols_ * rows_)) {
  for (size_t i = 0; i < f.size(); ++i) {
    const int cx = std::clamp(static_cast<int>(f.pixels[i].x()) / cell_, 0, cols_ - 1);
    const int cy = std::clamp(static_cast<int>(f.pixels[i].y()) / cell_, 0, rows_ - 1);
    cells_[static_cast<size_t>(cy * cols_ + cx)].push_back(static_cast<int>(i));
  }
}

void FeatureGrid::within(const Eigen::Vector2d& at, double radius, std::vector<int>& out) const {
  out.clear();
  const int x0 = std::max(0, static_cast<int>(std::floor((at.x() - radius) / cell_)));
  const int x1 = std::min(cols_ - 1, static_cast<int>(std::floor((at.x() + radius) / cell_)));
  const int y0 = std::max(0, static_cast<int>(std::floor((at.y() - radius) / cell_)));
  const int y1 = std::min(rows_ - 1, static_cast<int>(std::floor((at.y() + radius) / cell_)));
  const double r2 = radius * radius;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x)
      for (int i : cells_[static_cast<size_t>(y * cols_ + x)])
        if ((features_.pixels[static_cast<size_t>(i)] - at).squaredNorm() <= r2) out.push_back(i);
}

int best_match(const Descriptor& d, const Features& f, std::span<const int> candidates, int max_distance,
               double ratio, int* distance) {
  int best = -1, best_d = 257, second_d = 257;
  for (int i : candidates) {
    const int h = hamming(d, f.descriptors[static_cast<size_t>(i)]);
    if (h < best_d) {
      second_d = best_d;
      best_d = h;
      best = i;
    } else if (h < second_d) {
      second_d = h;
    }
  }
  if (best < 0 || best_d > max_distance) return -1;
  if (second_d <= 256 && best_d > ratio * second_d) return -1;
  if (distance) *distance = best_d;
  return best;
}

}  // namespace pd::recon
