#include "core/geometry/camera_model.h"

#include <cmath>

namespace pd::geo {

Eigen::Matrix3d CameraIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

CameraIntrinsics CameraIntrinsics::scaled_to(int w, int h) const {
  CameraIntrinsics c = *this;
  const double sx = static_cast<double>(w) / width, sy = static_cast<double>(h) / height;
  c.width = w;
  c.height = h;
  c.fx *= sx;
  c.fy *= sy;
  // Pixel centres: (cx + 0.5) scales, not cx.
  c.cx = (cx + 0.5) * sx - 0.5;
  c.cy = (cy + 0.5) * sy - 0.5;
  return c;
}

CameraIntrinsics CameraIntrinsics::elbow_camera(int w, int h) {
  CameraIntrinsics c;
  c.width = 640;
  c.height = 480;
  c.fx = 522.0;
  c.fy = 521.0;
  c.cx = 322.3;
  c.cy = 237.6;
  c.k1 = -0.118;
  c.k2 = 0.032;
  c.p1 = 0.0006;
  c.p2 = -0.0004;
  c.k3 = 0.0;
  if (w * 3 == h * 4) return c.scaled_to(w, h);
  // Other aspect ratios are read out from the middle of the sensor: same pixel pitch in x and
  // y, the image cropped (or padded) around the centre rather than stretched.
  const double s = static_cast<double>(w) / c.width;
  CameraIntrinsics out = c.scaled_to(w, static_cast<int>(std::lround(c.height * s)));
  out.cy -= (out.height - h) / 2.0;
  out.height = h;
  return out;
}

Eigen::Vector2d distort(const CameraIntrinsics& c, const Eigen::Vector2d& xu) {
  const double x = xu.x(), y = xu.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  return {x * radial + 2.0 * c.p1 * x * y + c.p2 * (r2 + 2.0 * x * x),
          y * radial + c.p1 * (r2 + 2.0 * y * y) + 2.0 * c.p2 * x * y};
}

Eigen::Vector2d undistort(const CameraIntrinsics& c, const Eigen::Vector2d& xd) {
  Eigen::Vector2d xu = xd;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector2d err = distort(c, xu) - xd;
    xu -= err;
    if (err.squaredNorm() < 1e-24) break;
  }
  return xu;
}

std::optional<Eigen::Vector2d> project(const CameraIntrinsics& c, const Eigen::Vector3d& X) {
  if (X.z() <= 1e-9) return std::nullopt;
  const Eigen::Vector2d d = distort(c, {X.x() / X.z(), X.y() / X.z()});
  return Eigen::Vector2d{c.fx * d.x() + c.cx, c.fy * d.y() + c.cy};
}

Eigen::Vector2d pixel_to_normalized(const CameraIntrinsics& c, const Eigen::Vector2d& px) {
  return undistort(c, {(px.x() - c.cx) / c.fx, (px.y() - c.cy) / c.fy});
}

}  // namespace pd::geo
