#include "console/sim/standard_motion.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace pd::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
// Peak speeds of the script: below the arm's 0.30 m/s and 45 deg/s.
constexpr double kPeakSpeed = 0.24;
constexpr double kPeakAngular = 36.0 * kDeg;

double min_jerk(double s) { return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s); }

}  // namespace

void StandardMotion::move_to(const geo::Pose& to, double hold_s) {
  const double start = length();
  const geo::Pose from = segments_.empty() ? to : segments_.back().to;
  const double d = (to.translation() - from.translation()).norm();
  const double a = geo::rotation_angle(from.linear(), to.linear());
  // A minimum-jerk move peaks at 1.875 times its mean speed.
  const double duration = std::max({1.875 * d / kPeakSpeed, 1.875 * a / kPeakAngular, 0.4});
  segments_.push_back({start, duration, from, to});
  if (hold_s > 0) segments_.push_back({start + duration, hold_s, to, to});
}

namespace {
constexpr double kLetterYaws[] = {-15, 10, 20, -8};

// From above `target`, leaning back by `tilt` toward -y and turned by `yaw` about the vertical;
// image rows run along -y, as at home.
geo::Pose view(const geo::Vec3& target, double height, double tilt_deg, double yaw_deg) {
  const geo::Vec3 down_world(0, -1, 0);
  const geo::Vec3 offset =
      geo::rot_z(yaw_deg * kDeg) * geo::Vec3(0, -std::sin(tilt_deg * kDeg), std::cos(tilt_deg * kDeg)) * height;
  return geo::look_at(target + offset, target, geo::rot_z(yaw_deg * kDeg) * down_world);
}
}  // namespace

geo::Pose StandardMotion::letter_alignment(const mocks::LetterTarget& t, int index) {
  return view(t.centre, 0.45, 10, kLetterYaws[index % 4]);
}

StandardMotion StandardMotion::hold(const geo::Pose& home) {
  StandardMotion m;
  m.move_to(home, 1.0);
  return m;
}

StandardMotion StandardMotion::make(const mocks::SyntheticScene& scene, const geo::Pose& home) {
  StandardMotion m;
  m.move_to(home, 1.0);
  const geo::Vec3 centre = home.translation() - geo::Vec3(0, 0, home.translation().z());
  m.move_to(view(centre + geo::Vec3(0.20, 0.05, 0), 0.80, 8, 12), 0.3);
  m.move_to(view(centre + geo::Vec3(-0.20, -0.04, 0), 0.78, 12, -10), 0.3);
  int k = 0;
  for (const auto& t : scene.targets) {
    const double yaw = kLetterYaws[k % 4];
    // Reach the neighbourhood, then align finely, then hold at the alignment.
    m.move_to(view(t.centre + geo::Vec3(0.025, -0.02, 0), 0.50, 14, yaw + 6), 0.2);
    m.move_to(letter_alignment(t, k++), 1.2);
  }
  m.move_to(home, 1.0);
  return m;
}

geo::Pose StandardMotion::at(double t) const {
  if (segments_.empty()) return geo::Pose::Identity();
  t = std::fmod(std::max(t, 0.0), length());
  const auto it = std::upper_bound(segments_.begin(), segments_.end(), t,
                                   [](double v, const Segment& s) { return v < s.start + s.duration; });
  const Segment& s = it == segments_.end() ? segments_.back() : *it;
  const double u = std::clamp((t - s.start) / s.duration, 0.0, 1.0);
  return geo::interpolate(s.from, s.to, min_jerk(u));
}

}  // namespace pd::sim
