#include "tests/support/carving_workload.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace pd::test {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Whether the segment a-b meets the box (slab test).
bool hits(const Box3& b, const Eigen::Vector3d& a, const Eigen::Vector3d& e) {
  double t0 = 0, t1 = 1;
  const Eigen::Vector3d d = e - a;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (a[k] < b.lo[k] || a[k] > b.hi[k]) return false;
      continue;
    }
    double u = (b.lo[k] - a[k]) / d[k], v = (b.hi[k] - a[k]) / d[k];
    if (u > v) std::swap(u, v);
    t0 = std::max(t0, u);
    t1 = std::min(t1, v);
    if (t0 > t1) return false;
  }
  return true;
}

double box_distance(const Box3& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d out = (b.lo - p).cwiseMax(p - b.hi).cwiseMax(0.0);
  if (out.squaredNorm() > 0) return out.norm();
  return std::min({p.x() - b.lo.x(), b.hi.x() - p.x(), p.y() - b.lo.y(), b.hi.y() - p.y(), p.z() - b.lo.z(),
                   b.hi.z() - p.z()});
}

}  // namespace

double CarvingWorkload::distance_to_surface(const Eigen::Vector3d& p) const {
  // The table top (z = 0 over [-0.6, 0.6]^2) outside the footprints, and every box.
  Eigen::Vector3d q(std::clamp(p.x(), -0.6, 0.6), std::clamp(p.y(), -0.6, 0.6), 0.0);
  double d = (p - q).norm();
  for (const auto& b : boxes) d = std::min(d, box_distance(b, p));
  return d;
}

CarvingWorkload make_carving_workload(uint32_t seed, int keyframes) {
  CarvingWorkload w;
  w.boxes = {{{-0.15, -0.10, 0}, {0.15, 0.10, 0.15}},
             {{0.20, -0.35, 0}, {0.35, -0.20, 0.25}},
             {{-0.40, 0.20, 0}, {-0.20, 0.30, 0.10}}};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.001);
  // Surfaces with their areas: the table minus footprints, each box's top and four sides.
  struct Face {
    Eigen::Vector3d origin, du, dv, normal;
    double area;
  };
  std::vector<Face> faces;
  faces.push_back({{-0.6, -0.6, 0}, {1.2, 0, 0}, {0, 1.2, 0}, {0, 0, 1}, 1.44});
  double footprint = 0;
  for (const auto& b : w.boxes) {
    const Eigen::Vector3d s = b.hi - b.lo;
    footprint += s.x() * s.y();
    faces.push_back({{b.lo.x(), b.lo.y(), b.hi.z()}, {s.x(), 0, 0}, {0, s.y(), 0}, {0, 0, 1}, s.x() * s.y()});
    faces.push_back({{b.lo.x(), b.lo.y(), 0}, {s.x(), 0, 0}, {0, 0, s.z()}, {0, -1, 0}, s.x() * s.z()});
    faces.push_back({{b.lo.x(), b.hi.y(), 0}, {s.x(), 0, 0}, {0, 0, s.z()}, {0, 1, 0}, s.x() * s.z()});
    faces.push_back({{b.lo.x(), b.lo.y(), 0}, {0, s.y(), 0}, {0, 0, s.z()}, {-1, 0, 0}, s.y() * s.z()});
    faces.push_back({{b.hi.x(), b.lo.y(), 0}, {0, s.y(), 0}, {0, 0, s.z()}, {1, 0, 0}, s.y() * s.z()});
  }
  faces[0].area -= footprint;
  std::vector<double> areas;
  for (const auto& f : faces) areas.push_back(f.area);
  std::discrete_distribution<int> pick(areas.begin(), areas.end());
  while (w.points.size() < 40000) {
    const Face& f = faces[static_cast<size_t>(pick(rng))];
    const Eigen::Vector3d p = f.origin + u(rng) * f.du + u(rng) * f.dv;
    if (&f == &faces[0]) {
      bool under = false;
      for (const auto& b : w.boxes)
        under = under || (p.x() > b.lo.x() && p.x() < b.hi.x() && p.y() > b.lo.y() && p.y() < b.hi.y());
      if (under) continue;
    }
    w.points.push_back(p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    w.normals.push_back(f.normal);
  }
  std::vector<bool> inserted(w.points.size(), false);
  std::vector<uint32_t> in_map;
  for (int k = 0; k < keyframes; ++k) {
    const double az = 1.8 * k * kDeg, el = 40 * kDeg;
    const Eigen::Vector3d c(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    const Eigen::Vector3d fwd = -c.normalized();
    const Eigen::Vector3d right = fwd.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d up = right.cross(fwd);
    auto visible = [&](uint32_t i) {
      const Eigen::Vector3d d = w.points[i] - c;
      const double z = d.dot(fwd);
      if (z <= 0) return false;
      if (std::abs(std::atan2(d.dot(right), z)) > 30 * kDeg || std::abs(std::atan2(d.dot(up), z)) > 22.5 * kDeg)
        return false;
      if (w.normals[i].dot(-d.normalized()) < std::cos(75 * kDeg)) return false;
      const Eigen::Vector3d end = w.points[i] - 0.001 * d.normalized();
      for (const auto& b : w.boxes)
        if (hits(b, c, end)) return false;
      return true;
    };
    std::vector<uint32_t> fresh, seen;
    for (uint32_t i = 0; i < w.points.size(); ++i)
      if (visible(i)) (inserted[i] ? seen : fresh).push_back(i);
    std::shuffle(fresh.begin(), fresh.end(), rng);
    std::shuffle(seen.begin(), seen.end(), rng);
    CarvingEvent e;
    e.camera = c;
    for (size_t j = 0; j < std::min<size_t>(100, fresh.size()); ++j) {
      e.new_points.push_back(fresh[j]);
      e.rays.push_back(fresh[j]);
      inserted[fresh[j]] = true;
    }
    for (size_t j = 0; j < std::min<size_t>(300, seen.size()); ++j) e.rays.push_back(seen[j]);
    w.events.push_back(std::move(e));
  }
  return w;
}

std::vector<std::pair<uint32_t, Eigen::Vector3d>> CarvingWorkload::batch(const CarvingEvent& e) const {
  std::vector<std::pair<uint32_t, Eigen::Vector3d>> out;
  for (uint32_t id : e.new_points) out.emplace_back(id, points[id]);
  return out;
}

carve::WorkingVolume carving_volume() { return {{-1.2, -1.2, -0.3}, {1.2, 1.2, 1.0}, 0.5}; }

}  // namespace pd::test
