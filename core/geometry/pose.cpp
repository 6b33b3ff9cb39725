#include "core/geometry/pose.h"

#include <algorithm>
#include <cmath>

namespace pd::geo {

Pose make_pose(const Mat3& R, const Vec3& t) {
  Pose p = Pose::Identity();
  p.linear() = R;
  p.translation() = t;
  return p;
}

Mat3 rot_x(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Mat3 rot_y(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }
Mat3 rot_z(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

double rotation_angle(const Mat3& a, const Mat3& b) {
  const double c = std::clamp(((a.transpose() * b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

Vec3 log_rotation(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

Mat3 exp_rotation(const Vec3& w) {
  const double a = w.norm();
  if (a < 1e-12) return Mat3::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

Vec3 euler_zyx(const Mat3& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  return {std::atan2(R(1, 0), R(0, 0)), pitch, std::atan2(R(2, 1), R(2, 2))};
}

Mat3 from_euler_zyx(const Vec3& ypr) { return rot_z(ypr[0]) * rot_y(ypr[1]) * rot_x(ypr[2]); }

Vec3 euler_yxz(const Mat3& R) {
  const double b = std::asin(std::clamp(-R(1, 2), -1.0, 1.0));
  return {std::atan2(R(0, 2), R(2, 2)), b, std::atan2(R(1, 0), R(1, 1))};
}

Mat3 from_euler_yxz(const Vec3& abc) { return rot_y(abc[0]) * rot_x(abc[1]) * rot_z(abc[2]); }

Pose look_at(const Vec3& eye, const Vec3& target, const Vec3& down) {
  const Vec3 z = (target - eye).normalized();
  Vec3 y = down - down.dot(z) * z;
  if (y.norm() < 1e-9) y = z.unitOrthogonal();
  y.normalize();
  const Vec3 x = y.cross(z);
  Mat3 R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return make_pose(R, eye);
}

Pose interpolate(const Pose& a, const Pose& b, double s) {
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  return make_pose(qa.slerp(s, qb).toRotationMatrix(), (1.0 - s) * a.translation() + s * b.translation());
}

double view_gap(const Pose& a, const Pose& b, double metres_per_radian) {
  return (a.translation() - b.translation()).norm() + metres_per_radian * rotation_angle(a.linear(), b.linear());
}

}  // namespace pd::geo
