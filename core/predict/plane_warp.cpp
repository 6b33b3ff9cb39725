#include "core/predict/plane_warp.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/core/utility.hpp>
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
  for (int gy = 0; gy < grid_h_; ++gy)
    for (int gx = 0; gx < grid_w_; ++gx) {
      const Eigen::Vector2d xu = geo::pixel_to_normalized(dst, {double(gx * step_), double(gy * step_)});
      grid_u_.push_back(xu.x());
      grid_v_.push_back(xu.y());
    }
  grid_x_.resize(grid_u_.size());
  grid_y_.resize(grid_u_.size());
  up_x_.resize(static_cast<size_t>(grid_h_) * dst.width);
  up_y_.resize(static_cast<size_t>(grid_h_) * dst.width);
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
  // Branch-free, so the loop can vectorize: rays that miss the plane in front of the source
  // (w <= 0), and anything not finite, are marked outside by a select, not a branch.
  const size_t n = grid_u_.size();
  const double* gu = grid_u_.data();
  const double* gv = grid_v_.data();
  double* gx = grid_x_.data();
  double* gy = grid_y_.data();
  for (size_t i = 0; i < n; ++i) {
    const double u = gu[i], v = gv[i];
    const double w = h20 * u + h21 * v + h22;
    const double inv_w = 1.0 / (w > 1e-9 ? w : 1e-9);
    const double x = (h00 * u + h01 * v + h02) * inv_w, y = (h10 * u + h11 * v + h12) * inv_w;
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
    const double px = c.fx * (x * radial + 2.0 * c.p1 * x * y + c.p2 * (r2 + 2.0 * x * x)) + c.cx;
    const double py = c.fy * (y * radial + c.p1 * (r2 + 2.0 * y * y) + 2.0 * c.p2 * x * y) + c.cy;
    const bool ok = w > 1e-9 && px > -1e6 && px < 1e6 && py > -1e6 && py < 1e6;   // false for NaN too
    gx[i] = ok ? px : kOutside;
    gy[i] = ok ? py : kOutside;
  }
  // Each grid row interpolated along x to every pixel column, once per warp: rows between
  // grid rows are then one multiply-add per pixel (the map is bilinear within a cell). Not
  // clamped here: clamping a node before interpolating would move the pixels of every cell
  // that straddles the image border; each pixel is clamped after.
  const float inv_step = 1.0f / static_cast<float>(step_);
  for (int r = 0; r < grid_h_; ++r) {
    float* ux = &up_x_[static_cast<size_t>(r) * dst_.width];
    float* uy = &up_y_[static_cast<size_t>(r) * dst_.width];
    const double* nx = &grid_x_[static_cast<size_t>(r) * grid_w_];
    const double* ny = &grid_y_[static_cast<size_t>(r) * grid_w_];
    for (int x0 = 0, c0 = 0; x0 < dst_.width; x0 += step_, ++c0) {
      const int c1 = std::min(c0 + 1, grid_w_ - 1);
      const float ax = static_cast<float>(nx[c0]), ay = static_cast<float>(ny[c0]);
      const float dx = (static_cast<float>(nx[c1]) - ax) * inv_step, dy = (static_cast<float>(ny[c1]) - ay) * inv_step;
      const int n = std::min(step_, dst_.width - x0);
      for (int k = 0; k < n; ++k) {
        ux[x0 + k] = ax + dx * static_cast<float>(k);
        uy[x0 + k] = ay + dy * static_cast<float>(k);
      }
    }
  }
  // Bands of rows, each mapped and resampled while its map is in cache; bands run on
  // OpenCV's thread pool (or one after the other where threading is off).
  if (out.data == src.data) out = cv::Mat();   // never warp in place: bands read the source
  out.create(dst_.height, dst_.width, src.type());
  const int bands = (dst_.height + kBandRows - 1) / kBandRows;
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& r) {
    BandBuffers buffers(dst_.width);
    for (int b = r.start; b < r.end; ++b)
      warp_band(src, b * kBandRows, std::min(dst_.height, (b + 1) * kBandRows), buffers, out);
  });
  return {};
}

namespace {

// out = clamp(a + (b - a) * f, lo, hi), element-wise. Built for AVX2 too, picked at run time
// where the CPU has it (twice the lanes of the SSE2 baseline). Not under the sanitizers: the
// clones' IFUNC resolver runs before ThreadSanitizer has started, which kills the program.
#ifdef PD_SANITIZE
#define PD_BLEND_CLONES
#else
#define PD_BLEND_CLONES __attribute__((target_clones("avx2", "default")))
#endif
PD_BLEND_CLONES void blend_rows(const float* __restrict a, const float* __restrict b, float f, float lo, float hi,
                                int n, float* __restrict out) {
  for (int x = 0; x < n; ++x) {
    const float v = a[x] + (b[x] - a[x]) * f;
    out[x] = v < lo ? lo : (v > hi ? hi : v);
  }
}

}  // namespace

PlaneWarp::BandBuffers::BandBuffers(int width) : map_x(kBandRows, width, CV_32FC1), map_y(kBandRows, width, CV_32FC1) {}

void PlaneWarp::warp_band(const cv::Mat& src, int y_begin, int y_end, BandBuffers& b, cv::Mat& out) const {
  // The band's rows, blended from the two upsampled grid rows around each and clamped to
  // just outside the image (remap gives border there). One stride-1 loop per row, which the
  // compiler vectorizes; remap turns the float maps into its fixed-point form with SIMD.
  const int w = dst_.width;
  const float lo = -2.0f, hi_x = src.cols + 1.0f, hi_y = src.rows + 1.0f;
  for (int y = y_begin; y < y_end; ++y) {
    const int gy = std::min(y / step_, std::max(grid_h_ - 2, 0));
    const float fy = std::min(1.0f, static_cast<float>(y - gy * step_) / static_cast<float>(step_));
    const int gy1 = std::min(gy + 1, grid_h_ - 1);
    const float* x0 = &up_x_[static_cast<size_t>(gy) * w];
    const float* x1 = &up_x_[static_cast<size_t>(gy1) * w];
    const float* y0 = &up_y_[static_cast<size_t>(gy) * w];
    const float* y1 = &up_y_[static_cast<size_t>(gy1) * w];
    blend_rows(x0, x1, fy, lo, hi_x, w, b.map_x.ptr<float>(y - y_begin));
    blend_rows(y0, y1, fy, lo, hi_y, w, b.map_y.ptr<float>(y - y_begin));
  }
  cv::Mat band = out.rowRange(y_begin, y_end);
  const int rows = y_end - y_begin;
  cv::remap(src, band, b.map_x.rowRange(0, rows), b.map_y.rowRange(0, rows), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar::all(0));
}

std::expected<void, std::string> PlaneWarp::warp(const cv::Mat& src, const geo::CameraIntrinsics& c,
                                                 const geo::Pose& T_world_src, const geo::Pose& T_world_dst,
                                                 const Plane& plane, cv::Mat& out) {
  return warp(src, c, plane_homography(T_world_src, T_world_dst, plane), out);
}

}  // namespace pd::predict
