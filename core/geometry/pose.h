#pragma once
// Rigid poses. Convention: a Pose named T_a_b maps coordinates in frame b to frame a;
// a camera pose is T_world_camera. Camera frames are x right, y down, z forward.
#include <Eigen/Geometry>

namespace pd::geo {

using Pose = Eigen::Isometry3d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

Pose make_pose(const Mat3& R, const Vec3& t);
Mat3 rot_x(double a);
Mat3 rot_y(double a);
Mat3 rot_z(double a);

// Angle of the rotation between two orientations, in radians.
double rotation_angle(const Mat3& a, const Mat3& b);
// How far apart two views are, in metres: the gap between camera centres plus
// `metres_per_radian` for the angle between their orientations.
double view_gap(const Pose& a, const Pose& b, double metres_per_radian = 0.3);
// Rotation vector (axis * angle) of R.
Vec3 log_rotation(const Mat3& R);
Mat3 exp_rotation(const Vec3& w);

// R = Rz(yaw) Ry(pitch) Rx(roll); angles returned as (yaw, pitch, roll).
Vec3 euler_zyx(const Mat3& R);
Mat3 from_euler_zyx(const Vec3& ypr);
// R = Ry(a) Rx(b) Rz(c); angles returned as (a, b, c).
Vec3 euler_yxz(const Mat3& R);
Mat3 from_euler_yxz(const Vec3& abc);

// A camera at `eye` looking at `target`, image y axis as close to `down` as possible.
Pose look_at(const Vec3& eye, const Vec3& target, const Vec3& down);

// Interpolates translation linearly and rotation along the geodesic, s in [0, 1].
Pose interpolate(const Pose& a, const Pose& b, double s);

}  // namespace pd::geo
