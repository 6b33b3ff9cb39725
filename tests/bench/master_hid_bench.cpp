// The operator's master, per sample: a Phantom bridge report decoded and turned into joint
// angles and the stylus pose (the driver's fixed layout, and the same fields read generically
// through the descriptor), a SpaceMouse report through the 6-DOF driver, and parsing a
// descriptor. At 1 kHz the whole per-sample budget is 1 ms; these are the fractions of it.
//   build/bin/master_hid_bench [--benchmark_repetitions=5]
#include <benchmark/benchmark.h>

#include <deque>

#include "drivers/hid6dof/hid6dof_driver.h"
#include "drivers/phantom/phantom_driver.h"
#include "firmware_iface/hid_descriptor.h"
#include "firmware_iface/phantom_hid_report.h"
#include "firmware_iface/spacemouse_hid.h"

namespace {

using namespace pd;

// Hands out one report over and over, as a device that always has the next one ready.
class RepeatingHid final : public drivers::HidDevice {
 public:
  RepeatingHid(std::vector<uint8_t> descriptor, std::vector<std::vector<uint8_t>> reports)
      : descriptor_(std::move(descriptor)), reports_(std::move(reports)) {}
  std::expected<std::optional<std::vector<uint8_t>>, std::string> read(std::chrono::milliseconds) override {
    auto r = reports_[next_++ % reports_.size()];
    if (r.size() >= 3 && r[0] == fw::phantom::kInputReportId) {   // a fresh sequence number each time
      r[1] = static_cast<uint8_t>(next_);
      r[2] = static_cast<uint8_t>(next_ >> 8);
    }
    return std::optional<std::vector<uint8_t>>{std::move(r)};
  }
  std::expected<void, std::string> write(std::span<const uint8_t>) override { return {}; }
  std::expected<std::vector<uint8_t>, std::string> report_descriptor() override { return descriptor_; }
  std::string name() const override { return "bench"; }

 private:
  std::vector<uint8_t> descriptor_;
  std::vector<std::vector<uint8_t>> reports_;
  size_t next_ = 0;
};

std::vector<uint8_t> bridge_report() {
  fw::phantom::InputReport r;
  r.status = fw::phantom::kStatusHomed;
  r.counts = {1200, 2000, 3600, 100, -200, 300};
  const auto b = fw::phantom::encode_input(r);
  return {b.begin(), b.end()};
}

void BM_PhantomDecodeJointsAndStylusPose(benchmark::State& state) {
  SimClock clock;
  RepeatingHid hid(fw::phantom::report_descriptor(), {bridge_report()});
  drivers::PhantomDriver driver(hid, clock);
  for (auto _ : state) {
    auto s = driver.read(std::chrono::milliseconds(0));
    benchmark::DoNotOptimize(s);
  }
  if (driver.counters().bad_reports) state.SkipWithError("bad reports");
}
BENCHMARK(BM_PhantomDecodeJointsAndStylusPose);

void BM_PhantomFieldsThroughTheDescriptor(benchmark::State& state) {
  auto d = fw::hid::parse_descriptor(fw::phantom::report_descriptor());
  std::vector<fw::hid::FieldRef> refs;
  for (const auto& f : d->fields)
    if (f.kind == fw::hid::ReportKind::input && !f.constant())
      for (uint32_t k = 0; k < f.count; ++k) refs.push_back({&f, k});
  const auto report = bridge_report();
  for (auto _ : state) {
    int64_t sum = 0;
    for (const auto& r : refs) sum += *fw::hid::read_element(*r.field, r.index, report, true);
    benchmark::DoNotOptimize(sum);
  }
  state.counters["fields"] = static_cast<double>(refs.size());
}
BENCHMARK(BM_PhantomFieldsThroughTheDescriptor);

void BM_SpaceMouseReportThroughTheSixDofDriver(benchmark::State& state) {
  SimClock clock;
  const auto desc = fw::spacemouse::split_report_descriptor();
  RepeatingHid hid({desc.begin(), desc.end()}, {{0x01, 0x2D, 0x00, 0x10, 0x00, 0x28, 0x00}, {0x02, 0, 0, 0, 0, 0xEE, 0xFF}});
  auto driver = drivers::Hid6DofDriver::create(hid, clock, drivers::Hid6DofConfig::for_3dconnexion());
  for (auto _ : state) {
    auto s = (*driver)->read(std::chrono::milliseconds(0));
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_SpaceMouseReportThroughTheSixDofDriver);

void BM_ParseSpaceMouseDescriptor(benchmark::State& state) {
  const auto desc = fw::spacemouse::split_report_descriptor();
  for (auto _ : state) {
    auto d = fw::hid::parse_descriptor(desc);
    benchmark::DoNotOptimize(d);
  }
  state.counters["bytes"] = static_cast<double>(desc.size());
}
BENCHMARK(BM_ParseSpaceMouseDescriptor);

}  // namespace

BENCHMARK_MAIN();
