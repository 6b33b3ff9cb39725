#include "drivers/hid6dof/hid6dof_driver.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace pd::drivers {

namespace hid = fw::hid;

namespace {
constexpr std::array<uint16_t, 6> kAxisUsages = {hid::gd::kX, hid::gd::kY, hid::gd::kZ,
                                                 hid::gd::kRx, hid::gd::kRy, hid::gd::kRz};
constexpr std::array<const char*, 6> kAxisNames = {"X", "Y", "Z", "Rx", "Ry", "Rz"};

int source_index(uint16_t usage) {
  for (size_t i = 0; i < kAxisUsages.size(); ++i)
    if (kAxisUsages[i] == usage) return static_cast<int>(i);
  return -1;
}
}  // namespace

Hid6DofConfig Hid6DofConfig::for_3dconnexion() {
  Hid6DofConfig c;
  c.axes = {{{hid::gd::kX, 1.0, 1.0},
             {hid::gd::kZ, -1.0, 1.0},
             {hid::gd::kY, 1.0, 1.0},
             {hid::gd::kRx, 1.0, 1.0},
             {hid::gd::kRz, -1.0, 1.0},
             {hid::gd::kRy, 1.0, 1.0}}};
  return c;
}

std::expected<void, std::string> Hid6DofConfig::validate() const {
  static constexpr std::array<const char*, 6> kMaster = {"vx", "vy", "vz", "wx", "wy", "wz"};
  for (size_t i = 0; i < axes.size(); ++i) {
    if (source_index(axes[i].source) < 0)
      return std::unexpected(fmt::format("axis {}: source usage 0x{:02X} is not one of X..Rz (0x30-0x35)", kMaster[i],
                                         axes[i].source));
    if (axes[i].sign != 1.0 && axes[i].sign != -1.0)
      return std::unexpected(fmt::format("axis {}: sign {} (must be 1 or -1)", kMaster[i], axes[i].sign));
    if (!std::isfinite(axes[i].gain) || axes[i].gain < 0 || axes[i].gain > 10)
      return std::unexpected(fmt::format("axis {}: gain {} (must be in [0, 10])", kMaster[i], axes[i].gain));
  }
  if (!(dead_band >= 0 && dead_band < 0.9)) return std::unexpected(fmt::format("dead_band {} (must be in [0, 0.9))", dead_band));
  if (clutch_button < 0 || clutch_button > 32)
    return std::unexpected(fmt::format("clutch_button {} (0 for none, or 1-32)", clutch_button));
  return {};
}

std::expected<std::unique_ptr<Hid6DofDriver>, std::string> Hid6DofDriver::create(HidDevice& device, Clock& clock,
                                                                                  Hid6DofConfig config) {
  if (auto v = config.validate(); !v) return std::unexpected("6-DOF master config: " + v.error());
  std::unique_ptr<Hid6DofDriver> d(new Hid6DofDriver(device, clock, config));
  if (auto r = d->load_layout(); !r) return std::unexpected(r.error());
  return d;
}

std::expected<void, std::string> Hid6DofDriver::load_layout() {
  auto bytes = device_.report_descriptor();
  if (!bytes) return std::unexpected(fmt::format("{}: {}", device_.name(), bytes.error()));
  auto parsed = hid::parse_descriptor(*bytes);
  if (!parsed) return std::unexpected(fmt::format("{}: report descriptor: {}", device_.name(), parsed.error().what()));
  std::string missing;
  std::array<hid::FieldRef, 6> axes{};
  for (size_t i = 0; i < kAxisUsages.size(); ++i) {
    auto f = hid::find_usage(*parsed, hid::ReportKind::input, hid::usage(hid::page::kGenericDesktop, kAxisUsages[i]));
    if (!f) missing += std::string(missing.empty() ? "" : ", ") + kAxisNames[i];
    else axes[i] = *f;
  }
  if (!missing.empty())
    return std::unexpected(fmt::format("{}: not a 6-DOF controller: its descriptor declares no Generic Desktop {}",
                                       device_.name(), missing));
  // Moving the descriptor moves its field vector's buffer, so the references stay valid.
  descriptor_ = std::move(*parsed);
  axis_fields_ = axes;
  button_fields_.clear();
  for (const hid::Field& f : descriptor_.fields) {
    if (f.kind != hid::ReportKind::input || f.constant() || !f.variable()) continue;
    for (uint32_t k = 0; k < f.count; ++k) {
      const hid::Usage u = f.usage_of_element(k);
      if (hid::usage_page_of(u) == hid::page::kButton && hid::usage_id_of(u) >= 1 && hid::usage_id_of(u) <= 32)
        button_fields_.push_back({&f, k});
    }
  }
  raw_ = {};
  raw_time_ = {};
  buttons_ = 0;
  return {};
}

std::expected<std::optional<MasterState>, std::string> Hid6DofDriver::read(std::chrono::milliseconds timeout) {
  auto bytes = device_.read(timeout);
  if (!bytes) {
    ++counters_.read_errors;
    state_ = Hid6DofState::waiting;
    raw_ = {};   // never hold a deflection across an outage
    return std::unexpected(bytes.error());
  }
  // The epoch moves when the connection reopens the device, before any report of it.
  if (device_.epoch() != epoch_) {
    if (epoch_ != 0) ++counters_.reconnects;
    epoch_ = device_.epoch();
    epoch_start_ = clock_.now();
    armed_ = false;
    axis_reports_in_epoch_ = 0;
    // A reconnect may be another device with the same serial; take its layout afresh.
    if (auto r = load_layout(); !r) {
      ++counters_.bad_reports;
      epoch_ = 0;
      return std::unexpected(r.error());
    }
  }
  if (!*bytes) return std::optional<MasterState>{};
  const std::vector<uint8_t>& report = **bytes;
  auto id = hid::report_id_of(descriptor_, report);
  if (!id || (descriptor_.report_size(hid::ReportKind::input, *id) == 0)) {
    ++counters_.bad_reports;
    return std::unexpected(fmt::format("{}: input report {}: not declared by its descriptor", device_.name(),
                                       id ? fmt::format("id {}", *id) : id.error()));
  }
  const size_t want = descriptor_.report_size(hid::ReportKind::input, *id);
  if (report.size() != want) {
    ++counters_.bad_reports;
    return std::unexpected(fmt::format("{}: input report {}: {} bytes, its descriptor declares {}", device_.name(), *id,
                                       report.size(), want));
  }
  // All axes of the report are checked before any is taken: a bad report changes nothing.
  const TimePoint now = clock_.now();
  std::array<std::optional<double>, 6> fresh{};
  for (size_t i = 0; i < axis_fields_.size(); ++i) {
    const hid::Field& f = *axis_fields_[i].field;
    if (f.report_id != *id) continue;
    auto v = hid::read_element(f, axis_fields_[i].index, report, descriptor_.uses_report_ids);
    if (!v) {
      ++counters_.bad_reports;
      return std::unexpected(fmt::format("{}: axis {}: {}", device_.name(), kAxisNames[i], v.error()));
    }
    if (*v < f.logical_min || *v > f.logical_max) {
      if (f.flags & hid::flag::kNullState) {
        fresh[i] = 0.0;   // "no value" in the field's null state: no deflection
        continue;
      }
      // Devices overshoot their declared range a little; far outside it is not a deflection.
      const double extent = std::max(std::abs(double(f.logical_min)), std::abs(double(f.logical_max)));
      if (std::abs(double(*v)) > 2.0 * extent) {
        ++counters_.bad_reports;
        return std::unexpected(fmt::format("{}: axis {}: {} is far outside the declared {}..{}", device_.name(),
                                           kAxisNames[i], *v, f.logical_min, f.logical_max));
      }
    }
    fresh[i] = hid::centered(f, *v);
  }
  bool axes_here = false;
  for (size_t i = 0; i < fresh.size(); ++i)
    if (fresh[i]) {
      raw_[i] = *fresh[i];
      raw_time_[i] = now;
      axes_here = true;
    }
  if (axes_here) {
    rate_time_ = now;
    // At rest: every axis's latest value is zero (a split layout's other report still counts).
    bool at_rest = true;
    for (size_t i = 0; i < raw_.size(); ++i)
      if (raw_[i] != 0.0 && now - raw_time_[i] <= config_.stale_after) at_rest = false;
    if (at_rest || (axis_reports_in_epoch_ == 0 && now - epoch_start_ > config_.held_window)) armed_ = true;
    ++axis_reports_in_epoch_;
  }
  bool buttons_here = false;
  uint32_t buttons = 0;
  for (const hid::FieldRef& f : button_fields_) {
    if (f.field->report_id != *id) continue;
    buttons_here = true;
    auto v = hid::read_element(*f.field, f.index, report, descriptor_.uses_report_ids);
    if (v && *v) buttons |= 1u << (hid::usage_id_of(f.field->usage_of_element(f.index)) - 1);
  }
  if (buttons_here) buttons_ = buttons;
  ++counters_.reports;
  state_ = Hid6DofState::ready;

  MasterState s;
  s.time = now;
  s.rate_time = rate_time_;
  s.sequence = ++sequence_;
  s.control = MasterControl::rate;
  s.epoch = epoch_;
  s.homed = true;
  s.buttons = buttons_;
  s.button1 = buttons_ & 1u;
  s.button2 = buttons_ & 2u;
  s.clutch = config_.clutch_button > 0 && (buttons_ >> (config_.clutch_button - 1)) & 1u;
  const double db = config_.dead_band;
  for (size_t m = 0; m < 6; ++m) {
    const Hid6DofAxis& a = config_.axes[m];
    const size_t src = static_cast<size_t>(source_index(a.source));
    const double v = !armed_ || now - raw_time_[src] > config_.stale_after ? 0.0 : raw_[src];
    const double mag = std::abs(v) <= db ? 0.0 : (std::abs(v) - db) / (1.0 - db);
    s.rate[static_cast<Eigen::Index>(m)] = std::clamp(std::copysign(mag, v) * a.sign * a.gain, -1.0, 1.0);
  }
  return std::optional<MasterState>{s};
}

std::expected<void, std::string> Hid6DofDriver::set_force(const std::array<double, 3>& newtons, bool enable) {
  if (!enable && newtons[0] == 0 && newtons[1] == 0 && newtons[2] == 0) return {};
  return std::unexpected(fmt::format("{}: a 6-DOF HID controller has no force output", device_.name()));
}

}  // namespace pd::drivers
