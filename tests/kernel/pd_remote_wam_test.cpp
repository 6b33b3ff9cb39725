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
#include "tests/kernel/vivid_node.h"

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

using test::vivid_capture_node;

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

  // The emulated CPU keeps 60 Hz (the slowest the safety system allows), not the rig's 500,
  // and its stalls under a loaded host run past the safety puck's 50 ms heartbeat (three
  // cycles) now and then: the mock's safety puck waits 250 ms here.
  const pid_t mockd = spawn({"/tools/pd-mockd", "--bus", "socketcan:vcan0", "--arm", "wam4", "--duration", "300",
                             "--heartbeat-ms", "250"},
                            "/tmp/mockd.log");
  const pid_t remote = spawn({"/tools/pd-remote", "--key", "/tmp/remote.key", "--allow", "/tmp/console.pub", "--listen",
                              "tcp://127.0.0.1:5570", "--can", "vcan0", "--arm", "wam4", "--camera", camera,
                              "--control-hz", "60", "--config", "/tmp/rig.json", "--trace", "/tmp/trace.csv",
                              "--status-every", "0", "--duration", "250"},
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
  // The pucks wake and the arm is configured (seconds on an emulated CPU) before it reports;
  // then the person at the rig powers the motors at the pendant (pd-mockd's SIGUSR1), again
  // if the first press came too early.
  const auto until = std::chrono::steady_clock::now() + 120s;
  auto pressed = std::chrono::steady_clock::now() - 10s;
  while (std::chrono::steady_clock::now() < until &&
         !(state && state->lifecycle() == "active" && state->powered() && frames > 0)) {
    take();
    if (state && state->lifecycle() == "active" && !state->powered() && std::chrono::steady_clock::now() - pressed > 3s) {
      ::kill(mockd, SIGUSR1);
      pressed = std::chrono::steady_clock::now();
    }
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
  auto command = [&](const geo::Pose& p, std::chrono::milliseconds how_long) {
    for (auto t = std::chrono::steady_clock::now(); std::chrono::steady_clock::now() < t + how_long;) {
      link::msg::Envelope e;
      e.mutable_command()->set_sequence(++seq);
      *e.mutable_command()->mutable_desired_camera() = link::to_msg(p);
      (*console)->send(std::move(e));
      take();
      std::this_thread::sleep_for(20ms);
    }
  };
  // As a console does: first where the arm is (the remote follows only from there after
  // power-on), then where the operator wants it.
  command(start, 500ms);
  command(target, 8000ms);
  const geo::Pose reached = link::from_msg(state->camera_pose());
  const double error = (reached.translation() - target.translation()).norm();
  // On the way back, the console goes mid-move: the arm must stop there.
  command(start, 300ms);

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
  // The trace: moving when the link went down, then stopped within a short braking distance,
  // and still from half a second on.
  struct Row {
    int64_t t;
    int up;
    unsigned long holds, commands;
    double x, y, z;
  };
  std::vector<Row> rows;
  std::ifstream trace("/tmp/trace.csv");
  for (std::string line; std::getline(trace, line);) {
    Row r{};
    if (std::sscanf(line.c_str(), "%ld,%d,%lu,%lu,%lf,%lf,%lf", &r.t, &r.up, &r.holds, &r.commands, &r.x, &r.y, &r.z) == 7)
      rows.push_back(r);
  }
  auto dist = [](const Row& a, const Row& b) { return std::hypot(a.x - b.x, a.y - b.y, a.z - b.z); };
  size_t down = 0;
  for (size_t i = 1; i < rows.size() && !down; ++i)
    if (rows[i - 1].up && !rows[i].up && rows[i].commands > 0) down = i;
  ASSERT_GT(down, 10u) << "the link never went down in the trace";
  EXPECT_GT(dist(rows[down], rows[down - 6]), 0.0005) << "the arm was not moving when the console went: nothing tested";
  size_t settled = down;
  while (settled < rows.size() && rows[settled].t < rows[down].t + 500'000'000) ++settled;
  ASSERT_LT(settled + 10, rows.size());
  EXPECT_LT(dist(rows[settled], rows[down]), 0.02) << "braking took more than 2 cm";
  EXPECT_LT(dist(rows.back(), rows[settled]), 0.001) << "the arm moved after it was held";
  EXPECT_GE(rows.back().holds, 1u);
}

}  // namespace
}  // namespace pd
