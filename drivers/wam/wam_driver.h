#pragma once
// The WAM over a CanBus, speaking the Barrett puck protocol through firmware_iface.
// Lifecycle: configure (wake and probe pucks) -> activate (torque mode) -> cycle ... ->
// deactivate. Any bus trouble moves it to Fault: zero torque, pucks idled, reason kept.
#include <optional>

#include <Eigen/Core>

#include "drivers/can/can_bus.h"
#include "drivers/clock.h"
#include "drivers/wam/arm.h"
#include "drivers/wam/wam_config.h"

namespace pd::drivers {

struct PuckInfo {
  int id = 0;
  int firmware = 0;   // VERS
  int cts = 0;        // encoder counts per motor revolution
  int ipnm = 0;       // torque counts per motor Nm
  int pidx = 0;       // slot in the packed-torque frame, 1..4
};

class WamDriver final : public Arm {
 public:
  WamDriver(CanBus& bus, Clock& clock, WamConfig config);
  int dof() const override { return static_cast<int>(config_.puck_ids.size()); }
  std::expected<void, std::string> configure() override;
  std::expected<void, std::string> activate() override;
  std::expected<ArmState, std::string> cycle() override;
  std::expected<void, std::string> write(const ArmCommand& command) override;
  std::expected<void, std::string> deactivate() override;
  ArmState state() const override { return state_; }
  ArmCounters counters() const override { return counters_; }
  const std::vector<PuckInfo>& pucks() const { return pucks_; }

 private:
  std::expected<void, std::string> validate_config() const;
  std::expected<int32_t, std::string> get_property(int puck, int property_id);
  std::expected<void, std::string> read_positions(Eigen::VectorXd& q);
  std::expected<void, std::string> send_torques(const Eigen::VectorXd& joint_torque);
  std::expected<void, std::string> send_zero_torques();
  std::string fault(std::string why);

  CanBus& bus_;
  Clock& clock_;
  WamConfig config_;
  Eigen::MatrixXd m2jp_;
  std::vector<PuckInfo> pucks_;
  ArmState state_;
  ArmCounters counters_;
  ArmCommand command_;
  std::optional<TimePoint> command_time_;
  bool holding_ = false;
  int missed_cycles_ = 0;
  std::optional<TimePoint> last_cycle_;
};

}  // namespace pd::drivers
