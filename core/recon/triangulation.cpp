#include "core/recon/triangulation.h"

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>

namespace pd::recon {

std::optional<Triangulated> triangulate(const geo::Pose& T_world_a, const Eigen::Vector2d& xa,
                                        const geo::Pose& T_world_b, const Eigen::Vector2d& xb) {
  const Eigen::Matrix<double, 3, 4> Pa = T_world_a.inverse().matrix().topRows<3>();
  const Eigen::Matrix<double, 3, 4> Pb = T_world_b.inverse().matrix().topRows<3>();
  Eigen::Matrix4d A;
  A.row(0) = xa.x() * Pa.row(2) - Pa.row(0);
  A.row(1) = xa.y() * Pa.row(2) - Pa.row(1);
  A.row(2) = xb.x() * Pb.row(2) - Pb.row(0);
  A.row(3) = xb.y() * Pb.row(2) - Pb.row(1);
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d h = svd.matrixV().col(3);
  if (std::abs(h.w()) < 1e-12) return std::nullopt;
  Triangulated t;
  t.X = h.head<3>() / h.w();
  const geo::Vec3 Xa = T_world_a.inverse() * t.X, Xb = T_world_b.inverse() * t.X;
  t.depth_a = Xa.z();
  t.depth_b = Xb.z();
  if (t.depth_a <= 0 || t.depth_b <= 0) return std::nullopt;
  t.error_a = (Xa.head<2>() / Xa.z() - xa).norm();
  t.error_b = (Xb.head<2>() / Xb.z() - xb).norm();
  const geo::Vec3 ra = (t.X - T_world_a.translation()).normalized();
  const geo::Vec3 rb = (t.X - T_world_b.translation()).normalized();
  t.parallax_rad = std::acos(std::clamp(ra.dot(rb), -1.0, 1.0));
  return t;
}

geo::Mat3 essential_matrix(const geo::Pose& T_world_a, const geo::Pose& T_world_b) {
  const geo::Pose T_ba = T_world_b.inverse() * T_world_a;
  const geo::Vec3& t = T_ba.translation();
  geo::Mat3 tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  return tx * T_ba.linear();
}

double epipolar_distance(const geo::Pose& T_world_a, const Eigen::Vector2d& xa, const geo::Pose& T_world_b,
                         const Eigen::Vector2d& xb) {
  const geo::Vec3 line = essential_matrix(T_world_a, T_world_b) * xa.homogeneous();
  const double n = line.head<2>().norm();
  if (n < 1e-15) return 0.0;
  return std::abs(line.dot(xb.homogeneous())) / n;
}

}  // namespace pd::recon
