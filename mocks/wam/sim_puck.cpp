#include "mocks/wam/sim_puck.h"

#include "firmware_iface/puck_protocol.h"

namespace pd::mocks {

namespace puck = fw::puck;
using puck::Property;

namespace {
int pid(Property p) { return puck::property_id(p); }
}  // namespace

SimPuck::SimPuck(SimPuckSpec spec) : spec_(spec) {
  props_[pid(Property::VERS)] = spec.firmware;
  props_[pid(Property::ROLE)] = 0;
  props_[pid(Property::SN)] = 4000 + spec.id;
  props_[pid(Property::ID)] = spec.id;
  props_[pid(Property::ERROR)] = 0;
  props_[pid(Property::STAT)] = static_cast<int32_t>(puck::PuckStatus::Reset);
  props_[pid(Property::MODE)] = static_cast<int32_t>(puck::PuckMode::Idle);
  props_[pid(Property::T)] = 0;
  props_[pid(Property::MT)] = 8191;
  props_[pid(Property::V)] = 0;
  props_[pid(Property::P)] = 0;
  props_[pid(Property::CTS)] = spec.cts;
  props_[pid(Property::PIDX)] = spec.pidx;
  props_[pid(Property::IPNM)] = spec.ipnm;
  props_[pid(Property::JP)] = 0;
}

bool SimPuck::awake() const { return props_.at(pid(Property::STAT)) == static_cast<int32_t>(puck::PuckStatus::Ready); }
puck::PuckMode SimPuck::mode() const { return static_cast<puck::PuckMode>(props_.at(pid(Property::MODE))); }
int32_t SimPuck::get(Property p) const { return props_.at(pid(p)); }
void SimPuck::set_position_counts(int32_t counts) { props_[pid(Property::P)] = counts; }

double SimPuck::motor_torque() const {
  if (!awake() || mode() != puck::PuckMode::Torque) return 0.0;
  return static_cast<double>(props_.at(pid(Property::T))) / spec_.ipnm;
}

bool SimPuck::in_group(int group) const {
  if (group == puck::kGroupBroadcast || group == puck::kGroupWam) return spec_.id >= 1 && spec_.id <= 7;
  if (group == puck::kGroupLowerWam) return spec_.id >= 1 && spec_.id <= 4;
  if (group == puck::kGroupUpperWam) return spec_.id >= 5 && spec_.id <= 7;
  return false;
}

void SimPuck::on_frame(const fw::CanFrame& f, std::vector<fw::CanFrame>& replies) {
  auto addr = puck::decode_id(f);
  if (!addr) return;   // not puck traffic (extended or error frame): ignore, as a puck does
  if (addr->from != puck::kHostId) return;   // another puck's reply
  if (addr->group ? !in_group(addr->to) : addr->to != spec_.id) return;
  const puck::Address to_host{spec_.id, puck::kHostId, false};

  if (f.len == 1) {   // GET
    auto prop = puck::decode_get(f);
    if (!prop) {
      ++bad_frames_;
      return;
    }
    if (!awake()) return;   // a puck in reset has its CAN logic asleep
    if (*prop == pid(Property::P) && addr->group) {
      if (auto r = puck::encode_position({spec_.id, puck::kGroupPosition, true}, props_[*prop])) replies.push_back(*r);
      return;
    }
    auto it = props_.find(*prop);
    if (it == props_.end()) {
      ++bad_frames_;
      return;
    }
    replies.push_back(puck::encode_set(to_host, *prop, it->second));
    return;
  }
  if (f.len == 8 && addr->group && (addr->to == puck::kGroupLowerWam || addr->to == puck::kGroupUpperWam)) {
    auto packed = puck::decode_packed_torques(f);
    if (!packed || packed->property_id != pid(Property::T)) {
      ++bad_frames_;
      return;
    }
    if (awake()) props_[pid(Property::T)] = packed->torques[spec_.pidx - 1];
    return;
  }
  auto set = puck::decode_set(f);
  if (!set) {
    ++bad_frames_;
    return;
  }
  if (set->property_id == pid(Property::STAT)) {
    if (set->value == static_cast<int32_t>(puck::PuckStatus::Ready)) props_[set->property_id] = set->value;
    else if (set->value == static_cast<int32_t>(puck::PuckStatus::Reset)) props_[set->property_id] = set->value;
    else ++bad_frames_;
    return;
  }
  if (!awake()) return;
  if (set->property_id == pid(Property::MODE)) {
    const auto m = static_cast<puck::PuckMode>(set->value);
    if (m != puck::PuckMode::Idle && m != puck::PuckMode::Torque && m != puck::PuckMode::Pid &&
        m != puck::PuckMode::Velocity && m != puck::PuckMode::Trapezoidal) {
      ++bad_frames_;
      return;
    }
    if (m == puck::PuckMode::Idle) props_[pid(Property::T)] = 0;
  }
  // Read-only properties: a real puck ignores writes to them.
  if (set->property_id == pid(Property::VERS) || set->property_id == pid(Property::SN) ||
      set->property_id == pid(Property::P) || !props_.contains(set->property_id)) {
    ++bad_frames_;
    return;
  }
  props_[set->property_id] = set->value;
}

}  // namespace pd::mocks
