#include "core/predict/plane_warp.h"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace pd::predict {

Eigen::Matrix3d plane_homography(const geo::Pose& T_world_src, const geo::Pose& T_world_dst, const Plane& plane) {
  // Plane in destination coordinates: n_d . X = d_d.
  const geo::Vec3 n_d = T_world_dst.linear().transpose() * plane.normal;
  const double d_d = plane.offset - plane.normal.dot(T_world_dst.translation());
  const geo::Pose T_src_dst = T_world_src.inverse() * T_world_dst;
  // X_src = R X_dst + t = (R + t n_d^T / d_d) X_dst on the plane.
  return T_src_dst.linear() + T_src_dst.translation() * n_d.transpose() / d_d;
}

PlaneWarp::PlaneWarp(const geo::CameraIntrinsics& dst, int grid_step) : dst_(dst), step_(std::max(1, grid_step)) {
  grid_w_ = (dst.width - 1 + step_ - 1) / step_ + 1;
  grid_h_ = (dst.height - 1 + step_ - 1) / step_ + 1;
  grid_normalized_.reserve(static_cast<size_t>(grid_w_) * grid_h_);
  for (int gy = 0; gy < grid_h_; ++gy)
    for (int gx = 0; gx < grid_w_; ++gx)
      grid_normalized_.push_back(geo::pixel_to_normalized(dst, {double(gx * step_), double(gy * step_)}));
  grid_x_.resize(grid_normalized_.size());
  grid_y_.resize(grid_normalized_.size());
}

std::expected<void, std::string> PlaneWarp::warp(const cv::Mat& src, const geo::CameraIntrinsics& c,
                                                 const Eigen::Matrix3d& H, cv::Mat& out) {
  if (src.type() != CV_8UC3 && src.type() != CV_8UC1)
    return std::unexpected(fmt::format("plane warp: image type {} is not 8-bit RGB or grey", src.type()));
  if (src.cols != c.width || src.rows != c.height)
    return std::unexpected(fmt::format("plane warp: image is {}x{}, its camera {}x{}", src.cols, src.rows, c.width,
                                       c.height));
  if (!H.allFinite()) return std::unexpected(std::string("plane warp: homography is not finite"));
  // Exact map at the grid nodes: undistorted ray -> homography -> source lens -> pixel.
  constexpr double kOutside = -1.0e5;
  const double h00 = H(0, 0), h01 = H(0, 1), h02 = H(0, 2), h10 = H(1, 0), h11 = H(1, 1), h12 = H(1, 2),
               h20 = H(2, 0), h21 = H(2, 1), h22 = H(2, 2);
  for (size_t i = 0; i < grid_normalized_.size(); ++i) {
    const double u = grid_normalized_[i].x(), v = grid_normalized_[i].y();
    const double w = h20 * u + h21 * v + h22;
    double px = kOutside, py = kOutside;
    if (w > 1e-9) {   // else the ray misses the plane in front of the source
      const double x = (h00 * u + h01 * v + h02) / w, y = (h10 * u + h11 * v + h12) / w;
      const double r2 = x * x + y * y;
      const double radial = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
      px = c.fx * (x * radial + 2.0 * c.p1 * x * y + c.p2 * (r2 + 2.0 * x * x)) + c.cx;
      py = c.fy * (y * radial + c.p1 * (r2 + 2.0 * y * y) + 2.0 * c.p2 * x * y) + c.cy;
      if (!std::isfinite(px) || !std::isfinite(py)) px = py = kOutside;
    }
    grid_x_[i] = px;
    grid_y_[i] = py;
  }
  // Bands of rows, each mapped and resampled while its map is in cache; bands run on
  // OpenCV's thread pool (or one after the other where threading is off).
  if (out.data == src.data) out = cv::Mat();   // never warp in place: bands read the source
  out.create(dst_.height, dst_.width, src.type());
  const int bands = (dst_.height + kBandRows - 1) / kBandRows;
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& r) {
    BandBuffers buffers(dst_.width, grid_w_);
    for (int b = r.start; b < r.end; ++b)
      warp_band(src, b * kBandRows, std::min(dst_.height, (b + 1) * kBandRows), buffers, out);
  });
  return {};
}

PlaneWarp::BandBuffers::BandBuffers(int width, int grid_w)
    : col_x(grid_w), col_y(grid_w), row_x(width), row_y(width), xy(kBandRows, width, CV_16SC2),
      frac(kBandRows, width, CV_16UC1) {}

void PlaneWarp::warp_band(const cv::Mat& src, int y_begin, int y_end, BandBuffers& b, cv::Mat& out) const {
  // The grid, interpolated to every pixel straight into OpenCV's fixed-point map format
  // (integer pixel, and a 1/32-pixel fraction index), so remap takes its fast path. Within a
  // cell the map is bilinear, hence linear along a row. Rows are computed in float, in
  // 1/32-pixel units (exact enough: < 1e-3 units at these magnitudes), in loops the compiler
  // vectorizes with plain SSE2.
  constexpr int kTab = cv::INTER_TAB_SIZE, kBits = cv::INTER_BITS;
  // Clamped to just outside the image (remap gives border there), and kept positive by an
  // offset so that truncation is rounding.
  const double lo = -2.0, hi_x = src.cols + 1.0, hi_y = src.rows + 1.0;
  constexpr float kOffset = 4096.0f;
  constexpr int kIntOffset = static_cast<int>(kOffset);
  const int step = step_;
  const float inv_step = 1.0f / static_cast<float>(step);
  for (int y = y_begin; y < y_end; ++y) {
    const int gy = std::min(y / step, std::max(grid_h_ - 2, 0));
    const double fy = std::min(1.0, double(y - gy * step) / step);
    const size_t r0 = static_cast<size_t>(gy) * grid_w_;
    const size_t r1 = static_cast<size_t>(std::min(gy + 1, grid_h_ - 1)) * grid_w_;
    for (int gx = 0; gx < grid_w_; ++gx) {
      const double vx = grid_x_[r0 + gx] + (grid_x_[r1 + gx] - grid_x_[r0 + gx]) * fy;
      const double vy = grid_y_[r0 + gx] + (grid_y_[r1 + gx] - grid_y_[r0 + gx]) * fy;
      b.col_x[gx] = static_cast<float>(std::clamp(vx, lo, hi_x) * kTab) + kOffset + 0.5f;
      b.col_y[gx] = static_cast<float>(std::clamp(vy, lo, hi_y) * kTab) + kOffset + 0.5f;
    }
    for (int x0 = 0, gx = 0; x0 < dst_.width; x0 += step, ++gx) {
      const int g1 = std::min(gx + 1, grid_w_ - 1);
      const float bx = b.col_x[gx], by = b.col_y[gx];
      const float dx = (b.col_x[g1] - bx) * inv_step, dy = (b.col_y[g1] - by) * inv_step;
      const int n = std::min(step, dst_.width - x0);
      float* rx = &b.row_x[x0];
      float* ry = &b.row_y[x0];
      for (int k = 0; k < n; ++k) {
        rx[k] = bx + dx * static_cast<float>(k);
        ry[k] = by + dy * static_cast<float>(k);
      }
    }
    auto* xy = b.xy.ptr<int16_t>(y - y_begin);
    auto* frac = b.frac.ptr<uint16_t>(y - y_begin);
    for (int x = 0; x < dst_.width; ++x) {
      const int32_t X = static_cast<int32_t>(b.row_x[x]) - kIntOffset;
      const int32_t Y = static_cast<int32_t>(b.row_y[x]) - kIntOffset;
      xy[2 * x] = static_cast<int16_t>(X >> kBits);
      xy[2 * x + 1] = static_cast<int16_t>(Y >> kBits);
      frac[x] = static_cast<uint16_t>((Y & (kTab - 1)) * kTab + (X & (kTab - 1)));
    }
  }
  cv::Mat band = out.rowRange(y_begin, y_end);
  cv::remap(src, band, b.xy.rowRange(0, y_end - y_begin), b.frac.rowRange(0, y_end - y_begin), cv::INTER_LINEAR,
            cv::BORDER_CONSTANT, cv::Scalar::all(0));
}

std::expected<void, std::string> PlaneWarp::warp(const cv::Mat& src, const geo::CameraIntrinsics& c,
                                                 const geo::Pose& T_world_src, const geo::Pose& T_world_dst,
                                                 const Plane& plane, cv::Mat& out) {
  return warp(src, c, plane_homography(T_world_src, T_world_dst, plane), out);
}

}  // namespace pd::predict
