// The remote site on the mock arm: commands from the link, speed limits, bad input.
#include <gtest/gtest.h>

#include <map>

#include <cmath>
#include <cstdio>

#include "core/geometry/arm_kinematics.h"
#include "core/link/sim_link.h"
#include "core/site/remote_site.h"
#include "drivers/wam/wam_driver.h"
#include "mocks/wam/sim_arm.h"
#include "console/remote/wam_rig.h"
#include "tests/support/switched_transport.h"

namespace pd::site {
namespace {

class NoCamera final : public drivers::Camera {
 public:
  std::expected<std::optional<drivers::Frame>, std::string> next(std::chrono::milliseconds) override {
    return std::optional<drivers::Frame>{};
  }
  drivers::CameraCounters counters() const override { return {}; }
};

class RemoteSiteTest : public ::testing::Test {
 protected:
  SimClock clock;
  geo::GantryKinematics kin;
  geo::Pose home = geo::look_at({0, 0, 0.85}, {0, 0, 0}, {0, -1, 0});
  mocks::SimArm arm{mocks::SimArmSpec::carrier6(*kin.solve(home, std::vector<double>(6, 0.0)))};
  drivers::WamDriver wam{arm.bus(), clock, drivers::WamConfig::carrier6()};
  NoCamera camera;
  link::SimLink net{clock, {0.0, 0.5, 0.0, 0.0}, 1};
  test::SwitchedTransport remote_end{net.remote_end()};
  std::unique_ptr<RemoteSite> remote;
  uint64_t seq = 0;

  void SetUp() override {
    RemoteConfig cfg;
    remote = std::make_unique<RemoteSite>(clock, wam, camera, kin, remote_end, cfg);
    auto r = remote->start();
    ASSERT_TRUE(r) << r.error();
  }
  void command(const link::msg::Pose& p) {
    link::msg::Envelope e;
    e.mutable_command()->set_sequence(++seq);
    *e.mutable_command()->mutable_desired_camera() = p;
    net.operator_end().send(e);
  }
  // Physics at 1 kHz, control at 500 Hz; returns the camera's peak speeds (m/s, rad/s).
  std::pair<double, double> run(double s, const std::function<void()>& every_10ms = {}) {
    const TimePoint t0 = clock.now();
    geo::Pose prev = kin.camera_pose(arm.q());
    double v = 0, w = 0;
    for (int k = 1; clock.now() < t0 + from_seconds(s); ++k) {
      clock.advance_to(t0 + k * std::chrono::milliseconds(1));
      arm.step(0.001);
      if (k % 10 == 0 && every_10ms) every_10ms();
      if (k % 2 == 0) {
        remote->control_tick(0.002);
        const geo::Pose now = kin.camera_pose(arm.q());
        v = std::max(v, (now.translation() - prev.translation()).norm() / 0.002);
        w = std::max(w, geo::rotation_angle(now.linear(), prev.linear()) / 0.002);
        prev = now;
      }
    }
    return {v, w};
  }
};

TEST_F(RemoteSiteTest, AFastStepIsCarriedOutWithinTheCameraSpeedLimits) {
  geo::Pose target = home;
  target.translation() += geo::Vec3(0.25, -0.1, -0.15);
  target.linear() = geo::rot_z(0.9) * home.linear();
  const auto [v, w] = run(3.0, [&] { command(link::to_msg(target)); });
  const teleop::PoseLimits lim;
  // The arm's tracking adds a little on top of the limited set-point.
  EXPECT_LT(v, lim.max_speed * 1.05);
  EXPECT_LT(w, lim.max_angular_speed * 1.05);
  EXPECT_GT(v, lim.max_speed * 0.8);
  const geo::Pose reached = kin.camera_pose(arm.q());
  EXPECT_LT((reached.translation() - target.translation()).norm(), 0.005);
  EXPECT_LT(geo::rotation_angle(reached.linear(), target.linear()), 0.01);
}

TEST_F(RemoteSiteTest, WhenTheOperatorsConnectionGoesTheArmStopsAndIgnoresWhatStillArrives) {
  geo::Pose target = home;
  target.translation() += geo::Vec3(0.4, 0.0, 0.0);
  run(0.6, [&] { command(link::to_msg(target)); });
  const geo::Pose moving = kin.camera_pose(arm.q());
  ASSERT_GT((moving.translation() - home.translation()).norm(), 0.05) << "it must be under way";
  remote_end.present = false;
  // Commands already on their way still arrive: none may move the arm.
  run(0.3, [&] { command(link::to_msg(target)); });
  const geo::Pose stopped = kin.camera_pose(arm.q());
  run(1.0, [&] { command(link::to_msg(target)); });
  EXPECT_LT((kin.camera_pose(arm.q()).translation() - stopped.translation()).norm(), 0.0005);
  // Braking from 30 cm/s, not carrying on to the target.
  EXPECT_LT((stopped.translation() - moving.translation()).norm(), 0.06);
  EXPECT_EQ(remote->counters().peer_holds, 1u);
  // Back: it follows commands again.
  remote_end.present = true;
  run(1.0, [&] { command(link::to_msg(target)); });
  EXPECT_GT((kin.camera_pose(arm.q()).translation() - stopped.translation()).norm(), 0.1);
}

TEST_F(RemoteSiteTest, TheDriversCountersReachTheConsoleOnceASecond) {
  run(2.5);
  std::vector<link::msg::RemoteStatus> got;
  for (auto& e : net.operator_end().receive())
    if (e.has_remote_status()) got.push_back(e.remote_status());
  ASSERT_GE(got.size(), 2u);
  ASSERT_LE(got.size(), 4u) << "about once a second, not every cycle";
  std::map<std::string, double> last;
  for (const auto& c : got.back().counters()) last[c.name()] = c.value();
  for (const char* name : {"arm.cycles", "arm.missing_replies", "arm.error_frames", "camera.frames", "camera.dropped",
                           "remote.commands", "remote.frames_sent"})
    EXPECT_TRUE(last.contains(name)) << name;
  // The counts are the driver's own: the arm has cycled at 500 Hz for about 2 s by then.
  EXPECT_NEAR(last["arm.cycles"], double(wam.counters().cycles), 600);
  EXPECT_GT(last["arm.cycles"], 500);
  EXPECT_EQ(last["arm.missing_replies"], 0);
}

TEST_F(RemoteSiteTest, TheCameraPoseAtACaptureTimeIsWithinAMillimetreAt30CmPerSecond) {
  geo::Pose target = home;
  target.translation() += geo::Vec3(0.4, 0.0, 0.0);   // far: the limiter holds 30 cm/s on the way
  std::vector<std::pair<TimePoint, geo::Pose>> truth;   // the arm's true camera pose, every 1 ms
  const TimePoint t0 = clock.now();
  double worst = 0, speed = 0;
  int checked = 0;
  for (int k = 1; k <= 1500; ++k) {
    clock.advance_to(t0 + k * std::chrono::milliseconds(1));
    arm.step(0.001);
    if (k % 10 == 0) command(link::to_msg(target));
    if (k % 2 == 0) remote->control_tick(0.002);
    truth.emplace_back(clock.now(), kin.camera_pose(arm.q()));
    // A frame captured 33.3 ms before "now" at an instant between two control cycles, as a
    // camera's timestamps fall: the site's pose for it against the truth at that instant.
    if (k > 600 && k % 33 == 0) {
      const TimePoint capture = clock.now() - std::chrono::microseconds(33333);
      const size_t i = static_cast<size_t>(std::chrono::duration_cast<std::chrono::milliseconds>(capture - t0).count()) - 1;
      const double u = seconds(capture - truth[i].first) / 0.001;
      const geo::Pose expected = geo::interpolate(truth[i].second, truth[i + 1].second, u);
      auto got = remote->camera_pose_at(capture);
      ASSERT_TRUE(got);
      worst = std::max(worst, (got->translation() - expected.translation()).norm());
      speed = std::max(speed, (truth[i + 1].second.translation() - truth[i].second.translation()).norm() / 0.001);
      ++checked;
    }
  }
  EXPECT_GT(checked, 20);
  EXPECT_GT(speed, 0.25);     // the arm was moving at about 30 cm/s
  EXPECT_LT(worst, 0.001);    // and the pose at capture time is within 1 mm
  std::printf("pose at capture time: worst %.3f mm over %d frames at up to %.0f mm/s\n", worst * 1e3, checked, speed * 1e3);
}

TEST_F(RemoteSiteTest, BrokenPosesAreRejectedAndNothingMoves) {
  link::msg::Pose nan_pose = link::to_msg(home);
  nan_pose.set_tx(std::nan(""));
  link::msg::Pose not_rotation = link::to_msg(home);
  not_rotation.set_qw(3.0);
  run(0.5, [&] {
    command(nan_pose);
    command(not_rotation);
  });
  EXPECT_GT(remote->counters().rejected_commands, 50u);
  EXPECT_EQ(remote->counters().commands, 0u);
  EXPECT_LT((kin.camera_pose(arm.q()).translation() - home.translation()).norm(), 1e-3);
  // A good command afterwards still works: the limiter was not poisoned.
  geo::Pose target = home;
  target.translation().x() += 0.05;
  run(1.5, [&] { command(link::to_msg(target)); });
  EXPECT_LT((kin.camera_pose(arm.q()).translation() - target.translation()).norm(), 0.003);
}

TEST_F(RemoteSiteTest, ASilentOperatorLinkStopsTheArm) {
  geo::Pose target = home;
  target.translation().x() += 0.4;
  run(0.3, [&] { command(link::to_msg(target)); });
  run(2.0);   // no more commands: after the timeout the site holds where it is
  const double x = kin.camera_pose(arm.q()).translation().x();
  EXPECT_LT(x, home.translation().x() + 0.3);
  EXPECT_LT(std::abs(arm.qd()[0]), 1e-3);
}

TEST_F(RemoteSiteTest, TheModelGoesAsASnapshotThenDeltasAndAsASnapshotAgainAfterAResyncOrAReconnection) {
  auto updates = [&] {
    std::vector<link::msg::ModelUpdate> out;
    for (auto& e : net.operator_end().receive())
      if (e.has_model_update()) out.push_back(e.model_update());
    return out;
  };
  auto later = [&](int ms) { clock.advance_to(clock.now() + std::chrono::milliseconds(ms)); };
  ModelContent c;
  c.version = 1;
  c.points = {{1, {0, 0, 0}}, {2, {0.1, 0, 0}}};
  remote->publish_model(c);
  auto u = updates();
  ASSERT_EQ(u.size(), 1u);
  EXPECT_TRUE(u[0].snapshot());
  EXPECT_EQ(u[0].point_ids_size(), 2);

  // A change within the update period waits for it; then only the change goes.
  c.version = 2;
  c.points.push_back({3, {0.2, 0, 0}});
  later(20);
  remote->publish_model(c);
  EXPECT_TRUE(updates().empty());
  later(100);
  remote->publish_model(c);
  u = updates();
  ASSERT_EQ(u.size(), 1u);
  EXPECT_FALSE(u[0].snapshot());
  EXPECT_EQ(u[0].base_version(), 1u);
  EXPECT_EQ(u[0].point_ids_size(), 1);

  // The console asks for a resync: the next update is a snapshot, though nothing changed.
  link::msg::Envelope req;
  req.mutable_model_resync()->set_have_version(1);
  net.operator_end().send(req);
  run(0.01);
  later(150);
  remote->publish_model(c);
  u = updates();
  ASSERT_EQ(u.size(), 1u);
  EXPECT_TRUE(u[0].snapshot());
  EXPECT_EQ(u[0].point_ids_size(), 3);
  EXPECT_EQ(remote->counters().model_resyncs, 1u);

  // Nobody there: nothing is sent. Back on a new connection: a snapshot.
  remote_end.present = false;
  c.version = 3;
  c.points.push_back({4, {0.3, 0, 0}});
  later(150);
  remote->publish_model(c);
  EXPECT_TRUE(updates().empty());
  remote_end.present = true;
  remote_end.epoch = 2;
  later(150);
  remote->publish_model(c);
  u = updates();
  ASSERT_EQ(u.size(), 1u);
  EXPECT_TRUE(u[0].snapshot());
  EXPECT_EQ(u[0].point_ids_size(), 4);
  EXPECT_EQ(remote->counters().model_snapshots, 3u);
}

// The remote site on the 4-DOF WAM with its elbow camera and safety puck (the real rig's
// arm, here on the simulated bus): commands move the camera only once the motors have power,
// and when power comes the arm starts from where it is, without a jump.
TEST(RemoteSiteOnTheWam, TheCameraFollowsOnlyOnceThePendantPowersTheMotorsAndThenWithoutAJump) {
  SimClock clock;
  mocks::SimArm arm(mocks::SimArmSpec::wam4(), &clock);
  drivers::WamDriver wam(arm.bus(), clock, drivers::WamConfig::wam4());
  const auto kin = remote::wam_camera_kinematics(drivers::WamModel::wam4(), drivers::WamConfig::wam4(),
                                                 drivers::default_elbow_camera_mount());
  NoCamera camera;
  link::SimLink net{clock, {0.0, 0.5, 0.0, 0.0}, 1};
  RemoteSite remote(clock, wam, camera, kin, net.remote_end(), RemoteConfig{});
  ASSERT_TRUE(remote.start());
  auto at = [&] { return kin.camera_pose(arm.q()); };
  // Where to: the shoulder 0.2 rad round from the folded arm, off its stops.
  std::vector<double> q(arm.q().begin(), arm.q().end());
  q = {q[0] + 0.2, -1.8, q[2], 2.9};
  const geo::Pose target = kin.camera_pose(q);
  uint64_t seq = 0;
  double fastest = 0;
  geo::Pose desired = target;
  auto run = [&](double s) {
    for (const TimePoint end = clock.now() + from_seconds(s); clock.now() < end;) {
      const geo::Pose before = at();
      for (int k = 0; k < 2; ++k) {
        clock.advance_to(clock.now() + std::chrono::milliseconds(1));
        arm.advance_to(clock.now());
      }
      if (++seq % 5 == 0) {
        link::msg::Envelope e;
        e.mutable_command()->set_sequence(seq);
        *e.mutable_command()->mutable_desired_camera() = link::to_msg(desired);
        net.operator_end().send(e);
      }
      remote.control_tick(0.002);
      fastest = std::max(fastest, (at().translation() - before.translation()).norm() / 0.002);
    }
  };
  const geo::Pose folded = at();
  run(2.0);
  EXPECT_LT((at().translation() - folded.translation()).norm(), 0.005) << "no power: the arm stays";
  arm.safety()->shift_activate();
  // Power on with the console's pose far from the arm: nothing moves until a command comes
  // near the arm (a console re-anchors on the arm's reported pose when power comes).
  run(1.0);
  EXPECT_LT((at().translation() - folded.translation()).norm(), 0.005) << "powered, but the command is far: still";
  EXPECT_GT(remote.counters().commands_awaiting_operator, 0u);
  desired = at();
  run(0.2);
  desired = target;
  run(4.0);
  EXPECT_LT((at().translation() - target.translation()).norm(), 0.01) << "powered: the camera goes where it is sent";
  EXPECT_LT(fastest, 0.35) << "within the camera's speed limit, no jump at power-on";
  EXPECT_EQ(wam.state().lifecycle, drivers::ArmLifecycle::Active) << wam.state().fault;
  EXPECT_EQ(remote.counters().ik_failures, 0u);
}

}  // namespace
}  // namespace pd::site
