#include "drivers/wam/wam_driver.h"

#include <Eigen/LU>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "firmware_iface/puck_properties.h"
#include "firmware_iface/puck_protocol.h"

namespace pd::drivers {
namespace {

namespace puck = fw::puck;
using puck::Property;

int pid(Property p) { return puck::property_id(p); }
puck::Address to_node(int id) { return {puck::kHostId, id, false}; }
puck::Address to_group(int group) { return {puck::kHostId, group, true}; }

}  // namespace

WamDriver::WamDriver(CanBus& bus, Clock& clock, WamConfig config)
    : bus_(bus), clock_(clock), config_(std::move(config)) {
  state_.q.assign(dof(), 0.0);
  state_.qd.assign(dof(), 0.0);
}

std::string WamDriver::fault(std::string why) {
  state_.lifecycle = ArmLifecycle::Fault;
  state_.fault = why;
  // Best effort: the pucks must not keep the last torque, whatever failed.
  (void)send_zero_torques();
  (void)bus_.send(puck::encode_set(to_group(puck::kGroupWam), pid(Property::MODE),
                                   static_cast<int32_t>(puck::PuckMode::Idle)));
  return fmt::format("{}: {}", config_.name, why);
}

std::expected<int32_t, std::string> WamDriver::get_property(int id, int property_id) {
  if (auto s = bus_.send(puck::encode_get(to_node(id), property_id)); !s) return std::unexpected(s.error());
  const TimePoint deadline = clock_.now() + std::chrono::milliseconds(50);
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - clock_.now());
    auto rx = bus_.receive(std::max(left, std::chrono::microseconds(0)));
    if (!rx) return std::unexpected(rx.error());
    if (!*rx) break;
    auto addr = puck::decode_id(**rx);
    auto value = puck::decode_set(**rx);
    if (addr && value && !addr->group && addr->from == id && addr->to == puck::kHostId &&
        value->property_id == property_id)
      return value->value;
    ++counters_.bad_frames;
  }
  return std::unexpected(fmt::format("puck {}: no reply to GET {}", id, property_id));
}

std::expected<void, std::string> WamDriver::validate_config() const {
  const auto n = static_cast<size_t>(dof());
  if (n == 0) return std::unexpected(std::string("no pucks"));
  if (config_.j2mp.rows() != dof() || config_.j2mp.cols() != dof())
    return std::unexpected(fmt::format("j2mp is {}x{}, expected {}x{}", config_.j2mp.rows(), config_.j2mp.cols(), n, n));
  if (!config_.j2mp.allFinite() || Eigen::FullPivLU<Eigen::MatrixXd>(config_.j2mp).rank() != dof())
    return std::unexpected(std::string("j2mp is not invertible"));
  for (const auto* v : {&config_.joint_min, &config_.joint_max, &config_.joint_speed_max, &config_.inertia,
                        &config_.damping})
    if (v->size() != n) return std::unexpected(fmt::format("a per-joint list has {} entries, expected {}", v->size(), n));
  for (size_t i = 0; i < n; ++i)
    if (!(config_.joint_min[i] < config_.joint_max[i]) || !(config_.joint_speed_max[i] > 0) ||
        !(config_.inertia[i] > 0) || !(config_.damping[i] >= 0))
      return std::unexpected(fmt::format("joint {}: limits, speed limit, inertia or damping out of range", i + 1));
  return {};
}

std::expected<void, std::string> WamDriver::configure() {
  if (state_.lifecycle != ArmLifecycle::Unconfigured && state_.lifecycle != ArmLifecycle::Fault)
    return std::unexpected(fmt::format("{}: configure: already configured", config_.name));
  if (auto v = validate_config(); !v) return std::unexpected(fmt::format("{}: config: {}", config_.name, v.error()));
  m2jp_ = config_.j2mp.inverse();
  // Wake one puck at a time: their transceivers draw current as they power up, and talking
  // to the bus meanwhile drives them bus-off.
  for (int id : config_.puck_ids) {
    if (auto s = bus_.send(puck::encode_set(to_node(id), pid(Property::STAT),
                                            static_cast<int32_t>(puck::PuckStatus::Ready)));
        !s)
      return std::unexpected(fault(s.error()));
    clock_.sleep_for(std::chrono::milliseconds(10));
  }
  clock_.sleep_for(std::chrono::milliseconds(300));
  pucks_.clear();
  for (int id : config_.puck_ids) {
    PuckInfo info{.id = id};
    auto stat = get_property(id, pid(Property::STAT));
    if (!stat) return std::unexpected(fault(fmt::format("puck {} did not wake: {}", id, stat.error())));
    if (*stat != static_cast<int32_t>(puck::PuckStatus::Ready))
      return std::unexpected(fault(fmt::format("puck {}: STAT {} after wake, expected READY (2)", id, *stat)));
    auto vers = get_property(id, pid(Property::VERS));
    if (!vers) return std::unexpected(fault(vers.error()));
    if (*vers < puck::kMinSupportedFirmware)
      return std::unexpected(fault(fmt::format("puck {}: firmware VERS {} is older than {}, not supported yet", id,
                                               *vers, puck::kMinSupportedFirmware)));
    info.firmware = *vers;
    auto cts = get_property(id, pid(Property::CTS));
    auto ipnm = get_property(id, pid(Property::IPNM));
    auto pidx = get_property(id, pid(Property::PIDX));
    if (!cts || !ipnm || !pidx)
      return std::unexpected(fault(!cts ? cts.error() : !ipnm ? ipnm.error() : pidx.error()));
    if (*cts <= 0 || *ipnm <= 0 || *pidx < 1 || *pidx > 4)
      return std::unexpected(
          fault(fmt::format("puck {}: implausible CTS {} IPNM {} PIDX {}", id, *cts, *ipnm, *pidx)));
    info.cts = *cts;
    info.ipnm = *ipnm;
    info.pidx = *pidx;
    // Two pucks in one group on the same slot would both apply one joint's torque.
    for (const auto& other : pucks_)
      if ((other.id <= 4) == (id <= 4) && other.pidx == info.pidx)
        return std::unexpected(fault(fmt::format("pucks {} and {} both have PIDX {}", other.id, id, info.pidx)));
    pucks_.push_back(info);
  }
  state_.lifecycle = ArmLifecycle::Configured;
  state_.fault.clear();
  return {};
}

std::expected<void, std::string> WamDriver::read_positions(Eigen::VectorXd& q) {
  if (auto s = bus_.send(puck::encode_get(to_group(puck::kGroupWam), pid(Property::P))); !s)
    return std::unexpected(s.error());
  Eigen::VectorXd motor = Eigen::VectorXd::Zero(dof());
  std::vector<bool> seen(dof(), false);
  int got = 0;
  const TimePoint deadline = clock_.now() + config_.reply_timeout;
  while (got < dof()) {
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - clock_.now());
    auto rx = bus_.receive(std::max(left, std::chrono::microseconds(0)));
    if (!rx) return std::unexpected(rx.error());
    if (!*rx) break;
    auto addr = puck::decode_id(**rx);
    auto counts = puck::decode_position(**rx);
    if (!addr || !counts || !addr->group || addr->to != puck::kGroupPosition) {
      ++counters_.bad_frames;
      continue;
    }
    int joint = -1;
    for (int i = 0; i < dof(); ++i)
      if (config_.puck_ids[i] == addr->from) joint = i;
    if (joint < 0 || seen[joint]) {
      ++counters_.bad_frames;
      continue;
    }
    seen[joint] = true;
    ++got;
    motor[joint] = *counts * 2.0 * std::numbers::pi / pucks_[joint].cts;
  }
  if (got < dof()) {
    counters_.missing_replies += dof() - got;
    return std::unexpected(fmt::format("{} of {} position replies missing", dof() - got, dof()));
  }
  q = m2jp_ * motor;
  return {};
}

std::expected<void, std::string> WamDriver::send_torques(const Eigen::VectorXd& joint_torque) {
  // Joint torque tau = j2mp^T * motor torque, so motor torque = m2jp^T * tau.
  const Eigen::VectorXd motor = m2jp_.transpose() * joint_torque;
  std::array<int32_t, 4> lower{}, upper{};
  bool has_upper = false;
  for (int i = 0; i < dof(); ++i) {
    const double counts = std::round(motor[i] * pucks_[i].ipnm);
    if (std::abs(counts) > puck::kMaxPackedTorque) ++counters_.saturated_torques;
    const int32_t c = static_cast<int32_t>(std::clamp<double>(counts, -puck::kMaxPackedTorque, puck::kMaxPackedTorque));
    if (pucks_[i].id <= 4) {
      lower[pucks_[i].pidx - 1] = c;
    } else {
      upper[pucks_[i].pidx - 1] = c;
      has_upper = true;
    }
  }
  const int t = pid(Property::T);
  if (auto s = bus_.send(puck::encode_packed_torques(to_group(puck::kGroupLowerWam), t, lower)); !s)
    return std::unexpected(s.error());
  if (has_upper)
    if (auto s = bus_.send(puck::encode_packed_torques(to_group(puck::kGroupUpperWam), t, upper)); !s)
      return std::unexpected(s.error());
  return {};
}

std::expected<void, std::string> WamDriver::send_zero_torques() {
  if (pucks_.size() != static_cast<size_t>(dof())) return {};
  return send_torques(Eigen::VectorXd::Zero(dof()));
}

std::expected<void, std::string> WamDriver::activate() {
  if (state_.lifecycle != ArmLifecycle::Configured)
    return std::unexpected(fmt::format("{}: activate: configure first", config_.name));
  Eigen::VectorXd q;
  if (auto r = read_positions(q); !r) return std::unexpected(fault(r.error()));
  state_.q.assign(q.data(), q.data() + q.size());
  state_.qd.assign(dof(), 0.0);
  state_.time = clock_.now();
  command_ = ArmCommand{state_.time, state_.q, std::vector<double>(dof(), 0.0), std::vector<double>(dof(), 0.0)};
  command_time_ = state_.time;
  if (auto s = send_zero_torques(); !s) return std::unexpected(fault(s.error()));
  if (auto s = bus_.send(puck::encode_set(to_group(puck::kGroupWam), pid(Property::MODE),
                                          static_cast<int32_t>(puck::PuckMode::Torque)));
      !s)
    return std::unexpected(fault(s.error()));
  last_cycle_.reset();
  missed_cycles_ = 0;
  state_.lifecycle = ArmLifecycle::Active;
  return {};
}

std::expected<void, std::string> WamDriver::write(const ArmCommand& c) {
  const auto n = static_cast<size_t>(dof());
  bool ok = c.q.size() == n && (c.qd.empty() || c.qd.size() == n) && (c.qdd.empty() || c.qdd.size() == n);
  for (size_t i = 0; ok && i < c.q.size(); ++i) ok = std::isfinite(c.q[i]);
  for (double v : c.qd) ok = ok && std::isfinite(v);
  for (double v : c.qdd) ok = ok && std::isfinite(v);
  if (!ok) {
    ++counters_.rejected_commands;
    return std::unexpected(fmt::format("{}: command rejected: needs {} finite joint values", config_.name, n));
  }
  command_ = c;
  if (command_.qd.empty()) command_.qd.assign(n, 0.0);
  if (command_.qdd.empty()) command_.qdd.assign(n, 0.0);
  // Joint limits and speed limits are enforced here, whatever the caller computed.
  for (size_t i = 0; i < n; ++i) {
    command_.q[i] = std::clamp(command_.q[i], config_.joint_min[i], config_.joint_max[i]);
    command_.qd[i] = std::clamp(command_.qd[i], -config_.joint_speed_max[i], config_.joint_speed_max[i]);
    if (command_.q[i] == config_.joint_min[i] || command_.q[i] == config_.joint_max[i]) command_.qd[i] = 0.0;
  }
  command_time_ = clock_.now();
  holding_ = false;
  return {};
}

std::expected<ArmState, std::string> WamDriver::cycle() {
  if (state_.lifecycle != ArmLifecycle::Active)
    return std::unexpected(fmt::format("{}: cycle: not active ({})", config_.name,
                                       state_.fault.empty() ? "activate first" : state_.fault));
  const TimePoint now = clock_.now();
  ++counters_.cycles;
  Eigen::VectorXd q;
  if (auto r = read_positions(q); !r) {
    if (++missed_cycles_ >= config_.max_missed_cycles) return std::unexpected(fault(r.error()));
    // One late reply is no reason to stop the arm, but no torque is computed blind.
    (void)send_zero_torques();
    state_.stale = true;
    return state_;
  }
  missed_cycles_ = 0;
  state_.stale = false;
  const int n = dof();
  const double dt = last_cycle_ ? seconds(now - *last_cycle_) : 0.0;
  for (int i = 0; i < n; ++i) {
    if (dt > 0) {
      const double v = (q[i] - state_.q[i]) / dt;
      state_.qd[i] += 0.5 * (v - state_.qd[i]);   // light low-pass: counts are quantised
    }
    state_.q[i] = q[i];
  }
  last_cycle_ = now;
  state_.time = now;

  if (!holding_ && command_time_ && now - *command_time_ > config_.watchdog) {
    // No fresh set-point: hold where the arm is rather than chase a stale target.
    holding_ = true;
    ++counters_.watchdog_holds;
    command_.q = state_.q;
    command_.qd.assign(n, 0.0);
    command_.qdd.assign(n, 0.0);
  }
  const double w = 2.0 * std::numbers::pi * config_.bandwidth_hz;
  Eigen::VectorXd tau(n);
  for (int i = 0; i < n; ++i) {
    const double e = command_.q[i] - state_.q[i];
    const double ed = command_.qd[i] - state_.qd[i];
    tau[i] = config_.inertia[i] * (command_.qdd[i] + w * w * e + 2.0 * w * ed) + config_.damping[i] * command_.qd[i];
  }
  if (auto s = send_torques(tau); !s) return std::unexpected(fault(s.error()));
  return state_;
}

std::expected<void, std::string> WamDriver::deactivate() {
  if (state_.lifecycle != ArmLifecycle::Active) return {};
  auto z = send_zero_torques();
  auto m = bus_.send(puck::encode_set(to_group(puck::kGroupWam), pid(Property::MODE),
                                      static_cast<int32_t>(puck::PuckMode::Idle)));
  state_.lifecycle = ArmLifecycle::Configured;
  if (!z) return std::unexpected(z.error());
  if (!m) return std::unexpected(m.error());
  return {};
}

}  // namespace pd::drivers
