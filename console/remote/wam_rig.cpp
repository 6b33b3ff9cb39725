#include "console/remote/wam_rig.h"

#include <fmt/format.h>

#include "drivers/can/socketcan_bus.h"

namespace pd::remote {

geo::ChainKinematics wam_camera_kinematics(const drivers::WamModel& model, const drivers::WamConfig& config,
                                           const Eigen::Isometry3d& T_forearm_camera) {
  std::vector<geo::ChainJoint> chain;
  for (int i = 0; i < 4; ++i) {
    const auto& l = model.links[static_cast<size_t>(i)];
    chain.push_back({l.alpha, l.a, l.d, config.joint_min[static_cast<size_t>(i)] + config.soft_limit_margin,
                     config.joint_max[static_cast<size_t>(i)] - config.soft_limit_margin});
  }
  // Reach: shoulder to elbow to the camera, stretched out.
  double reach = 0;
  for (const auto& l : model.links) reach += std::hypot(l.a, l.d);
  return geo::ChainKinematics(std::move(chain), model.dof(), model.T_world_base, T_forearm_camera, reach);
}

std::expected<std::unique_ptr<WamRig>, std::string> open_wam_rig(const WamRigOptions& o, Clock& clock) {
  auto r = std::make_unique<WamRig>();
  drivers::WamModel model;
  if (o.arm == "wam4") {
    r->config = drivers::WamConfig::wam4();
    model = drivers::WamModel::wam4();
  } else if (o.arm == "wam7") {
    r->config = drivers::WamConfig::wam7();
    model = drivers::WamModel::wam7();
  } else {
    return std::unexpected(fmt::format("arm '{}': expected wam4 or wam7", o.arm));
  }
  // The safety puck cuts power after 50 ms without position replies: three cycles must fit.
  if (!(o.control_hz >= kMinControlHz && o.control_hz <= 1000))
    return std::unexpected(fmt::format("control rate {} Hz: expected {} to 1000 (the safety system's heartbeat)", o.control_hz,
                                       kMinControlHz));
  if (o.control_hz != 500) {
    using us = std::chrono::microseconds;
    const us period(static_cast<int64_t>(1e6 / o.control_hz));
    r->config.period = period;
    // A machine too slow for 500 Hz is slow to answer too: most of the cycle for the replies.
    r->config.reply_timeout = us(period.count() * 7 / 10);
    r->config.watchdog = std::max<std::chrono::milliseconds>(r->config.watchdog, std::chrono::duration_cast<std::chrono::milliseconds>(10 * period));
    r->config.probe_timeout = std::max<std::chrono::milliseconds>(r->config.probe_timeout, std::chrono::duration_cast<std::chrono::milliseconds>(5 * period));
    // The joint controller is discrete: its bandwidth must stay far below the cycle rate
    // (12 Hz at 500 Hz), or it rings and the safety system trips on the torques.
    r->config.bandwidth_hz = std::min(r->config.bandwidth_hz, o.control_hz / 40.0);
  }
  r->kinematics = std::make_unique<geo::ChainKinematics>(
      wam_camera_kinematics(model, r->config, drivers::default_elbow_camera_mount()));
  auto bus = drivers::SocketCanBus::open(o.can_interface);
  if (!bus) return std::unexpected(fmt::format("CAN {}: {}", o.can_interface, bus.error()));
  r->bus = std::move(*bus);
  r->wam = std::make_unique<drivers::WamDriver>(*r->bus, clock, r->config);
  drivers::V4l2Request req;
  req.width = o.width;
  req.height = o.height;
  auto cam = drivers::V4l2Source::open(drivers::resolve_v4l2_name(o.camera_device), req);
  if (!cam) return std::unexpected(fmt::format("camera {}: {}", o.camera_device, cam.error()));
  r->camera_source = std::move(*cam);
  r->camera = geo::CameraIntrinsics::elbow_camera(r->camera_source->width(), r->camera_source->height());
  r->camera_driver = std::make_unique<drivers::CameraDriver>(*r->camera_source, 0);
  return r;
}

}  // namespace pd::remote
