#include "mocks/wam/puck_server.h"

namespace pd::mocks {

PuckServerCounters serve_pucks(drivers::CanBus& bus, SimArm& arm, Clock& clock, const std::atomic<bool>& stop,
                               const std::function<void(SimArm&)>& each_turn) {
  PuckServerCounters c;
  while (!stop) {
    arm.advance_to(clock.now());   // keep the physics current, not a second behind
    if (each_turn) each_turn(arm);
    auto rx = bus.receive(std::chrono::milliseconds(2));
    if (!rx) {
      ++c.receive_errors;   // a bus that went down: the interface's own counters say why
      continue;
    }
    if (!*rx) continue;
    ++c.from_host;
    (void)arm.bus().send(**rx);
    while (auto reply = arm.bus().receive(std::chrono::microseconds(0))) {
      if (!*reply) break;
      if (bus.send(**reply)) ++c.to_host;
      else ++c.send_errors;
    }
  }
  return c;
}

}  // namespace pd::mocks
