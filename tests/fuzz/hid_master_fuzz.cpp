// libFuzzer target: a device serving an arbitrary descriptor and arbitrary reports to the
// 6-DOF master driver. The driver must refuse what it cannot use and, for what it accepts,
// report finite deflections within [-1, 1], counting every bad report.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

#include "drivers/hid6dof/hid6dof_driver.h"

namespace {

class FuzzHid final : public pd::drivers::HidDevice {
 public:
  std::vector<uint8_t> descriptor;
  std::deque<std::vector<uint8_t>> reports;
  std::expected<std::optional<std::vector<uint8_t>>, std::string> read(std::chrono::milliseconds) override {
    if (reports.empty()) return std::optional<std::vector<uint8_t>>{};
    auto r = std::move(reports.front());
    reports.pop_front();
    if (!r.empty() && r[0] == 0xEE && r.size() == 1) return std::unexpected(std::string("unplugged"));
    return std::optional<std::vector<uint8_t>>{std::move(r)};
  }
  std::expected<void, std::string> write(std::span<const uint8_t>) override { return {}; }
  std::expected<std::vector<uint8_t>, std::string> report_descriptor() override { return descriptor; }
  std::string name() const override { return "fuzz"; }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // [descriptor length][descriptor][report length][report]...
  if (size < 1) return 0;
  FuzzHid dev;
  size_t at = 1;
  const size_t n = std::min<size_t>(data[0], size - 1);
  dev.descriptor.assign(data + at, data + at + n);
  at += n;
  while (at < size) {
    const size_t len = std::min<size_t>(data[at], size - at - 1);
    dev.reports.emplace_back(data + at + 1, data + at + 1 + len);
    at += 1 + len;
  }
  pd::SimClock clock;
  auto driver = pd::drivers::Hid6DofDriver::create(dev, clock, pd::drivers::Hid6DofConfig::for_3dconnexion());
  if (!driver) return 0;
  uint64_t errors = 0, states = 0;
  while (!dev.reports.empty()) {
    auto s = (*driver)->read(std::chrono::milliseconds(0));
    if (!s) {
      ++errors;
      continue;
    }
    if (!*s) continue;
    ++states;
    for (int k = 0; k < 6; ++k)
      if (!std::isfinite((**s).rate[k]) || std::abs((**s).rate[k]) > 1.0) __builtin_trap();
  }
  const auto c = (*driver)->counters();
  if (c.reports != states || c.bad_reports + c.read_errors != errors) __builtin_trap();
  return 0;
}
