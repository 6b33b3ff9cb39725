#include "console/display/alignment_task.h"

#include <Eigen/Geometry>

namespace pd::display {

Residual alignment_residual(const geo::Pose& T_world_target, const geo::Pose& T_world_current) {
  const geo::Pose d = T_world_target.inverse() * T_world_current;
  const Eigen::AngleAxisd aa(d.linear());
  Residual r;
  r.head<3>() = d.translation();
  r.tail<3>() = aa.axis() * aa.angle();
  return r;
}

std::vector<std::vector<Eigen::Vector2d>> outline_in_view(const AlignmentTarget& target,
                                                          const geo::CameraIntrinsics& camera) {
  const geo::Pose T_camera_world = target.T_world_camera.inverse();
  std::vector<std::vector<Eigen::Vector2d>> out;
  for (const auto& line : target.outline) {
    std::vector<Eigen::Vector2d> px;
    for (const auto& p : line)
      if (auto x = geo::project(camera, T_camera_world * p)) px.push_back(*x);
    if (px.size() >= 2) out.push_back(std::move(px));
  }
  return out;
}

void AlignmentTask::start_next(TimePoint now) {
  if (targets_.empty()) return;
  if (active_) finished_ = finish(now, false);
  active_ = next_;
  next_ = (next_ + 1) % targets_.size();
  ++trial_;
  started_ = now;
  within_since_.reset();
  history_.clear();
  samples_ = nlohmann::json::array();
}

void AlignmentTask::abort(TimePoint now) {
  if (active_) finished_ = finish(now, false);
}

double AlignmentTask::elapsed_s(TimePoint now) const { return active_ ? seconds(now - started_) : 0.0; }

std::optional<nlohmann::json> AlignmentTask::update(TimePoint now, const geo::Pose& T_world_shown,
                                                    std::string_view mode) {
  if (active_) {
    last_ = alignment_residual(targets_[*active_].T_world_camera, T_world_shown);
    const double t = seconds(now - started_);
    const double pos = last_.head<3>().norm(), ang = last_.tail<3>().norm();
    history_.emplace_back(t, pos, ang);
    samples_.push_back({t, last_(0), last_(1), last_(2), last_(3), last_(4), last_(5), std::string(mode)});
    if (pos <= tolerance_.position_m && ang <= tolerance_.angle_rad) {
      if (!within_since_) within_since_ = now;
      if (seconds(now - *within_since_) >= tolerance_.hold_s) finished_ = finish(now, true);
    } else {
      within_since_.reset();
    }
  }
  return std::exchange(finished_, std::nullopt);
}

nlohmann::json AlignmentTask::finish(TimePoint now, bool aligned) {
  const AlignmentTarget& target = targets_[*active_];
  nlohmann::json j = {
      {"trial", trial_},
      {"letter", std::string(1, target.letter)},
      {"aligned", aligned},
      // Alignment counts from when the pose first came within tolerance to stay.
      {"time_to_align_s", aligned ? nlohmann::json(seconds(*within_since_ - started_)) : nlohmann::json(nullptr)},
      {"duration_s", seconds(now - started_)},
      {"final_residual", {{"position_m", last_.head<3>().norm()}, {"angle_deg", last_.tail<3>().norm() * 180 / M_PI}}},
      {"tolerance", {{"position_m", tolerance_.position_m}, {"angle_deg", tolerance_.angle_rad * 180 / M_PI},
                     {"hold_s", tolerance_.hold_s}}},
      {"samples_columns", {"t_s", "dx_m", "dy_m", "dz_m", "rx_rad", "ry_rad", "rz_rad", "mode"}},
      {"samples", std::move(samples_)},
  };
  active_.reset();
  within_since_.reset();
  samples_ = nlohmann::json::array();
  return j;
}

}  // namespace pd::display
