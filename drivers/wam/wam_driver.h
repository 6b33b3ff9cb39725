#pragma once
// The WAM over a CanBus, speaking the Barrett puck protocol through firmware_iface.
//
// States (WamState), in order: Discover (which pucks answer, which are in RESET) -> Wake
// (STAT=READY one puck at a time, then wait) -> Configure (firmware tables, CTS, IPNM, PIDX,
// the safety puck's limits) -> Ready -> Active (torque mode, the cycle running) -> Fault.
// configure() runs the first three, activate() enters Active, any bus trouble, missing
// puck or safety stop enters Fault: zero torque, pucks idled, the reason kept.
//
// In Active each cycle reads the positions (GET P to the WAM group), runs the set-point
// limiter and a computed-torque joint controller with gravity compensation, and sends
// packed torques. Motor power is the safety puck's: until it is ACTIVE (Shift-Activate at
// the pendant) the driver holds where the arm is and `powered` is false; once powered it
// holds until the commands come within `engage_tolerance` of where the arm is.
#include <deque>
#include <functional>
#include <optional>

#include <Eigen/Core>

#include "drivers/can/can_bus.h"
#include "drivers/clock.h"
#include "drivers/wam/arm.h"
#include "drivers/wam/setpoint_limiter.h"
#include "drivers/wam/wam_config.h"
#include "firmware_iface/can_frame.h"
#include "firmware_iface/puck_properties.h"

namespace pd::drivers {

enum class WamState { Discover, Wake, Configure, Ready, Active, Fault };
const char* wam_state_name(WamState s);

struct PuckInfo {
  int id = 0;
  int firmware = 0;   // VERS
  fw::puck::Firmware table = fw::puck::Firmware::Motor145;
  int role = 0;       // ROLE
  bool was_asleep = false;
  int cts = 0;        // encoder counts per motor revolution
  int ipnm = 0;       // torque counts per motor Nm
  int pidx = 0;       // slot in the packed-torque frame, 1..4
};

struct SafetyInfo {
  bool present = false;
  int firmware = 0;
  int32_t mode = -1;       // fw::puck::SafetyMode, -1 before the first read
  std::string pendant;     // what PEN said at the last fault
};

// Barrett's default torque scaling, for firmware that has no IPNM property.
constexpr int kDefaultIpnm = 2700;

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
  ArmCounters counters() const override {
    ArmCounters c = counters_;
    c.bus_rx_overflows = bus_.counters().rx_overflows;
    return c;
  }

  WamState wam_state() const { return wam_state_; }
  const std::vector<PuckInfo>& pucks() const { return pucks_; }
  const SafetyInfo& safety() const { return safety_; }
  const WamConfig& config() const { return config_; }
  // The set-point the controller is tracking (joint space).
  const Eigen::VectorXd& setpoint() const { return limiter_.position(); }
  bool holding() const { return holding_; }

 private:
  using FrameHandler = std::function<bool(const fw::CanFrame&)>;   // true: consumed
  std::expected<void, std::string> validate_config() const;
  std::expected<void, std::string> discover(std::vector<int>& asleep);
  std::expected<void, std::string> wake(const std::vector<int>& asleep);
  std::expected<void, std::string> configure_pucks();
  std::expected<void, std::string> configure_safety();
  // Receives until `done` or the deadline; error frames are handled on the way.
  std::expected<void, std::string> pump(TimePoint deadline, const FrameHandler& handle, const std::function<bool()>& done);
  std::expected<int32_t, std::string> get_property(int node, fw::puck::Firmware table, fw::puck::Property p,
                                                   std::chrono::microseconds timeout = std::chrono::milliseconds(50));
  std::expected<void, std::string> set_property(int node, fw::puck::Firmware table, fw::puck::Property p, int32_t v);
  std::expected<void, std::string> read_positions(Eigen::VectorXd& q, bool poll_safety);
  std::expected<void, std::string> send_torques(const Eigen::VectorXd& joint_torque);
  std::expected<void, std::string> send_zero_torques();
  std::expected<void, std::string> safety_changed(int32_t mode);
  bool handle_error_frame(const fw::CanFrame& f);
  std::string fault(std::string why);

  CanBus& bus_;
  Clock& clock_;
  WamConfig config_;
  Eigen::MatrixXd m2jp_;
  SetpointLimiter limiter_;
  std::vector<PuckInfo> pucks_;
  SafetyInfo safety_;
  int p_id_ = 0, t_id_ = 0, mode_id_ = 0;   // the group-wide property ids (one firmware table)
  WamState wam_state_ = WamState::Discover;
  ArmState state_;
  ArmCounters counters_;
  ArmCommand command_;
  std::optional<TimePoint> command_time_;
  bool holding_ = false;
  bool bus_off_ = false;
  bool safety_stopped_ = false;   // the safety system cut the power while we were driving
  std::string bus_trouble_;
  int missed_cycles_ = 0;
  static constexpr size_t kMissWindow = 50;
  std::deque<bool> miss_history_;       // the last cycles: true where replies were missing
  static constexpr int kMaxMissedSafetyPolls = 3;
  int safety_missed_polls_ = 0;
  bool engaged_ = false;                // the commands have come to the arm since power-on
  std::optional<TimePoint> last_cycle_;
  TimePoint next_safety_poll_{};
};

}  // namespace pd::drivers
