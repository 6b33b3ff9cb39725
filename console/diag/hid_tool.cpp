// pd-diag hid: list the HID devices, show a report descriptor as items and fields, dump a
// device's reports decoded through its own descriptor, record them and replay a recording.
#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include <fmt/format.h>

#include "console/common/cli.h"
#include "console/common/master_config.h"
#include "console/diag/diag_hid.h"
#include "console/diag/diag_tools.h"
#include "core/io/bounded_file.h"
#include "drivers/hid/hid_connection.h"
#include "drivers/hid/uhid_replay.h"
#include "drivers/hid6dof/hid6dof_driver.h"
#include "drivers/phantom/phantom_driver.h"
#include "firmware_iface/hid_descriptor.h"
#include "firmware_iface/hid_recording.h"
#include "firmware_iface/phantom_hid_report.h"
#include "mocks/hid/sim_spacemouse.h"

namespace pd::diag {
namespace {

namespace hid = fw::hid;

volatile std::sig_atomic_t g_interrupted = 0;

int usage_error(const std::string& what) {
  fmt::print(stderr, "pd-diag: hid {}\n", what);
  return 2;
}
int failure(const std::string& what) {
  fmt::print(stderr, "pd-diag: hid {}\n", what);
  return 1;
}

struct Options {
  std::string backend = "hidapi";
  std::string file, out, master_config;
  bool json = false, master = false, uhid = false;
  double speed = 1.0;
  int64_t count = 0;
  double duration_s = 0;
};

std::vector<cli::Flag> flags_for(const std::string& cmd, Options& o) {
  auto text = [](std::string& dst) {
    return [&dst](const std::string& v) -> std::expected<void, std::string> {
      if (v.empty()) return std::unexpected(std::string("needs a value"));
      dst = v;
      return {};
    };
  };
  auto on = [](bool& dst) {
    return [&dst](const std::string&) -> std::expected<void, std::string> {
      dst = true;
      return {};
    };
  };
  std::vector<cli::Flag> f;
  if (cmd != "replay") f.push_back({"backend", true, "", text(o.backend)});
  if (cmd != "record") f.push_back({"json", false, "", on(o.json)});
  if (cmd == "descriptor") f.push_back({"file", true, "", text(o.file)});
  if (cmd == "record") f.push_back({"out", true, "", text(o.out)});
  if (cmd == "dump" || cmd == "record") {
    f.push_back({"count", true, "", [&o](const std::string& v) -> std::expected<void, std::string> {
                   auto n = cli::parse_int(v, 1, INT64_MAX);
                   if (!n) return std::unexpected(n.error());
                   o.count = *n;
                   return {};
                 }});
    f.push_back({"duration", true, "", [&o](const std::string& v) -> std::expected<void, std::string> {
                   auto d = cli::parse_double(v, 1e-3, 1e6);
                   if (!d) return std::unexpected(d.error());
                   o.duration_s = *d;
                   return {};
                 }});
  }
  if (cmd == "replay") {
    f.push_back({"uhid", false, "", on(o.uhid)});
    f.push_back({"speed", true, "", [&o](const std::string& v) -> std::expected<void, std::string> {
                   auto d = cli::parse_double(v, 0.01, 100);
                   if (!d) return std::unexpected(d.error());
                   o.speed = *d;
                   return {};
                 }});
  }
  if (cmd == "dump" || cmd == "replay") {
    f.push_back({"master", false, "", on(o.master)});
    f.push_back({"master-config", true, "", text(o.master_config)});
  }
  return f;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) out += fmt::format("\\u{:04x}", c);
    else out += c;
  }
  return out + "\"";
}

// Names on the Phantom bridge's vendor page read as the bridge's fields.
std::string field_name(hid::Usage u, bool bridge) {
  if (bridge && hid::usage_page_of(u) == fw::phantom::kUsagePage) {
    std::string n = fw::phantom::usage_name(hid::usage_id_of(u));
    if (!n.empty()) return n;
  }
  return hid::usage_name(u);
}

bool is_bridge(uint16_t vid, uint16_t pid) { return vid == fw::phantom::kVendorId && pid == fw::phantom::kProductId; }

// ---- list ----

int list(DiagHid& h, const Options& o) {
  auto devices = h.backend->enumerate();
  if (!devices) return failure("list: " + devices.error());
  for (const auto& d : *devices) {
    if (o.json)
      fmt::print("{{\"vendor_id\":\"{:04x}\",\"product_id\":\"{:04x}\",\"serial\":{},\"path\":{},\"usage_page\":\"{:04x}\","
                 "\"usage\":\"{:04x}\",\"interface\":{},\"manufacturer\":{},\"product\":{}}}\n",
                 d.vendor_id, d.product_id, quoted(d.serial), quoted(d.path), d.usage_page, d.usage, d.interface_number,
                 quoted(d.manufacturer), quoted(d.product));
    else
      fmt::print("{:04x}:{:04x}  serial {:<12}  {:<32}  usage {:04x}:{:04x}  {}\n", d.vendor_id, d.product_id,
                 d.serial.empty() ? "-" : d.serial, d.path, d.usage_page, d.usage, quoted(d.product));
  }
  if (devices->empty() && !o.json)
    fmt::print(stderr, "pd-diag: hid list: no HID devices visible ({}; unplugged, or no permission for /dev/hidraw*: "
                       "install udev/70-pd-hid.rules)\n", h.backend->name());
  return 0;
}

// ---- descriptor ----

std::string page_name(uint32_t p) {
  switch (p) {
    case hid::page::kGenericDesktop: return "Generic Desktop";
    case hid::page::kSimulation: return "Simulation";
    case hid::page::kGenericDevice: return "Generic Device";
    case hid::page::kKeyboard: return "Keyboard";
    case hid::page::kLed: return "LED";
    case hid::page::kButton: return "Button";
    case hid::page::kConsumer: return "Consumer";
  }
  return p >= hid::page::kVendorFirst && p <= 0xFFFF ? fmt::format("Vendor 0x{:04X}", p) : fmt::format("0x{:X}", p);
}

// `page`: the usage page in effect, to name short usages.
std::string item_value(const hid::Item& it, uint16_t page, bool bridge) {
  if (it.long_item) return fmt::format("tag 0x{:02X}, {} bytes", it.tag, it.size);
  auto sgn = [&] {
    return it.size == 1 ? int32_t(int8_t(it.data)) : it.size == 2 ? int32_t(int16_t(it.data)) : int32_t(it.data);
  };
  const std::string name = hid::item_name(it);
  if (name == "Logical Minimum" || name == "Logical Maximum" || name == "Physical Minimum" || name == "Physical Maximum")
    return fmt::format("{}", sgn());
  if (name == "Collection") {
    static constexpr const char* kTypes[] = {"Physical", "Application", "Logical", "Report", "Named Array",
                                             "Usage Switch", "Usage Modifier"};
    return it.data < 7 ? kTypes[it.data] : fmt::format("0x{:02X}", it.data);
  }
  if (name == "Input" || name == "Output" || name == "Feature") {
    std::string f = it.data & hid::flag::kConstant ? "Const" : "Data";
    f += it.data & hid::flag::kVariable ? ",Var" : ",Array";
    f += it.data & hid::flag::kRelative ? ",Rel" : ",Abs";
    if (it.data & hid::flag::kNullState) f += ",Null";
    return f;
  }
  if (name == "Unit") return fmt::format("0x{:X} ({})", it.data, hid::unit_name(it.data));
  if (name == "Usage Page") return page_name(it.data);
  if (name == "Usage" || name == "Usage Minimum" || name == "Usage Maximum")
    return field_name(it.size == 4 ? it.data : hid::usage(page, static_cast<uint16_t>(it.data)), bridge);
  if (name == "Unit Exponent")
    return fmt::format("{}", (it.data & ~0xFu) == 0 ? (it.data >= 8 ? int(it.data) - 16 : int(it.data)) : sgn());
  if (name == "Report Size" || name == "Report Count" || name == "Report ID") return fmt::format("{}", it.data);
  if (it.size == 0) return "";
  return fmt::format("0x{:X}", it.data);
}

std::string flags_text(uint32_t f) {
  std::string s = f & hid::flag::kConstant ? "const" : "data";
  s += f & hid::flag::kVariable ? " var" : " array";
  s += f & hid::flag::kRelative ? " rel" : " abs";
  if (f & hid::flag::kNullState) s += " null";
  return s;
}

std::vector<std::string> field_usages(const hid::Field& f, bool bridge) {
  std::vector<std::string> out;
  if (f.constant()) return out;
  if (f.variable()) {
    for (uint32_t k = 0; k < f.count; ++k) out.push_back(field_name(f.usage_of_element(k), bridge));
  } else {
    for (const auto& r : f.usages)
      out.push_back(r.min == r.max ? field_name(r.min, bridge)
                                   : fmt::format("{}..{}", field_name(r.min, bridge), field_name(r.max, bridge)));
  }
  return out;
}

void print_descriptor(std::span<const uint8_t> bytes, const hid::ReportDescriptor& d, bool json, bool bridge) {
  if (json) {
    std::string items, fields;
    uint16_t page = 0;
    for (const auto& it : d.items) {
      const size_t len = it.long_item ? 3u + it.size : 1u + it.size;
      const std::string value = item_value(it, page, bridge);
      if (hid::item_name(it) == "Usage Page") page = static_cast<uint16_t>(it.data);
      items += fmt::format("{}{{\"offset\":{},\"bytes\":\"{}\",\"item\":{},\"value\":{},\"depth\":{}}}",
                           items.empty() ? "" : ",", it.offset, hid::to_hex(bytes.subspan(it.offset, len)),
                           quoted(hid::item_name(it)), quoted(value), it.depth);
    }
    for (const auto& f : d.fields) {
      std::string us;
      for (const auto& u : field_usages(f, bridge)) us += (us.empty() ? "" : ",") + quoted(u);
      fields += fmt::format(
          "{}{{\"kind\":\"{}\",\"report_id\":{},\"bit_offset\":{},\"bit_size\":{},\"count\":{},\"usages\":[{}],"
          "\"logical\":[{},{}],\"physical\":[{},{}],\"unit\":{},\"unit_exponent\":{},\"flags\":\"{}\"}}",
          fields.empty() ? "" : ",", hid::kind_name(f.kind), f.report_id, f.bit_offset, f.bit_size, f.count, us,
          f.logical_min, f.logical_max, f.physical_min, f.physical_max, quoted(hid::unit_name(f.unit)), f.unit_exponent,
          flags_text(f.flags));
    }
    std::string warnings;
    for (const auto& w : d.warnings) warnings += (warnings.empty() ? "" : ",") + quoted(w);
    fmt::print("{{\"size\":{},\"report_ids\":{},\"items\":[{}],\"fields\":[{}],\"warnings\":[{}]}}\n", bytes.size(),
               d.uses_report_ids, items, fields, warnings);
    return;
  }
  uint16_t page = 0;
  fmt::print("report descriptor: {} bytes, {} items, {} fields{}\n", bytes.size(), d.items.size(), d.fields.size(),
             d.uses_report_ids ? ", report ids" : "");
  for (const auto& it : d.items) {
    const size_t len = it.long_item ? 3u + it.size : 1u + it.size;
    std::string hex;
    for (size_t i = 0; i < len; ++i) hex += fmt::format("{:02X} ", bytes[it.offset + i]);
    const std::string name = hid::item_name(it);
    const std::string value = item_value(it, page, bridge);
    if (name == "Usage Page") page = static_cast<uint16_t>(it.data);
    fmt::print("  {:04d}  {:<15} {}{} {}\n", it.offset, hex, std::string(2 * static_cast<size_t>(it.depth), ' '), name,
               value.empty() ? "" : "(" + value + ")");
  }
  fmt::print("fields:\n");
  for (const auto& f : d.fields) {
    std::string us;
    for (const auto& u : field_usages(f, bridge)) us += (us.empty() ? "" : " ") + u;
    fmt::print("  {:<7} report {:<3} bits {:>4}+{}x{:<3} {:<18} logical {}..{}", hid::kind_name(f.kind), f.report_id,
               f.bit_offset, f.count, f.bit_size, flags_text(f.flags), f.logical_min, f.logical_max);
    if (f.physical_min || f.physical_max) fmt::print(" physical {}..{}", f.physical_min, f.physical_max);
    if (f.unit) fmt::print(" unit {} e{}", hid::unit_name(f.unit), f.unit_exponent);
    fmt::print("  {}\n", us.empty() ? "(padding)" : us);
  }
  // What the parser read as Linux reads it, or ignored: the device works, but its descriptor
  // says something other than it seems to.
  if (!d.warnings.empty()) {
    fmt::print("warnings:\n");
    for (const auto& w : d.warnings) fmt::print("  {}\n", w);
  }
}

// No device has a larger report descriptor than the kernel takes (HID_MAX_DESCRIPTOR_SIZE).
constexpr size_t kMaxDescriptor = 4096;
// Its hex text, with spaces, line breaks and comments: 1 MiB is room for any layout of the
// largest, and still no endless read of a device given by mistake (/dev/zero).
constexpr size_t kMaxDescriptorFile = size_t{1} << 20;
// Half an hour of a 1 kHz device's 64-byte reports, about, as `hid record` writes them.
constexpr size_t kMaxRecording = size_t{256} << 20;

// A descriptor file: raw bytes, or hex text (as usbhid-dump prints it), where lines starting
// with '#' are comments (as in tests/data/hid-descriptors).
std::expected<std::vector<uint8_t>, std::string> read_descriptor_file(const std::string& path) {
  auto file = io::read_bounded_file(path, kMaxDescriptorFile, "a report descriptor (at most 4096 bytes, or their hex text)");
  if (!file) return std::unexpected(file.error());
  const std::vector<uint8_t> raw(file->begin(), file->end());
  if (raw.empty()) return std::unexpected(fmt::format("{}: empty file", path));
  std::string uncommented;
  for (size_t i = 0; i < raw.size();) {
    size_t end = i;
    while (end < raw.size() && raw[end] != '\n') ++end;
    size_t first = i;
    while (first < end && (raw[first] == ' ' || raw[first] == '\t')) ++first;
    if (first == end || raw[first] != '#') uncommented.append(raw.begin() + i, raw.begin() + end);
    uncommented += '\n';
    i = end + 1;
  }
  const bool text = std::all_of(uncommented.begin(), uncommented.end(), [](char c) {
    return std::isxdigit(static_cast<unsigned char>(c)) || std::isspace(static_cast<unsigned char>(c));
  });
  // Larger than the kernel takes: no device's descriptor.
  auto not_a_descriptor = [&](size_t n) {
    return std::unexpected(fmt::format("{}: {} bytes: not a report descriptor (the kernel takes at most {})", path, n,
                                       kMaxDescriptor));
  };
  if (!text) {
    if (raw.size() > kMaxDescriptor) return not_a_descriptor(raw.size());
    return raw;
  }
  std::string hex;
  for (char c : uncommented)
    if (!std::isspace(static_cast<unsigned char>(c))) hex += c;
  auto bytes = hid::from_hex(hex);
  if (!bytes) return std::unexpected(fmt::format("{}: hex text: {}", path, bytes.error()));
  if (bytes->size() > kMaxDescriptor) return not_a_descriptor(bytes->size());
  return bytes;
}

// ---- opening one device ----

struct Opened {
  std::unique_ptr<drivers::HidDevice> device;
  drivers::HidDeviceInfo info;
};

std::expected<Opened, int> open_device(DiagHid& h, const std::string& cmd, const std::string& name) {
  auto m = parse_device(name);
  if (!m) return std::unexpected(usage_error(fmt::format("{}: DEVICE: {}", cmd, m.error())));
  auto list = h.backend->enumerate();
  if (!list) return std::unexpected(failure(fmt::format("{}: {}", cmd, list.error())));
  for (const auto& d : *list) {
    if (!m->matches(d)) continue;
    auto dev = h.backend->open(d);
    if (!dev) return std::unexpected(failure(fmt::format("{}: {}", cmd, dev.error())));
    return Opened{std::move(*dev), d};
  }
  return std::unexpected(failure(fmt::format("{}: {}: no such device on {} (pd-diag hid list shows what there is)",
                                             cmd, name, h.backend->name())));
}

// ---- dump, record, replay: one loop over a device's reports ----

class ReportPrinter {
 public:
  ReportPrinter(const hid::ReportDescriptor& d, bool json, bool bridge) : d_(d), json_(json), bridge_(bridge) {}
  // One line for one report; malformed reports get a line on stderr and count.
  void print(double t, std::span<const uint8_t> report) {
    auto id = hid::report_id_of(d_, report);
    const size_t want = id ? d_.report_size(hid::ReportKind::input, *id) : 0;
    if (!id || want == 0 || report.size() < want) {
      ++bad_;
      fmt::print(stderr, "pd-diag: ({:.6f}) {}: {}\n", t, hid::to_hex(report),
                 !id ? id.error() : want == 0 ? fmt::format("report id {} is not an input report of this device", *id)
                                              : fmt::format("{} bytes, the descriptor declares {}", report.size(), want));
      return;
    }
    std::string out;
    for (const auto& f : d_.fields) {
      if (f.kind != hid::ReportKind::input || f.report_id != *id || f.constant()) continue;
      if (f.variable()) {
        for (uint32_t k = 0; k < f.count; ++k) {
          auto v = hid::read_element(f, k, report, d_.uses_report_ids);
          if (!v) continue;
          const std::string n = field_name(f.usage_of_element(k), bridge_);
          out += json_ ? fmt::format("{}{}:{}", out.empty() ? "" : ",", quoted(n), *v) : fmt::format(" {}={}", n, *v);
        }
      } else {
        std::string active;
        for (uint32_t k = 0; k < f.count; ++k) {
          auto v = hid::read_element(f, k, report, d_.uses_report_ids);
          if (!v) continue;
          const hid::Usage u = f.usage_of_array_value(*v);
          if (u) active += fmt::format("{}{}", active.empty() ? "" : ",", json_ ? quoted(field_name(u, bridge_)) : field_name(u, bridge_));
        }
        const std::string n = f.usages.empty() ? "array" : field_name(f.usages.front().min, bridge_) + "[]";
        out += json_ ? fmt::format("{}{}:[{}]", out.empty() ? "" : ",", quoted(n), active)
                     : fmt::format(" {}=[{}]", n, active);
      }
    }
    if (json_) fmt::print("{{\"time\":{:.6f},\"report_id\":{},\"fields\":{{{}}}}}\n", t, *id, out);
    else fmt::print("({:.6f}) report {}:{}\n", t, *id, out);
    ++good_;
  }
  uint64_t bad() const { return bad_; }

 private:
  const hid::ReportDescriptor& d_;
  bool json_, bridge_;
  uint64_t good_ = 0, bad_ = 0;
};

// Remembers whether the device itself failed (as opposed to a report the driver refused).
class TransportWatch final : public drivers::HidDevice {
 public:
  explicit TransportWatch(drivers::HidDevice& d) : d_(d) {}
  std::expected<std::optional<std::vector<uint8_t>>, std::string> read(std::chrono::milliseconds t) override {
    auto r = d_.read(t);
    if (!r) failed = true;
    return r;
  }
  std::expected<void, std::string> write(std::span<const uint8_t> r) override { return d_.write(r); }
  std::expected<std::vector<uint8_t>, std::string> report_descriptor() override { return d_.report_descriptor(); }
  std::string name() const override { return d_.name(); }
  uint32_t epoch() const override { return d_.epoch(); }
  bool failed = false;

 private:
  drivers::HidDevice& d_;
};

// The master's view: what the driver makes of the reports (the Phantom's joints and stylus,
// or a 6-DOF controller's mapped deflection).
class MasterPrinter {
 public:
  static std::expected<MasterPrinter, std::string> create(drivers::HidDevice& dev, Clock& clock,
                                                          const drivers::HidDeviceInfo& info, const Options& o) {
    MasterPrinter p;
    p.json_ = o.json;
    if (is_bridge(info.vendor_id, info.product_id)) {
      p.phantom_ = std::make_unique<drivers::PhantomDriver>(dev, clock);
      return p;
    }
    drivers::Hid6DofConfig c = drivers::Hid6DofConfig::for_3dconnexion();
    if (!o.master_config.empty()) {
      auto loaded = console::load_master_config(o.master_config, info.vendor_id, info.product_id);
      if (!loaded) return std::unexpected(loaded.error());
      c = *loaded;
    }
    auto d = drivers::Hid6DofDriver::create(dev, clock, c);
    if (!d) return std::unexpected(d.error());
    p.six_ = std::move(*d);
    return p;
  }
  drivers::MasterDevice& device() { return phantom_ ? static_cast<drivers::MasterDevice&>(*phantom_) : *six_; }
  void print(double t, const drivers::MasterState& s) {
    const bool pos = s.control == drivers::MasterControl::position;
    const Eigen::Vector3d p = s.stylus.translation();
    if (json_) {
      if (pos)
        fmt::print("{{\"time\":{:.6f},\"sequence\":{},\"joints\":[{:.5f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f}],"
                   "\"stylus_m\":[{:.5f},{:.5f},{:.5f}],\"buttons\":{},\"clutch\":{},\"inkwell\":{},\"homed\":{},"
                   "\"fault\":{}}}\n",
                   t, s.sequence, s.joints[0], s.joints[1], s.joints[2], s.joints[3], s.joints[4], s.joints[5], p.x(),
                   p.y(), p.z(), s.buttons, s.clutch, s.in_inkwell, s.homed, s.device_fault);
      else
        fmt::print("{{\"time\":{:.6f},\"rate\":[{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}],\"buttons\":{},\"clutch\":{}}}\n",
                   t, s.rate[0], s.rate[1], s.rate[2], s.rate[3], s.rate[4], s.rate[5], s.buttons, s.clutch);
      return;
    }
    if (pos)
      fmt::print("({:.6f}) seq {} joints {:+.4f} {:+.4f} {:+.4f} {:+.4f} {:+.4f} {:+.4f} stylus {:+.4f} {:+.4f} {:+.4f} m "
                 "buttons {:02b}{}{}{}{}\n",
                 t, s.sequence, s.joints[0], s.joints[1], s.joints[2], s.joints[3], s.joints[4], s.joints[5], p.x(),
                 p.y(), p.z(), s.buttons, s.clutch ? " clutch" : "", s.in_inkwell ? " inkwell" : "",
                 s.homed ? "" : " unhomed", s.device_fault ? " FAULT" : "");
    else
      fmt::print("({:.6f}) rate v {:+.3f} {:+.3f} {:+.3f} w {:+.3f} {:+.3f} {:+.3f} buttons {:02b}{}\n", t, s.rate[0],
                 s.rate[1], s.rate[2], s.rate[3], s.rate[4], s.rate[5], s.buttons, s.clutch ? " clutch" : "");
  }

 private:
  std::unique_ptr<drivers::PhantomDriver> phantom_;
  std::unique_ptr<drivers::Hid6DofDriver> six_;
  bool json_ = false;
};

// Reads `dev` until the count, the duration, the source's end or Ctrl-C; `on_report` gets
// the time since the start and the bytes. Returns 1 if the device failed.
int read_loop(const std::string& cmd, drivers::HidDevice& dev, Clock& clock, const std::function<void()>& idle,
              const Options& o, const std::function<bool()>& finished,
              const std::function<void(double, std::span<const uint8_t>)>& on_report) {
  const TimePoint start = clock.now();
  int64_t n = 0;
  std::signal(SIGINT, [](int) { g_interrupted = 1; });
  while (!g_interrupted && (o.count == 0 || n < o.count)) {
    const double t = seconds(clock.now() - start);
    if (o.duration_s > 0 && t >= o.duration_s) break;
    auto r = dev.read(std::chrono::milliseconds(100));
    if (!r) return failure(fmt::format("{}: {}", cmd, r.error()));
    if (!*r) {
      if (finished && finished()) break;   // a recording played out
      idle();
      continue;
    }
    on_report(seconds(clock.now() - start), **r);
    ++n;
  }
  return 0;
}

int decode_reports(const std::string& cmd, drivers::HidDevice& dev, const drivers::HidDeviceInfo& info, Clock& clock,
                   const std::function<void()>& idle, const Options& o, const std::function<bool()>& finished) {
  auto desc = dev.report_descriptor();
  if (!desc) return failure(fmt::format("{}: {}: {}", cmd, dev.name(), desc.error()));
  auto parsed = hid::parse_descriptor(*desc);
  if (!parsed) return failure(fmt::format("{}: {}: report descriptor: {}", cmd, dev.name(), parsed.error().what()));
  if (o.master) {
    TransportWatch watch(dev);
    auto mp = MasterPrinter::create(watch, clock, info, o);
    if (!mp) return failure(fmt::format("{}: {}", cmd, mp.error()));
    const TimePoint start = clock.now();
    int64_t n = 0;
    uint64_t bad = 0;
    std::signal(SIGINT, [](int) { g_interrupted = 1; });
    while (!g_interrupted && (o.count == 0 || n < o.count)) {
      const double t = seconds(clock.now() - start);
      if (o.duration_s > 0 && t >= o.duration_s) break;
      auto s = mp->device().read(std::chrono::milliseconds(100));
      if (!s && watch.failed) return failure(fmt::format("{}: {}", cmd, s.error()));
      if (!s) {
        ++bad;
        fmt::print(stderr, "pd-diag: ({:.6f}) {}\n", t, s.error());
        continue;
      }
      if (!*s) {
        if (finished && finished()) break;
        idle();
        continue;
      }
      mp->print(seconds(clock.now() - start), **s);
      ++n;
    }
    return bad ? 1 : 0;
  }
  ReportPrinter printer(*parsed, o.json, is_bridge(info.vendor_id, info.product_id));
  const int rc = read_loop(cmd, dev, clock, idle, o, finished,
                           [&](double t, std::span<const uint8_t> r) { printer.print(t, r); });
  return rc ? rc : printer.bad() ? 1 : 0;
}

int record(DiagHid& h, drivers::HidDevice& dev, const drivers::HidDeviceInfo& info, const Options& o) {
  auto desc = dev.report_descriptor();
  if (!desc) return failure(fmt::format("record: {}: {}", dev.name(), desc.error()));
  // Write to a temporary name and rename at the end: an interrupted or failed recording
  // never leaves a half file under the name asked for, nor clobbers an earlier one.
  const std::string tmp = o.out + ".partial";
  std::ofstream out(tmp, std::ios::trunc);
  if (!out) return failure(fmt::format("record: {}: cannot open for writing", tmp));
  hid::Recording rec;
  rec.vendor_id = info.vendor_id;
  rec.product_id = info.product_id;
  rec.serial = info.serial;
  rec.product = info.product;
  rec.descriptor = *desc;
  out << hid::format_recording_header(rec);
  int64_t n = 0;
  const int rc = read_loop("record", dev, *h.clock, [&] { h.idle(); }, o, nullptr, [&](double t, std::span<const uint8_t> r) {
    out << hid::format_recorded_report({std::llround(t * 1e6), {r.begin(), r.end()}}) << '\n';
    ++n;
  });
  out.close();
  if (!out) return failure(fmt::format("record: {}: write failed ({} reports kept there)", tmp, n));
  if (rc != 0) {
    fmt::print(stderr, "pd-diag: hid record: {} reports before the failure kept in {}\n", n, tmp);
    return rc;
  }
  if (std::rename(tmp.c_str(), o.out.c_str()) != 0) return failure(fmt::format("record: {}: cannot rename to {}", tmp, o.out));
  fmt::print(stderr, "pd-diag: hid record: {} reports from {} to {}\n", n, dev.name(), o.out);
  return 0;
}

}  // namespace

int hid_tool(const std::vector<std::string>& args) {
  if (args.empty()) return usage_error("needs a command: list, descriptor, dump, record or replay");
  const std::string cmd = args[0];
  if (cmd != "list" && cmd != "descriptor" && cmd != "dump" && cmd != "record" && cmd != "replay")
    return usage_error(fmt::format("'{}': unknown command (list, descriptor, dump, record or replay)", cmd));
  Options o;
  auto positional = cli::parse_mixed({args.begin() + 1, args.end()}, flags_for(cmd, o));
  if (!positional) return usage_error(fmt::format("{}: {}", cmd, positional.error()));
  const size_t want = cmd == "list" || (cmd == "descriptor" && !o.file.empty()) ? 0 : 1;
  if (positional->size() != want)
    return usage_error(fmt::format("{}: expected {}", cmd,
                                   want == 0 ? "no arguments"
                                   : cmd == "replay" ? "FILE"
                                   : cmd == "descriptor" ? "DEVICE or --file FILE"
                                                         : "DEVICE"));
  if (cmd == "record" && o.out.empty()) return usage_error("record: --out: needs a file to write");
  // Found out before the recording, not at its end when it is renamed into place.
  if (std::error_code ec; cmd == "record" && std::filesystem::is_directory(o.out, ec))
    return usage_error(fmt::format("record: --out: {} is a folder: give the recording's file, e.g. {}/phantom.rec", o.out,
                                   o.out));
  if (!o.master_config.empty() && !o.master) return usage_error(fmt::format("{}: --master-config: needs --master", cmd));

  if (cmd == "descriptor" && !o.file.empty()) {
    auto bytes = read_descriptor_file(o.file);
    if (!bytes) return failure("descriptor: " + bytes.error());
    auto d = hid::parse_descriptor(*bytes);
    if (!d) return failure(fmt::format("descriptor: {}: {}", o.file, d.error().what()));
    print_descriptor(*bytes, *d, o.json, false);
    return 0;
  }
  if (cmd == "replay") {
    // Refused at its first line when it is no recording (an endless device, a descriptor), and
    // bounded: the whole text is held while it is parsed.
    auto text = io::read_bounded_file((*positional)[0], kMaxRecording,
                                      "a pd-diag hid recording (as hid record writes it; at most 256 MiB: record "
                                      "shorter runs with --duration)",
                                      "# pd-hid-recording");
    if (!text) return failure("replay: " + text.error());
    auto rec = hid::parse_recording(*text);
    if (!rec) return failure(fmt::format("replay: {}: {}", (*positional)[0], rec.error()));
    // On uhid the kernel takes reports of at most 4096 bytes: say so before creating a device
    // it would refuse.
    hid::ParseOptions po;
    if (o.uhid) po.max_report_buffer = hid::kUhidMaxReportBuffer;
    if (auto d = hid::parse_descriptor(rec->descriptor, po); !d)
      return failure(fmt::format("replay: {}: its report descriptor: {}{}", (*positional)[0], d.error().what(),
                                 o.uhid ? " (on uhid)" : ""));
    if (o.uhid) {
      if (o.master || o.json) return usage_error("replay: --uhid: plays to the kernel; --master and --json decode instead");
      static std::atomic<bool> stop{false};
      std::signal(SIGINT, [](int) { stop = true; });
      SteadyClock steady;
      drivers::UhidReplayOptions uo;
      uo.speed = o.speed;
      uo.stop = &stop;
      auto sent = drivers::play_on_uhid(*rec, steady, uo);
      if (!sent) return failure("replay: " + sent.error());
      fmt::print(stderr, "pd-diag: hid replay: {:04x}:{:04x} \"{}\": sent {} of {} reports on /dev/uhid, device removed\n",
                 rec->vendor_id, rec->product_id, rec->product, *sent, rec->reports.size());
      return 0;
    }
    SimClock clock;
    drivers::HidDeviceInfo info;
    info.path = (*positional)[0];
    info.vendor_id = rec->vendor_id;
    info.product_id = rec->product_id;
    info.serial = rec->serial;
    info.product = rec->product;
    std::vector<std::pair<int64_t, std::vector<uint8_t>>> reports;
    for (auto& r : rec->reports) reports.emplace_back(r.time_us, std::move(r.bytes));
    mocks::SimRecordedDevice dev(clock, rec->descriptor, info, std::move(reports));
    // Played on a simulated clock, microsecond steps: the same times as recorded, at once.
    auto idle = [&] { clock.sleep_for(std::chrono::microseconds(1)); };
    return decode_reports("replay", dev, info, clock, idle, o, [&] { return dev.finished(); });
  }

  auto h = open_hid(fmt::format("hid {}", cmd), o.backend);
  if (!h) return h.error();
  if (cmd == "list") return list(*h, o);
  auto dev = open_device(*h, cmd, (*positional)[0]);
  if (!dev) return dev.error();
  if (cmd == "descriptor") {
    auto bytes = dev->device->report_descriptor();
    if (!bytes) return failure(fmt::format("descriptor: {}: {}", dev->info.path, bytes.error()));
    auto d = hid::parse_descriptor(*bytes);
    if (!d) return failure(fmt::format("descriptor: {}: {}", dev->info.path, d.error().what()));
    print_descriptor(*bytes, *d, o.json, is_bridge(dev->info.vendor_id, dev->info.product_id));
    return 0;
  }
  if (cmd == "record") return record(*h, *dev->device, dev->info, o);
  return decode_reports("dump", *dev->device, dev->info, *h->clock, [&] { h->idle(); }, o, nullptr);
}

}  // namespace pd::diag
