#pragma once
// One simulated Barrett motor puck: property storage, STAT and MODE semantics, answers to
// GET/SET, position replies to the WAM group's GET P, and its slot of packed torques.
#include <map>

#include "firmware_iface/puck_properties.h"
#include "mocks/wam/sim_can_bus.h"

namespace pd::mocks {

struct SimPuckSpec {
  int id = 1;
  int firmware = 200;    // VERS
  int cts = 4096;
  int ipnm = 2700;
  int pidx = 1;          // 1..4
};

class SimPuck final : public SimCanNode {
 public:
  explicit SimPuck(SimPuckSpec spec);
  void on_frame(const fw::CanFrame& frame, std::vector<fw::CanFrame>& replies) override;

  int id() const { return spec_.id; }
  bool awake() const;
  fw::puck::PuckMode mode() const;
  // Commanded motor torque (Nm) when in torque mode, else zero.
  double motor_torque() const;
  void set_position_counts(int32_t counts);
  int32_t get(fw::puck::Property p) const;
  uint64_t bad_frames() const { return bad_frames_; }

 private:
  bool in_group(int group) const;
  SimPuckSpec spec_;
  std::map<int, int32_t> props_;   // by wire id
  uint64_t bad_frames_ = 0;
};

}  // namespace pd::mocks
