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

std::optional<nlohmann::json> AlignmentTask::update(TimePoint now, const geo::Pose& T_world_commanded,
                                                    const std::optional<geo::Pose>& T_world_camera,
                                                    std::string_view mode) {
  if (active_) {
    const geo::Pose& target = targets_[*active_].T_world_camera;
    last_commanded_ = alignment_residual(target, T_world_commanded);
    const double t = seconds(now - started_);
    nlohmann::json sample = {t};
    for (int i = 0; i < 6; ++i) sample.push_back(last_commanded_(i));
    if (T_world_camera) {
      last_ = alignment_residual(target, *T_world_camera);
      seen_camera_ = true;
      const double pos = last_.head<3>().norm(), ang = last_.tail<3>().norm();
      history_.emplace_back(t, pos, ang);
      for (int i = 0; i < 6; ++i) sample.push_back(last_(i));
      if (pos <= tolerance_.position_m && ang <= tolerance_.angle_rad) {
        if (!within_since_) within_since_ = now;
      } else {
        within_since_.reset();
      }
    } else {
      for (int i = 0; i < 6; ++i) sample.push_back(nullptr);
      within_since_.reset();
    }
    sample.push_back(std::string(mode));
    samples_.push_back(std::move(sample));
    if (within_since_ && seconds(now - *within_since_) >= tolerance_.hold_s) finished_ = finish(now, true);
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
      {"final_residual", seen_camera_ ? nlohmann::json{{"position_m", last_.head<3>().norm()},
                                                       {"angle_deg", last_.tail<3>().norm() * 180 / M_PI}}
                                      : nlohmann::json(nullptr)},
      {"final_commanded_residual",
       {{"position_m", last_commanded_.head<3>().norm()}, {"angle_deg", last_commanded_.tail<3>().norm() * 180 / M_PI}}},
      {"tolerance", {{"position_m", tolerance_.position_m}, {"angle_deg", tolerance_.angle_rad * 180 / M_PI},
                     {"hold_s", tolerance_.hold_s}}},
      // Residuals in the target camera's frame: the commanded pose's, then the camera's (null
      // before the first frame).
      {"samples_columns", {"t_s", "cmd_dx_m", "cmd_dy_m", "cmd_dz_m", "cmd_rx_rad", "cmd_ry_rad", "cmd_rz_rad", "dx_m",
                           "dy_m", "dz_m", "rx_rad", "ry_rad", "rz_rad", "mode"}},
      {"samples", std::move(samples_)},
  };
  active_.reset();
  within_since_.reset();
  last_ = last_commanded_ = Residual::Zero();
  seen_camera_ = false;
  samples_ = nlohmann::json::array();
  return j;
}

}  // namespace pd::display
