#include "core/link/codec.h"

#include <cmath>

#include <fmt/format.h>

namespace pd::link {

std::string encode(const msg::Envelope& e) {
  std::string out;
  e.SerializeToString(&out);
  return out;
}

std::expected<msg::Envelope, std::string> decode(std::string_view bytes) {
  msg::Envelope e;
  if (!e.ParseFromArray(bytes.data(), static_cast<int>(bytes.size())))
    return std::unexpected(fmt::format("link message of {} bytes does not parse as an Envelope", bytes.size()));
  if (e.schema_version() != kSchemaVersion)
    return std::unexpected(fmt::format("link message has schema version {}, this build speaks {}",
                                       e.schema_version(), kSchemaVersion));
  return e;
}

bool is_rigid_pose(const msg::Pose& m) {
  const double qn = m.qw() * m.qw() + m.qx() * m.qx() + m.qy() * m.qy() + m.qz() * m.qz();
  return std::isfinite(m.tx()) && std::isfinite(m.ty()) && std::isfinite(m.tz()) && std::isfinite(qn) &&
         std::abs(qn - 1.0) <= 1e-3;
}

bool is_plausible_camera(const geo::CameraIntrinsics& k) {
  return std::isfinite(k.fx) && std::isfinite(k.fy) && k.fx > 0 && k.fy > 0 && std::isfinite(k.cx) &&
         std::isfinite(k.cy) && std::abs(k.k1) < 10 && std::abs(k.k2) < 10 && std::abs(k.k3) < 10 &&
         std::abs(k.p1) < 1 && std::abs(k.p2) < 1;
}

msg::Pose to_msg(const geo::Pose& p) {
  msg::Pose m;
  const Eigen::Quaterniond q(p.linear());
  m.set_tx(p.translation().x());
  m.set_ty(p.translation().y());
  m.set_tz(p.translation().z());
  m.set_qw(q.w());
  m.set_qx(q.x());
  m.set_qy(q.y());
  m.set_qz(q.z());
  return m;
}

geo::Pose from_msg(const msg::Pose& m) {
  Eigen::Quaterniond q(m.qw(), m.qx(), m.qy(), m.qz());
  if (q.norm() < 1e-9) q = Eigen::Quaterniond::Identity();
  return geo::make_pose(q.normalized().toRotationMatrix(), {m.tx(), m.ty(), m.tz()});
}

msg::Intrinsics to_msg(const geo::CameraIntrinsics& c) {
  msg::Intrinsics m;
  m.set_width(c.width);
  m.set_height(c.height);
  m.set_fx(c.fx);
  m.set_fy(c.fy);
  m.set_cx(c.cx);
  m.set_cy(c.cy);
  m.set_k1(c.k1);
  m.set_k2(c.k2);
  m.set_p1(c.p1);
  m.set_p2(c.p2);
  m.set_k3(c.k3);
  return m;
}

geo::CameraIntrinsics from_msg(const msg::Intrinsics& m) {
  geo::CameraIntrinsics c;
  c.width = static_cast<int>(m.width());
  c.height = static_cast<int>(m.height());
  c.fx = m.fx();
  c.fy = m.fy();
  c.cx = m.cx();
  c.cy = m.cy();
  c.k1 = m.k1();
  c.k2 = m.k2();
  c.p1 = m.p1();
  c.p2 = m.p2();
  c.k3 = m.k3();
  return c;
}

int64_t to_ns(TimePoint t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}
TimePoint from_ns(int64_t ns) {
  return TimePoint(std::chrono::duration_cast<Duration>(std::chrono::nanoseconds(ns)));
}

}  // namespace pd::link
