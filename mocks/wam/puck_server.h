#pragma once
// The simulated WAM on a real CAN interface: every frame another node puts on the bus reaches
// the simulated pucks (and safety puck), and their replies go back onto the bus, with the arm's
// physics kept current on the steady clock. pd-mockd runs it as its own process, so a driver in
// another process (pd-remote, a test) talks to it through the kernel as to the real arm.
#include <atomic>
#include <cstdint>
#include <functional>

#include "drivers/can/can_bus.h"
#include "mocks/wam/sim_arm.h"

namespace pd::mocks {

struct PuckServerCounters {
  uint64_t from_host = 0;
  uint64_t to_host = 0;
  uint64_t receive_errors = 0;
  uint64_t send_errors = 0;
};

// Serves until `stop` is set. The arm must have been made with the same clock and no timed bus.
// `each_turn`, when given, runs on the serving thread every turn (what the person at the rig
// does to the arm: the pendant's buttons).
PuckServerCounters serve_pucks(drivers::CanBus& bus, SimArm& arm, Clock& clock, const std::atomic<bool>& stop,
                               const std::function<void(SimArm&)>& each_turn = {});

}  // namespace pd::mocks
