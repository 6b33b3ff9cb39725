// The operator's master end to end on mock hardware: simulated HID devices on a simulated bus,
// the reconnecting HID connection, the Phantom and 6-DOF drivers, and the operator site's
// teleop. What must hold when a device goes away mid-run: the driver says so, the camera
// command holds still, no pose jump reaches teleop when it returns, and reading resumes.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <numbers>

#include "core/link/codec.h"
#include "core/link/frame_codec.h"
#include "core/link/sim_link.h"
#include "core/site/model_sync.h"
#include "core/site/operator_site.h"
#include "drivers/hid/hid_connection.h"
#include "drivers/hid6dof/hid6dof_driver.h"
#include "drivers/phantom/phantom_driver.h"
#include "firmware_iface/phantom_hid_report.h"
#include "mocks/hid/sim_spacemouse.h"
#include "mocks/phantom/sim_phantom_bridge.h"

#include "tests/support/switched_transport.h"

namespace pd {
namespace {

constexpr auto kMs = std::chrono::milliseconds(1);

geo::Pose camera_home() { return geo::look_at({0, 0, 0.85}, {0, 0, 0}, {0, -1, 0}); }

drivers::HidMatch bridge_ids() {
  drivers::HidMatch m;
  m.vendor_id = fw::phantom::kVendorId;
  m.product_id = fw::phantom::kProductId;
  return m;
}

// A hand that homes in the inkwell, lifts the stylus out with the clutch held, then keeps
// moving. Every move is continuous, as a hand's is (the driver drops reports that are not).
struct Hand {
  TimePoint t0;
  std::optional<double> inkwell_from = {}, inkwell_until = {};   // s: a return to the inkwell and back out
  std::vector<std::pair<double, double>> button2 = {};           // s: when the second button is held
  static constexpr double kLift = 0.2;                 // s to move between the inkwell and the work pose
  drivers::PhantomJoints at(TimePoint t) const {
    const double s = seconds(t - t0);
    return {0.03 * std::sin(2 * std::numbers::pi * 0.7 * s), 0.25 + 0.04 * std::sin(2 * std::numbers::pi * 0.5 * s),
            0.45, 0.0, 0.0, 0.0};
  }
  // 0 in the inkwell, 1 at the work pose.
  double out_of_inkwell(double s) const {
    auto ramp = [](double u) { u = std::clamp(u, 0.0, 1.0); return u * u * (3 - 2 * u); };
    double out = s < 0.05 ? 0.0 : ramp((s - 0.05) / kLift);
    if (inkwell_from && s >= *inkwell_from) {
      out = 1.0 - ramp((s - *inkwell_from) / kLift);
      if (inkwell_until && s >= *inkwell_until) out = ramp((s - *inkwell_until) / kLift);
    }
    return out;
  }
  mocks::HandSample sample(TimePoint t) const {
    const double s = seconds(t - t0);
    const double u = out_of_inkwell(s);
    mocks::HandSample h;
    const auto q = at(t);
    for (int j = 0; j < 6; ++j) h.joints[j] = u * q[j];
    h.in_inkwell = u == 0.0;
    h.button1 = u < 1.0 || s < 0.3;
    for (const auto& [from, until] : button2) h.button2 |= s >= from && s < until;
    return h;
  }
};

struct PhantomRig {
  SimClock clock;
  Hand hand{clock.now()};
  mocks::SimPhantomBridge bridge{clock, [this](TimePoint t) { return hand.sample(t); }, {5000, -77, 123, 9, -9, 1}};
  mocks::SimHidBackend bus;
  drivers::HidConnection connection{bus, bridge_ids(), clock, std::chrono::milliseconds(100)};
  drivers::PhantomDriver driver{connection, clock};
  link::SimLink link{clock, {0.3, 0.5, 0.0, 0.0}, 1};
  site::OperatorSite op{clock, driver, link.operator_end(), teleop::TeleopConfig{}, camera_home()};
  PhantomRig() { bus.add(bridge); }

  // Runs to `until` (s since the start); returns the largest change of the desired camera
  // position in one tick.
  double run_until(double until) {
    double worst = 0;
    while (seconds(clock.now() - hand.t0) < until) {
      clock.advance_to(clock.now() + kMs);
      const geo::Vec3 before = op.desired().translation();
      op.master_tick();
      worst = std::max(worst, (op.desired().translation() - before).norm());
    }
    return worst;
  }
};

TEST(MasterOverHid, TheConsolesClutchHoldsTheCameraAndTheSecondButtonsPressesAreCounted) {
  PhantomRig rig;
  rig.hand.button2 = {{1.0, 1.05}, {1.3, 1.6}};   // a short tap and a long press
  rig.run_until(0.8);
  rig.op.set_console_clutch(true);
  rig.run_until(0.85);
  const geo::Pose held = rig.op.desired();
  rig.run_until(1.8);   // the hand keeps moving
  EXPECT_LT((rig.op.desired().translation() - held.translation()).norm(), 1e-9) << "the console's clutch let go";
  EXPECT_TRUE(rig.op.clutched());
  rig.op.set_console_clutch(false);
  const double jump = rig.run_until(2.5);
  EXPECT_LT(jump, 0.002) << "released, teleop goes on from where it held, without a jump";
  EXPECT_GT((rig.op.desired().translation() - held.translation()).norm(), 1e-4) << "and follows the hand again";
  EXPECT_EQ(rig.op.button2_presses(), 2u);
}

TEST(MasterOverHid, TheRemotesCountersAreKeptOnlyUnderItsOwnNamesAndWithinBounds) {
  PhantomRig rig;
  link::msg::Envelope e;
  auto* st = e.mutable_remote_status();
  auto add = [&](const std::string& name, double v) {
    auto* c = st->add_counters();
    c->set_name(name);
    c->set_value(v);
  };
  add("arm.cycles", 1234);
  add("master.reports", 5);                          // the console's name: a remote cannot claim it
  add("camera.frames", std::nan(""));                // not a count
  add("remote." + std::string(100, 'x'), 1);         // too long a name
  for (int i = 0; i < 400; ++i) add(fmt::format("remote.c{}", i), i);   // more than the cap
  st->set_last_error(std::string(10000, 'e'));
  rig.link.remote_end().send(e);
  for (int i = 0; i < 400; ++i) {
    rig.clock.advance_to(rig.clock.now() + kMs);
    rig.op.receive();
  }
  const auto& r = rig.op.remote_report();
  ASSERT_TRUE(r);
  ASSERT_EQ(r->counters.size(), site::RemoteReport::kMaxCounters);
  EXPECT_EQ(r->counters[0], (std::pair<std::string, double>{"arm.cycles", 1234}));
  for (const auto& [name, v] : r->counters) EXPECT_TRUE(name.starts_with("arm.") || name.starts_with("remote.")) << name;
  EXPECT_EQ(rig.op.counters().bad_remote_counters, 3u + (400 - (site::RemoteReport::kMaxCounters - 1)));
  EXPECT_LE(r->last_error.size(), 512u);
}

// pd-console decodes frames without the lock its master thread takes every millisecond:
// queued by take_messages(), decoded by decode_frames(), seen only after publish_frames();
// a frame queued before the remote restarted is dropped, a bad one counted.
TEST(MasterOverHid, FramesAreDecodedApartFromTheSitesLockAndOnesFromBeforeARestartAreDropped) {
  PhantomRig rig;
  const auto k = geo::CameraIntrinsics::elbow_camera(64, 48);
  auto send = [&](auto&& fill) {
    link::msg::Envelope e;
    fill(e);
    rig.link.remote_end().send(e);
    for (int i = 0; i < 400; ++i) {   // past the simulated link's delay
      rig.clock.advance_to(rig.clock.now() + kMs);
      rig.op.take_messages();
    }
  };
  auto hello = [&](uint64_t session) {
    send([&](link::msg::Envelope& e) {
      e.set_session(session);
      e.mutable_hello_reply()->set_program("remote");
    });
  };
  auto frame = [&](uint64_t seq, uint8_t grey, bool plausible = true) {
    send([&](link::msg::Envelope& e) {
      auto* f = e.mutable_frame();
      f->set_sequence(seq);
      f->set_capture_time_ns(link::to_ns(rig.clock.now()));
      geo::CameraIntrinsics ki = k;
      if (!plausible) ki.fx = -1;
      *f->mutable_intrinsics() = link::to_msg(ki);
      *f->mutable_camera_pose() = link::to_msg(camera_home());
      const std::vector<uint8_t> rgb(static_cast<size_t>(k.width * k.height * 3), grey);
      ASSERT_TRUE(link::set_frame_pixels(*f, rgb, k.width, k.height, 90));
    });
  };
  hello(7);
  frame(1, 100);
  EXPECT_FALSE(rig.op.newest_frame()) << "queued only";
  rig.op.decode_frames();
  EXPECT_FALSE(rig.op.newest_frame()) << "decoded, not yet published";
  rig.op.publish_frames();
  ASSERT_TRUE(rig.op.newest_frame());
  EXPECT_EQ(rig.op.newest_frame()->sequence, 1u);
  EXPECT_NEAR(rig.op.newest_frame()->rgb.at<cv::Vec3b>(10, 10)[1], 100, 3);
  // Queued before the remote restarted, published after: dropped.
  frame(2, 150);
  hello(8);
  frame(1, 200);   // the restarted camera counts from 1 again
  frame(2, 0, false);
  rig.op.decode_frames();
  rig.op.publish_frames();
  ASSERT_TRUE(rig.op.newest_frame());
  EXPECT_NEAR(rig.op.newest_frame()->rgb.at<cv::Vec3b>(10, 10)[1], 200, 3) << "the restarted remote's frame";
  EXPECT_EQ(rig.op.counters().frames_received, 2u);
  EXPECT_EQ(rig.op.counters().stale_frames, 1u);
  EXPECT_EQ(rig.op.counters().frames_rejected, 1u);
  EXPECT_NE(rig.op.last_error().find("implausible intrinsics"), std::string::npos) << rig.op.last_error();
}

TEST(MasterOverHid, ThePhantomUnplugsAndReturnsWithoutAPoseJump) {
  PhantomRig rig;
  // The stylus tip moves at most about 0.135 m x 0.04 x 2pi x 0.5 /s + ... < 25 mm/s; scaled
  // by 4 that is under 0.1 mm per 1 ms tick. A re-anchoring failure would jump centimetres.
  constexpr double kMaxStep = 0.5e-3;
  EXPECT_LT(rig.run_until(1.0), kMaxStep);
  EXPECT_FALSE(rig.op.clutched());
  const geo::Vec3 at_unplug = rig.op.desired().translation();
  rig.bridge.unplug();
  EXPECT_LT(rig.run_until(1.5), kMaxStep);
  // The driver said so, and the camera command held still while the hand kept moving.
  EXPECT_GE(rig.op.counters().master_errors, 1u);
  EXPECT_NE(rig.op.last_error().find("disconnected"), std::string::npos) << rig.op.last_error();
  EXPECT_TRUE(rig.op.clutched());
  EXPECT_LT((rig.op.desired().translation() - at_unplug).norm(), 1e-12);
  EXPECT_EQ(rig.connection.state(), drivers::HidLinkState::disconnected);

  rig.bridge.plug(false);   // back, without losing power: zeros still valid
  EXPECT_LT(rig.run_until(2.0), kMaxStep);
  EXPECT_EQ(rig.connection.state(), drivers::HidLinkState::connected);
  EXPECT_EQ(rig.op.counters().master_reconnects, 1u);
  EXPECT_EQ(rig.driver.counters().reconnects, 1u);
  EXPECT_EQ(rig.driver.counters().homing_lost, 0u);
  EXPECT_EQ(rig.driver.counters().sequence_gaps, 0u);   // the new connection's sequence is not a gap
  EXPECT_FALSE(rig.op.clutched());
  EXPECT_EQ(rig.driver.counters().implausible_reports, 0u);

  // Reading resumed: from here the camera follows the hand at the teleop scale again.
  const geo::Vec3 cam0 = rig.op.desired().translation();
  const geo::Vec3 hand0 = drivers::phantom_fk(rig.hand.at(rig.clock.now())).translation();
  EXPECT_LT(rig.run_until(2.6), kMaxStep);
  const geo::Vec3 cam_moved = rig.op.desired().translation() - cam0;
  const geo::Vec3 hand_moved = drivers::phantom_fk(rig.hand.at(rig.clock.now() - kMs)).translation() - hand0;
  ASSERT_GT(hand_moved.norm(), 2e-3);
  EXPECT_NEAR(cam_moved.norm(), 4.0 * hand_moved.norm(), 0.02 * 4.0 * hand_moved.norm());
}

TEST(MasterOverHid, CommandsStartFromTheArmsReportedPoseAndStopWhileTheRemoteIsAway) {
  SimClock clock;
  Hand hand{clock.now()};
  mocks::SimPhantomBridge bridge{clock, [&](TimePoint t) { return hand.sample(t); }, {5000, -77, 123, 9, -9, 1}};
  mocks::SimHidBackend bus;
  bus.add(bridge);
  drivers::HidConnection connection{bus, bridge_ids(), clock, std::chrono::milliseconds(100)};
  drivers::PhantomDriver driver{connection, clock};
  link::SimLink net{clock, {0.0, 0.5, 0.0, 0.0}, 1};
  test::SwitchedTransport end{net.operator_end()};
  site::OperatorSite op{clock, driver, end, teleop::TeleopConfig{}, camera_home()};
  auto tick = [&](double s) {
    for (const TimePoint until = clock.now() + from_seconds(s); clock.now() < until;) {
      clock.advance_to(clock.now() + kMs);
      op.master_tick();
      op.receive();
      if ((clock.now().time_since_epoch() / kMs) % 10 == 0) op.send_command();
    }
  };
  auto commands_at_remote = [&] {
    int n = 0;
    for (const auto& e : net.remote_end().receive()) n += e.has_command();
    return n;
  };
  auto report_arm = [&](const geo::Pose& p, bool powered = true) {
    link::msg::Envelope e;
    *e.mutable_arm_state()->mutable_camera_pose() = link::to_msg(p);
    e.mutable_arm_state()->set_powered(powered);
    net.remote_end().send(e);
  };
  // Until the remote says where the arm is, there is nothing to command relative to.
  tick(1.0);
  EXPECT_EQ(commands_at_remote(), 0);
  EXPECT_GT(op.counters().commands_held, 50u);
  geo::Pose arm = camera_home();
  arm.translation() += geo::Vec3(0.05, -0.02, 0.01);
  report_arm(arm);
  tick(0.2);
  EXPECT_GT(commands_at_remote(), 10);
  // Teleop starts from there, not from where this site thought the camera was (the hand
  // moves on meanwhile: nearer the one than the other).
  auto from = [&](const geo::Pose& p) { return (op.desired().translation() - p.translation()).norm(); };
  EXPECT_LT(from(arm), from(camera_home()));

  // The remote goes: nothing is sent (it would only be played back later), then it returns
  // with the arm held elsewhere: teleop starts again from there.
  end.present = false;
  tick(0.5);
  EXPECT_EQ(commands_at_remote(), 0);
  EXPECT_EQ(op.counters().link_losses, 1u);
  end.present = true;
  tick(0.3);
  EXPECT_EQ(commands_at_remote(), 0) << "not before the remote has said where the arm is now";
  geo::Pose held = arm;
  held.translation() += geo::Vec3(-0.03, 0.0, 0.02);
  report_arm(held);
  tick(0.2);
  EXPECT_GT(commands_at_remote(), 10);
  EXPECT_LT(from(held), from(arm));

  // The motors lose power (or have none yet): nothing is sent; when power comes, teleop
  // starts again from where the arm is then.
  report_arm(held, false);
  tick(0.05);
  (void)commands_at_remote();
  tick(0.3);
  EXPECT_EQ(commands_at_remote(), 0) << "an unpowered arm is not commanded";
  EXPECT_EQ(op.counters().power_waits, 1u);
  geo::Pose powered_at = held;
  powered_at.translation() += geo::Vec3(0.0, 0.04, 0.0);
  report_arm(powered_at);
  tick(0.2);
  EXPECT_GT(commands_at_remote(), 10);
  EXPECT_LT(from(powered_at), from(held));
}

TEST(MasterOverHid, TheConsoleAsksForAModelSnapshotWhenItsOwnWasLostOrAnUpdateDoesNotFollow) {
  PhantomRig rig;
  auto resyncs = [&] {
    int n = 0;
    for (const auto& e : rig.link.remote_end().receive()) n += e.has_model_resync();
    return n;
  };
  auto run = [&](double s) {
    int asked = 0;
    for (const TimePoint until = rig.clock.now() + from_seconds(s); rig.clock.now() < until;) {
      rig.clock.advance_to(rig.clock.now() + kMs);
      rig.op.receive();
      rig.op.apply_model_updates();
      asked += resyncs();
    }
    return asked;
  };
  auto send = [&](link::msg::ModelUpdate u) {
    link::msg::Envelope e;
    *e.mutable_model_update() = std::move(u);
    rig.link.remote_end().send(e);
  };
  site::ModelContent c;
  c.version = 1;
  c.points = {{1, {0, 0, 0}}, {2, {0.1, 0, 0}}};
  site::ModelPublisher pub;
  // The connection's snapshot never arrives: after a while the console asks, and again.
  (void)pub.update(c);
  EXPECT_EQ(run(0.5), 0) << "it gives the snapshot time to come";
  EXPECT_EQ(run(0.7), 1);   // asked at 1 s, there 0.15 s later
  EXPECT_EQ(run(1.0), 1) << "and asks again while none comes";
  EXPECT_FALSE(rig.op.model());
  // The remote answers with a snapshot (over the 0.3 s link): the console follows, and stops asking.
  pub.reset();
  send(*pub.update(c));
  run(0.4);
  ASSERT_TRUE(rig.op.model());
  EXPECT_EQ(rig.op.model()->points.size(), 2u);
  EXPECT_EQ(run(2.0), 0);
  // A delta lost on the way: the next one does not follow, and the console asks at once.
  c.version = 2;
  c.points.push_back({3, {0.2, 0, 0}});
  (void)pub.update(c);
  c.version = 3;
  c.points.push_back({4, {0.3, 0, 0}});
  send(*pub.update(c));
  EXPECT_EQ(run(0.35), 1);
  EXPECT_EQ(rig.op.model()->points.size(), 2u) << "the model held stays as it was";
  EXPECT_EQ(rig.op.model_counters().refused, 1u);
  EXPECT_NE(rig.op.model_error().find("gap"), std::string::npos) << rig.op.model_error();
}

TEST(MasterOverHid, APowerCycledBridgeMustBeHomedAgainBeforeItMovesTheCamera) {
  PhantomRig rig;
  rig.run_until(1.0);
  rig.bridge.unplug();
  rig.run_until(1.2);
  rig.bridge.plug(true);   // power lost: new encoder zeros, the bridge's homed bit clear
  rig.run_until(1.6);
  EXPECT_EQ(rig.driver.counters().homing_lost, 1u);
  EXPECT_EQ(rig.driver.state(), drivers::PhantomState::unhomed);
  EXPECT_TRUE(rig.op.clutched());
  const geo::Vec3 held = rig.op.desired().translation();
  rig.run_until(2.0);
  EXPECT_LT((rig.op.desired().translation() - held).norm(), 1e-12);
  // Back into the inkwell and out again: homed, and teleop continues without a jump.
  rig.hand.inkwell_from = 2.0;
  rig.hand.inkwell_until = 2.3;
  EXPECT_LT(rig.run_until(2.9), 0.5e-3);
  EXPECT_EQ(rig.driver.counters().implausible_reports, 0u);
  EXPECT_EQ(rig.driver.state(), drivers::PhantomState::ready);
  EXPECT_FALSE(rig.op.clutched());
  EXPECT_GT((rig.op.desired().translation() - held).norm(), 1e-3);
}

TEST(MasterOverHid, AStalledBridgeReAnchorsInsteadOfJumping) {
  PhantomRig rig;
  constexpr double kMaxStep = 0.5e-3;
  EXPECT_LT(rig.run_until(1.0), kMaxStep);
  // The endpoint stalls for 400 ms while the hand keeps moving: the reports are lost.
  rig.bridge.stall_until(rig.clock.now() + std::chrono::milliseconds(400));
  EXPECT_LT(rig.run_until(2.0), kMaxStep);
  EXPECT_GT(rig.driver.counters().sequence_gaps, 300u);
  EXPECT_EQ(rig.op.counters().master_reanchors, 1u);
  EXPECT_FALSE(rig.op.clutched());
}

TEST(MasterOverHid, ASpaceMouseThatStallsOrUnplugsStopsTheCamera) {
  SimClock clock;
  mocks::SpaceMouseSample now;
  now.axes = {0, 0, 0, 0, 0, 0};
  mocks::SimSpaceMouse mouse(clock, mocks::SpaceMouseLayout::split, [&](TimePoint) { return now; }, 8 * kMs, "SM1");
  mocks::SimHidBackend bus;
  bus.add(mouse);
  drivers::HidConnection connection(bus, {}, clock, std::chrono::milliseconds(100));
  ASSERT_TRUE(connection.connect());
  auto driver = drivers::Hid6DofDriver::create(connection, clock, drivers::Hid6DofConfig::for_3dconnexion());
  ASSERT_TRUE(driver) << driver.error();
  link::SimLink link(clock, {0.3, 0.5, 0.0, 0.0}, 1);
  teleop::TeleopConfig cfg;
  cfg.rate_speed = 0.1;
  site::OperatorSite op(clock, **driver, link.operator_end(), cfg, camera_home());
  auto run = [&](int ms) {
    for (int k = 0; k < ms; ++k) {
      clock.advance_to(clock.now() + kMs);
      op.master_tick();
    }
  };
  auto position = [&] { return op.desired().translation(); };
  run(100);
  EXPECT_LT((position() - camera_home().translation()).norm(), 1e-12);   // at rest: nothing moves
  now.axes = {350, 0, 0, 0, 0, 0};   // full right
  run(1000);
  const geo::Vec3 a = position();
  EXPECT_NEAR((a - camera_home().translation()).norm(), 0.1, 0.005);   // about 1 s at 0.1 m/s
  // The device stalls: its reports stop. The camera runs on for at most the stale time.
  mouse.stall_until(clock.now() + std::chrono::milliseconds(1000));
  run(1000);
  const geo::Vec3 b = position();
  EXPECT_LT((b - a).norm(), 0.1 * 0.26);
  EXPECT_GT(mouse.fault_counters().stalled, 100u);
  run(500);   // reports resume: so does motion
  EXPECT_GT((position() - b).norm(), 0.03);
  // Unplugged: stops at once.
  mouse.unplug();
  run(1);
  const geo::Vec3 c = position();
  run(500);
  EXPECT_LT((position() - c).norm(), 1e-12);
  EXPECT_TRUE(op.clutched());
  // Back with the deflection still held: not a command until the cap has been at rest.
  mouse.plug(true);
  run(600);
  EXPECT_LT((position() - c).norm(), 1e-12);
  EXPECT_EQ(op.counters().master_reconnects, 1u);
  now.axes = {0, 0, 0, 0, 0, 0};
  run(100);
  now.axes = {350, 0, 0, 0, 0, 0};
  run(500);
  EXPECT_GT((position() - c).norm(), 0.03);
}

}  // namespace
}  // namespace pd
