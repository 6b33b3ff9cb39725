#pragma once
// The real remote rig: the WAM on a SocketCAN interface (Barrett's pucks, or pd-mockd serving
// the mock ones on a vcan interface) and the elbow camera on V4L2, with the camera's
// kinematics from the WAM's published DH model and the camera's mount on the forearm.
#include <expected>
#include <memory>
#include <string>

#include "core/geometry/camera_model.h"
#include "core/geometry/chain_kinematics.h"
#include "drivers/camera/camera_driver.h"
#include "drivers/can/can_bus.h"
#include "drivers/v4l2/v4l2_source.h"
#include "drivers/wam/wam_config.h"
#include "drivers/wam/wam_driver.h"
#include "drivers/wam/wam_model.h"

namespace pd::remote {

// The elbow camera's pose from the WAM's joints: the chain to the forearm (link 4), the
// camera mounted on it, the joint limits the driver keeps (its soft margin inside the stops).
geo::ChainKinematics wam_camera_kinematics(const drivers::WamModel& model, const drivers::WamConfig& config,
                                           const Eigen::Isometry3d& T_forearm_camera);

// The slowest control rate the WAM's safety system lets run: it cuts motor power after 50 ms
// without position replies, and three cycles must fit in that.
constexpr double kMinControlHz = 60;

struct WamRigOptions {
  std::string can_interface;   // e.g. can0
  std::string arm = "wam4";    // wam4 or wam7
  std::string camera_device;   // /dev/videoN or a /dev/v4l/by-id name
  int width = 640, height = 480;
  // The WAM's control rate: 500 Hz on the rig's computer; lower where the machine cannot keep
  // it (an emulated guest), with the reply timeout and the watchdog scaled to match.
  double control_hz = 500;
};

struct WamRig {
  drivers::WamConfig config;
  std::unique_ptr<geo::ChainKinematics> kinematics;
  std::unique_ptr<drivers::CanBus> bus;
  std::unique_ptr<drivers::WamDriver> wam;
  std::unique_ptr<drivers::V4l2Source> camera_source;
  std::unique_ptr<drivers::CameraDriver> camera_driver;
  geo::CameraIntrinsics camera;   // the elbow camera's nominal lens at the size the device gives
};

// Opens the bus and the camera; fails naming which and why (nothing is moved: the arm wakes
// only in RemoteSite::start()).
std::expected<std::unique_ptr<WamRig>, std::string> open_wam_rig(const WamRigOptions& options, Clock& clock);

}  // namespace pd::remote
