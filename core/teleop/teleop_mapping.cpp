#include "core/teleop/teleop_mapping.h"

namespace pd::teleop {

TeleopMapping::TeleopMapping(TeleopConfig config, const geo::Pose& initial_camera)
    : config_(config), desired_(initial_camera), anchor_camera_(initial_camera) {}

void TeleopMapping::anchor(const geo::Pose& stylus, const geo::Pose& camera) {
  anchor_stylus_ = stylus;
  anchor_camera_ = camera;
  desired_ = camera;
  engaged_ = true;
}

const geo::Pose& TeleopMapping::update(const geo::Pose& stylus, bool clutch_pressed) {
  if (clutch_pressed) {
    engaged_ = false;
    return desired_;
  }
  if (!engaged_) {
    anchor(stylus, desired_);
    return desired_;
  }
  const geo::Mat3& Rcm = config_.R_camera_master;
  const geo::Vec3 dp = Rcm * (stylus.translation() - anchor_stylus_.translation()) * config_.translation_scale;
  const geo::Vec3 dw = config_.dofs == TeleopDofs::translation_only
                           ? geo::Vec3::Zero()
                           : geo::Vec3(Rcm * geo::log_rotation(stylus.linear() * anchor_stylus_.linear().transpose()) *
                                       config_.rotation_scale);
  desired_ = geo::make_pose(anchor_camera_.linear() * geo::exp_rotation(dw),
                            anchor_camera_.translation() + anchor_camera_.linear() * dp);
  return desired_;
}

const geo::Pose& TeleopMapping::update_rate(const Eigen::Matrix<double, 6, 1>& rate, bool clutch_pressed, double dt) {
  engaged_ = false;   // a later position sample must anchor afresh
  if (clutch_pressed || !(dt > 0) || !rate.allFinite()) return desired_;
  const geo::Mat3& Rcm = config_.R_camera_master;
  const Eigen::Matrix<double, 6, 1> r = rate.cwiseMax(-1.0).cwiseMin(1.0);
  const geo::Vec3 v = Rcm * r.head<3>() * config_.rate_speed;
  const geo::Vec3 w = config_.dofs == TeleopDofs::translation_only ? geo::Vec3::Zero()
                                                                   : geo::Vec3(Rcm * r.tail<3>() * config_.rate_angular_speed);
  desired_ = geo::make_pose(desired_.linear() * geo::exp_rotation(w * dt),
                            desired_.translation() + desired_.linear() * v * dt);
  return desired_;
}

geo::Pose TeleopMapping::stylus_for(const geo::Pose& camera) const {
  const geo::Mat3& Rcm = config_.R_camera_master;
  const geo::Vec3 dp =
      Rcm.transpose() * (anchor_camera_.linear().transpose() * (camera.translation() - anchor_camera_.translation())) /
      config_.translation_scale;
  const geo::Vec3 dw =
      Rcm.transpose() * geo::log_rotation(anchor_camera_.linear().transpose() * camera.linear()) / config_.rotation_scale;
  return geo::make_pose(geo::exp_rotation(dw) * anchor_stylus_.linear(), anchor_stylus_.translation() + dp);
}

}  // namespace pd::teleop
