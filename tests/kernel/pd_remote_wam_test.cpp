// Runs inside the QEMU guest (tests/kernel/run_vm.sh): pd-remote on its real backends, as on
// the rig, against a real kernel: the WAM driver on vcan0, where pd-mockd serves the mock
// WAM's pucks from another process, and the camera on vivid's V4L2 capture node. This test
// is the console, over the authenticated network link on loopback: it must see the arm's
// state and frames, move the elbow camera by commands, and find the arm held once it goes.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <thread>

#include <fmt/format.h>

#include "console/remote/wam_rig.h"
#include "core/link/codec.h"
#include "core/link/curve_keys.h"
#include "core/link/frame_codec.h"
#include "core/link/zmq_link.h"
#include "drivers/v4l2/v4l2_source.h"

namespace pd {
namespace {

using namespace std::chrono_literals;

pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::freopen(log.c_str(), "w", stderr);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

std::string read_file(const std::string& p) {
  std::ifstream f(p);
  return {std::istreambuf_iterator<char>(f), {}};
}

std::string vivid_capture_node() {
  for (int i = 0; i < 16; ++i) {
    const std::string p = "/dev/video" + std::to_string(i);
    auto info = drivers::query_v4l2(p);
    if (info && info->driver == "vivid" && info->capture && info->streaming) return p;
  }
  return {};
}

TEST(PdRemoteOnRealBackends, TheConsoleSeesTheArmAndItsFramesMovesTheElbowCameraAndTheArmHoldsWhenItGoes) {
  ASSERT_EQ(::access("/tools/pd-remote", X_OK), 0) << "pd-remote not in the guest";
  ASSERT_EQ(::access("/tools/pd-mockd", X_OK), 0) << "pd-mockd not in the guest";
  ASSERT_EQ(std::system("ip link set lo up"), 0) << "the guest's loopback (the link runs on it)";
  const std::string camera = vivid_capture_node();
  ASSERT_FALSE(camera.empty()) << "no vivid capture node";
  auto remote_keys = link::generate_keypair(), console_keys = link::generate_keypair();
  ASSERT_TRUE(remote_keys && console_keys);
  ASSERT_TRUE(link::write_keypair("/tmp/remote", *remote_keys, true));
  ASSERT_TRUE(link::write_keypair("/tmp/console", *console_keys, true));
  // No reconstruction: vivid's test pattern has nothing to map, and the emulated CPU is slow.
  { std::ofstream("/tmp/rig.json") << R"({"recon": {"enabled": false}})"; }

  // The person at the rig powers the motors at the pendant once the arm is awake.
  const pid_t mockd = spawn({"/tools/pd-mockd", "--bus", "socketcan:vcan0", "--arm", "wam4", "--duration", "120",
                             "--activate-after", "8"},
                            "/tmp/mockd.log");
  // The emulated CPU keeps 50 Hz, not the rig's 500.
  const pid_t remote = spawn({"/tools/pd-remote", "--key", "/tmp/remote.key", "--allow", "/tmp/console.pub", "--listen",
                              "tcp://127.0.0.1:5570", "--can", "vcan0", "--arm", "wam4", "--camera", camera,
                              "--control-hz", "50", "--config", "/tmp/rig.json", "--trace", "/tmp/trace.csv",
                              "--status-every", "0", "--duration", "100"},
                             "/tmp/remote.log");
  ASSERT_GT(mockd, 0);
  ASSERT_GT(remote, 0);

  SteadyClock clock;
  link::NetworkConfig c;
  c.endpoint = "tcp://127.0.0.1:5570";
  c.keys = *console_keys;
  c.server_public_key = remote_keys->public_key;
  c.program = "guest-console";
  auto console = link::ZmqLink::open(link::LinkRole::Operator, c, clock);
  ASSERT_TRUE(console) << console.error();
  std::optional<link::msg::ArmState> state;
  int frames = 0;
  std::vector<uint8_t> rgb;
  auto take = [&] {
    for (auto& e : (*console)->receive()) {
      if (e.has_arm_state() && e.arm_state().has_camera_pose()) state = e.arm_state();
      if (e.has_frame() && link::frame_pixels(e.frame(), rgb)) ++frames;
    }
  };
  // The pucks wake and the arm is configured (seconds on an emulated CPU) before it reports.
  const auto until = std::chrono::steady_clock::now() + 90s;
  while (std::chrono::steady_clock::now() < until &&
         !(state && state->lifecycle() == "active" && state->powered() && frames > 0)) {
    take();
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(state) << "no arm state from pd-remote\n" << read_file("/tmp/remote.log");
  ASSERT_EQ(state->lifecycle(), "active") << state->fault() << "\n" << read_file("/tmp/remote.log");
  ASSERT_TRUE(state->powered()) << "the pendant's Shift-Activate never powered the motors\n" << read_file("/tmp/mockd.log");
  ASSERT_GT(frames, 0) << "no decodable frame from vivid through pd-remote\n" << read_file("/tmp/remote.log");
  ASSERT_EQ(state->q_size(), 4);

  // A pose the elbow camera can take: the shoulder turned 0.15 rad from where the arm is.
  const auto kin = remote::wam_camera_kinematics(drivers::WamModel::wam4(), drivers::WamConfig::wam4(),
                                                 drivers::default_elbow_camera_mount());
  std::vector<double> q(state->q().begin(), state->q().end());
  const geo::Pose start = link::from_msg(state->camera_pose());
  EXPECT_LT((kin.camera_pose(q).translation() - start.translation()).norm(), 1e-6) << "the same kinematics";
  // The folded arm rests on its stops: the target is off them, inside the driver's soft limits.
  const auto config = drivers::WamConfig::wam4();
  for (size_t j = 0; j < q.size(); ++j)
    q[j] = std::clamp(q[j], config.joint_min[j] + config.soft_limit_margin + 0.05,
                      config.joint_max[j] - config.soft_limit_margin - 0.05);
  q[0] += 0.15;
  const geo::Pose target = kin.camera_pose(q);
  const double distance = (target.translation() - start.translation()).norm();
  ASSERT_GT(distance, 0.03);
  uint64_t seq = 0;
  for (auto t = std::chrono::steady_clock::now(); std::chrono::steady_clock::now() < t + 8s;) {
    link::msg::Envelope e;
    e.mutable_command()->set_sequence(++seq);
    *e.mutable_command()->mutable_desired_camera() = link::to_msg(target);
    (*console)->send(std::move(e));
    take();
    std::this_thread::sleep_for(20ms);
  }
  const geo::Pose reached = link::from_msg(state->camera_pose());
  const double error = (reached.translation() - target.translation()).norm();

  // The console goes: the remote holds the arm where it is.
  console->reset();
  std::this_thread::sleep_for(3s);
  ::kill(remote, SIGTERM);
  int status = 0;
  ::waitpid(remote, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << read_file("/tmp/remote.log");
  EXPECT_LT(error, 0.01) << "the camera went " << (reached.translation() - start.translation()).norm() << " m of "
                         << distance << " (arm " << state->lifecycle() << " " << state->fault() << ", command "
                         << state->last_command_sequence() << " of " << seq << ")\n"
                         << read_file("/tmp/remote.log");
  ::kill(mockd, SIGTERM);
  ::waitpid(mockd, nullptr, 0);
  // The trace's last rows: the link down, a hold counted, the camera still.
  std::ifstream trace("/tmp/trace.csv");
  std::string line, last, earlier;
  std::vector<std::string> rows;
  while (std::getline(trace, line)) rows.push_back(line);
  ASSERT_GT(rows.size(), 100u);
  int64_t t1, t2;
  int up1, up2;
  unsigned long holds1, holds2, c1, c2;
  double x1, y1, z1, x2, y2, z2;
  ASSERT_EQ(std::sscanf(rows[rows.size() - 50].c_str(), "%ld,%d,%lu,%lu,%lf,%lf,%lf", &t1, &up1, &holds1, &c1, &x1, &y1, &z1), 7);
  ASSERT_EQ(std::sscanf(rows.back().c_str(), "%ld,%d,%lu,%lu,%lf,%lf,%lf", &t2, &up2, &holds2, &c2, &x2, &y2, &z2), 7);
  EXPECT_EQ(up2, 0);
  EXPECT_GE(holds2, 1u);
  EXPECT_LT(std::hypot(x2 - x1, y2 - y1, z2 - z1), 0.001) << "the arm moved after its console went";
}

}  // namespace
}  // namespace pd
