// The operator's HID loop sustained at 1 kHz on the real clock: the simulated Phantom bridge
// (reports due every millisecond, queued 64 deep as hidraw queues them) on the simulated HID
// bus, read through the reconnecting connection, the Phantom driver and the operator site's
// teleop, one tick a millisecond with sleep_until. Prints reports read, reports lost
// (sequence gaps, queue overflows), and the tick's start lateness and work time (p50, p99,
// max). Exit 1 if any report was lost.
//   build/bin/master_loop_bench [--seconds S]
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <vector>

#include <fmt/format.h>

#include "core/link/sim_link.h"
#include "core/site/operator_site.h"
#include "drivers/hid/hid_connection.h"
#include "drivers/phantom/phantom_driver.h"
#include "firmware_iface/phantom_hid_report.h"
#include "mocks/phantom/sim_phantom_bridge.h"

int main(int argc, char** argv) {
  using namespace pd;
  double secs = 10.0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc) secs = std::atof(argv[++i]);
    else {
      fmt::print(stderr, "master_loop_bench: {}: unknown argument (--seconds S)\n", argv[i]);
      return 2;
    }
  }
  if (!(secs > 0)) {
    fmt::print(stderr, "master_loop_bench: --seconds: must be positive\n");
    return 2;
  }
  SteadyClock clock;
  const TimePoint t0 = clock.now();
  mocks::SimPhantomBridge bridge(clock, [t0](TimePoint t) {
    mocks::HandSample h;
    const double s = seconds(t - t0);
    if (s < 0.05) {
      h.in_inkwell = true;
      return h;
    }
    const double lift = std::min(1.0, (s - 0.05) / 0.25);   // out of the inkwell, as a hand does
    h.joints = {lift * 0.2 * std::sin(2 * std::numbers::pi * 0.5 * s), lift * 0.25, lift * 0.45, 0.0, lift * 0.1, 0.0};
    return h;
  });
  mocks::SimHidBackend bus;
  bus.add(bridge);
  drivers::HidMatch m;
  m.vendor_id = fw::phantom::kVendorId;
  m.product_id = fw::phantom::kProductId;
  drivers::HidConnection connection(bus, m, clock);
  if (auto r = connection.connect(); !r) return fmt::print(stderr, "{}\n", r.error()), 1;
  drivers::PhantomDriver driver(connection, clock);
  link::SimLink link(clock, {0.3, 0.5, 0.0, 0.0}, 1);
  site::OperatorSite op(clock, driver, link.operator_end(), teleop::TeleopConfig{},
                        geo::look_at({0, 0, 0.85}, {0, 0, 0}, {0, -1, 0}));
  {
    // The remote says where the arm is, as it does on connecting: from then on commands go out.
    link::msg::Envelope e;
    *e.mutable_arm_state()->mutable_camera_pose() = link::to_msg(geo::look_at({0, 0, 0.85}, {0, 0, 0}, {0, -1, 0}));
    link.remote_end().send(e);
    clock.sleep_for(std::chrono::milliseconds(200));
    op.receive();
    if (!op.anchored()) return fmt::print(stderr, "master_loop_bench: the operator site did not anchor\n"), 1;
  }
  const Duration period = std::chrono::milliseconds(1);
  const int64_t ticks = static_cast<int64_t>(secs * 1000);
  std::vector<double> late_us, work_us;
  late_us.reserve(static_cast<size_t>(ticks));
  work_us.reserve(static_cast<size_t>(ticks));
  const TimePoint start = clock.now();
  for (int64_t k = 1; k <= ticks; ++k) {
    const TimePoint slot = start + k * period;
    clock.sleep_until(slot);
    const TimePoint woke = clock.now();
    op.master_tick();
    if (k % 10 == 0) op.send_command();
    const TimePoint done = clock.now();
    late_us.push_back(std::chrono::duration<double, std::micro>(woke - slot).count());
    work_us.push_back(std::chrono::duration<double, std::micro>(done - woke).count());
  }
  auto pct = [](std::vector<double> v, double p) {
    std::sort(v.begin(), v.end());
    return v[static_cast<size_t>(p * static_cast<double>(v.size() - 1))];
  };
  const auto c = driver.counters();
  const uint64_t due = static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::milliseconds>(clock.now() - t0).count());
  const uint64_t lost = c.sequence_gaps + bridge.fault_counters().overflowed;
  fmt::print("master_loop_bench: {:.1f} s at 1 kHz: {} reports read of about {} due, {} lost ({} sequence gaps, "
             "{} queue overflows), {} bad\n",
             secs, c.reports, due, lost, c.sequence_gaps, bridge.fault_counters().overflowed, c.bad_reports);
  fmt::print("  tick start lateness us: p50 {:.0f}  p99 {:.0f}  max {:.0f}\n", pct(late_us, 0.5), pct(late_us, 0.99),
             pct(late_us, 1.0));
  fmt::print("  tick work us (read, decode, kinematics, teleop): p50 {:.1f}  p99 {:.1f}  max {:.1f}\n",
             pct(work_us, 0.5), pct(work_us, 0.99), pct(work_us, 1.0));
  fmt::print("  operator site: {} samples, {} errors, clutched at the end: {}\n", op.counters().master_samples,
             op.counters().master_errors, op.clutched() ? "yes" : "no");
  return lost == 0 && c.bad_reports == 0 ? 0 : 1;
}
