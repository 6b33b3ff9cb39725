// The mock operator's hand homes the master before it moves, however late the master is read
// (the soak found a console whose master thread first read after the bridge had dropped the
// inkwell's reports: it never homed, and the arm never moved).
#include <gtest/gtest.h>

#include "console/sim/mock_operator_rig.h"

namespace pd::sim {
namespace {

// Reads the master as its thread does, from `from` on, for `for_s` seconds of the clock.
drivers::PhantomState read_master(MockOperatorRig& rig, SimClock& clock, double for_s) {
  const TimePoint until = clock.now() + from_seconds(for_s);
  while (clock.now() < until) {
    clock.advance_to(clock.now() + std::chrono::milliseconds(1));
    auto r = rig.master.read(std::chrono::milliseconds(0));
    EXPECT_TRUE(r) << r.error();
  }
  return rig.master.state();
}

TEST(ScriptedOperator, HomesTheMasterOnTimeWhenReadFromTheStart) {
  SimClock clock;
  const auto scene = mocks::SyntheticScene::workbench();
  MockOperatorRig rig(RigConfig{}, scene, clock, clock.now(), 1);
  EXPECT_EQ(read_master(rig, clock, 0.1), drivers::PhantomState::ready);
  EXPECT_EQ(rig.human.homing_delay_s(), 0.0) << "read from the start: the script keeps its clock";
}

TEST(ScriptedOperator, AMasterFirstReadLateStillHomesAndTheScriptWaitsForIt) {
  SimClock clock;
  const auto scene = mocks::SyntheticScene::workbench();
  const TimePoint start = clock.now();
  MockOperatorRig rig(RigConfig{}, scene, clock, start, 1);
  const geo::Pose intended_at_2s = rig.human.intended(start + std::chrono::seconds(2));
  // Nothing reads the master for 0.6 s (a starved console thread): the bridge keeps only its
  // newest reports, long after the script's 50 ms in the inkwell.
  clock.advance_to(start + std::chrono::milliseconds(600));
  EXPECT_EQ(read_master(rig, clock, 0.1), drivers::PhantomState::ready) << "the hand was still in the inkwell";
  EXPECT_GT(rig.human.homing_delay_s(), 0.5);
  EXPECT_LT(rig.human.homing_delay_s(), 0.7);
  // The script runs on from the homing: what it meant at 2 s it now means that much later.
  const double d = rig.human.homing_delay_s();
  const geo::Pose later = rig.human.intended(start + std::chrono::seconds(2) + from_seconds(d));
  EXPECT_TRUE(later.isApprox(intended_at_2s, 1e-9));
}

}  // namespace
}  // namespace pd::sim
