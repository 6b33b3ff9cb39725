#pragma once
// Image features for tracking and mapping: ORB keypoints spread over a grid (so that a
// textured corner cannot take all of them), their descriptors, and their undistorted
// normalized coordinates (the estimators work on rays, not on distorted pixels).
#include <array>
#include <bit>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/geometry/camera_model.h"

namespace pd::recon {

using Descriptor = std::array<uint64_t, 4>;   // ORB's 256 bits

inline int hamming(const Descriptor& a, const Descriptor& b) {
  return std::popcount(a[0] ^ b[0]) + std::popcount(a[1] ^ b[1]) + std::popcount(a[2] ^ b[2]) +
         std::popcount(a[3] ^ b[3]);
}

struct FeatureConfig {
  int max_features = 1000;
  int grid_cols = 8, grid_rows = 6;   // at most max_features / cells from each cell
  int levels = 3;                     // pyramid levels; keyframes bridge larger changes of scale
  float scale_factor = 1.2f;
  int fast_threshold = 20;
  int min_fast_threshold = 7;         // where a cell has too few corners at fast_threshold
};

struct Features {
  std::vector<Eigen::Vector2d> pixels;       // as detected (distorted image), level-0 pixels
  std::vector<Eigen::Vector2d> normalized;   // undistorted x/z, y/z
  std::vector<Descriptor> descriptors;
  std::vector<int> octave;
  size_t size() const { return pixels.size(); }
};

class FeatureExtractor {
 public:
  explicit FeatureExtractor(FeatureConfig config = {});
  ~FeatureExtractor();
  FeatureExtractor(FeatureExtractor&&) noexcept;
  // `grey` is 8-bit single channel.
  Features extract(const cv::Mat& grey, const geo::CameraIntrinsics& camera) const;
  const FeatureConfig& config() const { return config_; }

 private:
  FeatureConfig config_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Keypoints binned by pixel, for the search around a projected point.
class FeatureGrid {
 public:
  FeatureGrid(const Features& f, int width, int height, int cell_px = 16);
  // Indices of the features within `radius` pixels of `at`.
  void within(const Eigen::Vector2d& at, double radius, std::vector<int>& out) const;

 private:
  const Features& features_;
  int cell_, cols_, rows_;
  std::vector<std::vector<int>> cells_;
};

// The best feature for `d` among `candidates`: its index, or -1 when none is within
// `max_distance` bits or the second best is too close (Lowe's ratio on Hamming distances).
int best_match(const Descriptor& d, const Features& f, std::span<const int> candidates, int max_distance,
               double ratio, int* distance = nullptr);

}  // namespace pd::recon
