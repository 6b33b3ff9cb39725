// The kernel's HID report-descriptor parser as the oracle, in the QEMU guest on uhid: every
// descriptor of the corpus (tests/data/hid-descriptors, real devices' descriptors and crafted
// edge cases, at the guest's /data/hid-descriptors) and the project's own (the Phantom
// bridge's, both SpaceMouse layouts) becomes a uhid device; Linux 6.1's hid-generic parses it,
// and /sys/kernel/debug/hid/<dev>/rdesc shows what it made of it. parse_descriptor must agree:
// the same verdict (the kernel refused: no UHID_START, "probe ... failed" in the kernel log,
// and rdesc holds the raw bytes only), and for an accepted descriptor the same reports and,
// field by field, the same usages, collections, logical and physical ranges, unit, exponent,
// size, count, offset and flags. Every disagreement is named in the failure message; the
// differences that are by design are named exceptions below (docs/kernel-tests.md lists them).
//
// The kernel prints usages and units as names from its own tables (GenericDesktop.X,
// Unit(SI Linear : Centimeter)). Rather than carry a copy of those tables, the test asks the
// kernel: calibration devices whose fields list, one after another, every usage and every unit
// our parse produced, in a known order; what the kernel prints for the k-th is the text of the
// k-th. A usage we read differently from the kernel then prints differently, and is caught.
#include <gtest/gtest.h>

#include <dirent.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "drivers/hid/uhid_device.h"
#include "firmware_iface/hid_descriptor.h"
#include "firmware_iface/phantom_hid_report.h"
#include "firmware_iface/spacemouse_hid.h"

namespace pd {
namespace {

namespace hid = fw::hid;
using namespace std::chrono_literals;

// pid.codes' vendor id: no driver or quirk of Linux 6.1 names it (hid-ids.h, hid-quirks.c),
// so hid-generic binds every device as it is and no report_fixup rewrites a byte. Bluetooth,
// as UhidIdentity says; the bus changes nothing in hid-core's parse.
constexpr uint16_t kBus = 0x05;
constexpr uint16_t kVendor = 0x1209;
constexpr uint16_t kFirstProduct = 0x0100, kFirstCalibrationProduct = 0x0F00;

// ---- the corpus ----

struct Descriptor {
  std::string name;
  std::vector<uint8_t> bytes;
  std::optional<bool> kernel_accepts;   // what the file records ("# kernel: accept|refuse ..."), if anything
};

std::string corpus_dir() {
  const char* d = std::getenv("PD_HID_CORPUS");
  return d ? d : "/data/hid-descriptors";
}

std::vector<Descriptor> load_corpus(std::string* error) {
  namespace fs = std::filesystem;
  std::vector<Descriptor> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(corpus_dir(), ec)) {
    if (e.path().extension() != ".hex") continue;
    Descriptor d;
    d.name = e.path().filename().string();
    std::ifstream in(e.path());
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("# kernel: ", 0) == 0) d.kernel_accepts = line.substr(10) == "accept";
      if (line.empty() || line[0] == '#') continue;
      std::istringstream words(line);
      for (std::string w; words >> w;) {
        if (w.size() != 2 || !std::isxdigit(static_cast<unsigned char>(w[0])) ||
            !std::isxdigit(static_cast<unsigned char>(w[1]))) {
          *error = fmt::format("{}: '{}' is not a hex byte", d.name, w);
          return {};
        }
        d.bytes.push_back(static_cast<uint8_t>(std::stoul(w, nullptr, 16)));
      }
    }
    out.push_back(std::move(d));
  }
  if (ec) *error = fmt::format("{}: {}", corpus_dir(), ec.message());
  std::sort(out.begin(), out.end(), [](const Descriptor& a, const Descriptor& b) { return a.name < b.name; });
  // The project's own descriptors, as the bridge firmware and the SpaceMouse mock serve them.
  auto own = [&](std::string name, std::span<const uint8_t> b) { out.push_back({std::move(name), {b.begin(), b.end()}, true}); };
  own("project: Phantom bridge", fw::phantom::report_descriptor());
  own("project: SpaceNavigator-shaped (split)", fw::spacemouse::split_report_descriptor());
  own("project: SpaceMouse-shaped (combined)", fw::spacemouse::combined_report_descriptor());
  return out;
}

// ---- the kernel's side ----

// The kernel log from now on, to tell a refused descriptor (the driver core's "probe of DEV
// failed") and to show what hid-core said about it.
class KernelLog {
 public:
  KernelLog() : fd_(::open("/dev/kmsg", O_RDONLY | O_NONBLOCK | O_CLOEXEC)) {
    if (fd_ >= 0) ::lseek(fd_, 0, SEEK_END);
  }
  ~KernelLog() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool ok() const { return fd_ >= 0; }
  // The messages since the last call (one record a read; EAGAIN: none left; EPIPE: records
  // lost to the ring, go on).
  std::vector<std::string> take() {
    std::vector<std::string> out;
    char buf[8192];
    for (;;) {
      const ssize_t n = ::read(fd_, buf, sizeof buf - 1);
      if (n < 0 && errno == EPIPE) continue;
      if (n <= 0) break;
      std::string rec(buf, static_cast<size_t>(n));
      const size_t semi = rec.find(';');
      if (semi == std::string::npos) continue;
      std::string text = rec.substr(semi + 1);
      text = text.substr(0, text.find('\n'));
      out.push_back(std::move(text));
    }
    return out;
  }

 private:
  int fd_;
};

struct KernelField {
  std::optional<std::string> physical, logical, application;
  std::vector<std::string> usages;
  std::optional<std::pair<int64_t, int64_t>> logical_range, physical_range;
  int64_t unit_exponent = 0;
  std::optional<std::string> unit;   // the whole "Unit(...)" text
  uint32_t size = 0, count = 0, offset = 0, flags = 0;
};

struct KernelReport {
  hid::ReportKind kind = hid::ReportKind::input;
  unsigned id = 0;
  std::vector<KernelField> fields;
};

struct KernelDump {
  std::vector<uint8_t> bytes;
  std::vector<KernelReport> reports;
};

std::optional<hid::ReportKind> kind_named(const std::string& s) {
  if (s == "INPUT") return hid::ReportKind::input;
  if (s == "OUTPUT") return hid::ReportKind::output;
  if (s == "FEATURE") return hid::ReportKind::feature;
  return std::nullopt;
}

// "Name(value)" -> value, when the line (less its indent) starts with "Name(".
std::optional<std::string> value_of(const std::string& line, const std::string& name) {
  if (line.rfind(name + "(", 0) != 0 || line.back() != ')') return std::nullopt;
  return line.substr(name.size() + 1, line.size() - name.size() - 2);
}

// The text of /sys/kernel/debug/hid/<dev>/rdesc: the bytes on one line, an empty line, the
// reports and their fields (indented 2, 4, 6 and 8), an empty line, the input mapping (not
// the descriptor's, hid-input's: not read).
std::expected<KernelDump, std::string> parse_rdesc(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  if (lines.size() < 2 || !lines[1].empty()) return std::unexpected(std::string("no byte line and empty line"));
  KernelDump d;
  std::istringstream bytes(lines[0]);
  for (std::string w; bytes >> w;) d.bytes.push_back(static_cast<uint8_t>(std::stoul(w, nullptr, 16)));
  KernelField* f = nullptr;
  for (size_t n = 2; n < lines.size() && !lines[n].empty(); ++n) {
    const std::string& line = lines[n];
    auto bad = [&] { return std::unexpected(fmt::format("line {}: unexpected: '{}'", n + 1, line)); };
    if (line.rfind("        ", 0) == 0) {
      if (!f) return bad();
      f->usages.push_back(line.substr(8));
      continue;
    }
    if (line.rfind("      ", 0) == 0) {
      if (!f) return bad();
      const std::string l = line.substr(6);
      auto num = [&](const std::string& name) -> std::optional<int64_t> {
        auto v = value_of(l, name);
        if (!v) return std::nullopt;
        return std::stoll(*v);
      };
      if (auto v = value_of(l, "Physical")) f->physical = *v;
      else if (auto v = value_of(l, "Logical")) f->logical = *v;
      else if (auto v = value_of(l, "Application")) f->application = *v;
      else if (num("Usage")) {}
      else if (auto v = num("Logical Minimum")) f->logical_range = {*v, 0};
      else if (auto v = num("Logical Maximum")) {
        if (!f->logical_range) return bad();
        f->logical_range->second = *v;
      } else if (auto v = num("Physical Minimum")) f->physical_range = {*v, 0};
      else if (auto v = num("Physical Maximum")) {
        if (!f->physical_range) return bad();
        f->physical_range->second = *v;
      } else if (auto v = num("Unit Exponent")) f->unit_exponent = *v;
      else if (l.rfind("Unit(", 0) == 0) f->unit = l;
      else if (auto v = num("Report Size")) f->size = static_cast<uint32_t>(*v);
      else if (auto v = num("Report Count")) f->count = static_cast<uint32_t>(*v);
      else if (auto v = num("Report Offset")) f->offset = static_cast<uint32_t>(*v);
      else if (auto v = value_of(l, "Flags")) {
        static const std::vector<std::pair<std::string, uint32_t>> kBits = {
            {"Constant", 1u << 0}, {"Variable", 1u << 1}, {"Relative", 1u << 2}, {"Wrap", 1u << 3},
            {"NonLinear", 1u << 4}, {"NoPreferredState", 1u << 5}, {"NullState", 1u << 6},
            {"Volatile", 1u << 7}, {"BufferedByte", 1u << 8}, {"Array", 0}, {"Absolute", 0}};
        std::istringstream tokens(*v);
        for (std::string t; tokens >> t;) {
          auto it = std::find_if(kBits.begin(), kBits.end(), [&](const auto& b) { return b.first == t; });
          if (it == kBits.end()) return bad();
          f->flags |= it->second;
        }
      } else {
        return bad();
      }
      continue;
    }
    if (line.rfind("    Field(", 0) == 0) {
      if (d.reports.empty()) return bad();
      f = &d.reports.back().fields.emplace_back();
      continue;
    }
    if (line.rfind("  ", 0) == 0) {   // "  INPUT[INPUT]", "  FEATURE(5)[FEATURE]"
      const std::string l = line.substr(2);
      const size_t open = l.find_first_of("([");
      auto kind = open == std::string::npos ? std::nullopt : kind_named(l.substr(0, open));
      if (!kind) return bad();
      KernelReport r;
      r.kind = *kind;
      if (l[open] == '(') r.id = static_cast<unsigned>(std::stoul(l.substr(open + 1)));
      d.reports.push_back(std::move(r));
      f = nullptr;
      continue;
    }
    return bad();
  }
  return d;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct KernelResult {
  bool accepted = false;
  std::string device;                 // BUS:VID:PID.NNNN
  KernelDump dump;
  std::vector<std::string> messages;  // the kernel log's lines about the device
  std::string error;                  // the test could not tell (no device, no verdict, no dump)
};

// Creates the device, waits for the kernel's verdict, reads its dump, removes the device.
KernelResult ask_kernel(KernelLog& log, const std::string& name, std::span<const uint8_t> bytes, uint16_t product) {
  KernelResult r;
  log.take();
  drivers::UhidIdentity id{"pd-oracle " + name, name.substr(0, 60), kBus, kVendor, product};
  auto dev = drivers::UhidDevice::create(id, bytes);
  if (!dev) {
    r.error = dev.error();
    return r;
  }
  const std::string prefix = fmt::format("{:04X}:{:04X}:{:04X}.", kBus, kVendor, product);
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  // The debugfs directory appears when hid-core adds the device, before any driver probes.
  while (r.device.empty() && std::chrono::steady_clock::now() < deadline) {
    if (DIR* dir = ::opendir("/sys/kernel/debug/hid")) {
      while (dirent* e = ::readdir(dir))
        if (std::string(e->d_name).rfind(prefix, 0) == 0) r.device = e->d_name;
      ::closedir(dir);
    }
    if (r.device.empty()) std::this_thread::sleep_for(10ms);
  }
  if (r.device.empty()) {
    r.error = "no /sys/kernel/debug/hid/" + prefix + "* within 30 s";
    return r;
  }
  // Accepted: hid-generic parsed it and started the device (UHID_START). Refused: the driver
  // core says the probe failed. The loop also answers the report requests hid-input makes.
  bool verdict = false;
  while (!verdict && std::chrono::steady_clock::now() < deadline) {
    auto started = (*dev)->wait_started(20ms);
    if (!started) {
      r.error = started.error();
      return r;
    }
    if (*started) {
      r.accepted = verdict = true;
      break;
    }
    for (auto& m : log.take()) {
      if (m.find(r.device) != std::string::npos) r.messages.push_back(m);
      if (m.find("probe of " + r.device + " failed") != std::string::npos) verdict = true;
    }
  }
  if (!verdict) {
    r.error = "neither UHID_START nor a failed probe within 30 s";
    return r;
  }
  // rdesc waits for the probe to end (driver_input_lock), and the probe may wait for us:
  // hid-input gets and sets feature reports (a Resolution Multiplier's), which uhid hands to
  // user space with a 5 s timeout. Answer them (UhidDevice refuses them) while reading.
  std::atomic<bool> done{false};
  std::thread pump([&] {
    while (!done)
      if (!(*dev)->next_output(20ms)) break;
  });
  auto dump = parse_rdesc(read_file("/sys/kernel/debug/hid/" + r.device + "/rdesc"));
  done = true;
  pump.join();
  if (!dump) r.error = r.device + "/rdesc: " + dump.error();
  else r.dump = std::move(*dump);
  dev->reset();   // unplug: the next device's directory is its own
  for (auto& m : log.take())
    if (m.find(r.device) != std::string::npos) r.messages.push_back(m);
  return r;
}

// ---- our side, in the kernel's terms ----

// A field's usages one per element as Linux lists them: max(usages, Report Count), the last
// repeating.
std::vector<hid::Usage> element_usages(const hid::Field& f) {
  std::vector<hid::Usage> out;
  for (const auto& r : f.usages)
    for (uint64_t u = r.min; u <= r.max; ++u) out.push_back(static_cast<hid::Usage>(u));
  while (!out.empty() && out.size() < f.count) out.push_back(out.back());
  return out;
}

// The usage of the innermost collection of `type` around the field, as hid-core looks it up.
hid::Usage enclosing(const hid::ReportDescriptor& d, const hid::Field& f, hid::CollectionType type) {
  for (int c = f.collection; c >= 0; c = d.collections[static_cast<size_t>(c)].parent)
    if (d.collections[static_cast<size_t>(c)].type == type) return d.collections[static_cast<size_t>(c)].usage;
  return 0;
}

// Linux lists as fields the main items that have usages.
std::vector<const hid::Field*> fields_of(const hid::ReportDescriptor& d, hid::ReportKind kind, unsigned id) {
  std::vector<const hid::Field*> out;
  for (const auto& f : d.fields)
    if (f.kind == kind && f.report_id == id && !f.usages.empty()) out.push_back(&f);
  return out;
}

// ---- calibration: the kernel's text for each usage and unit ----

struct Names {
  std::map<hid::Usage, std::string> usage;
  std::map<uint32_t, std::string> unit;
};

void put16(std::vector<uint8_t>& b, uint8_t prefix, uint32_t v) {
  b.insert(b.end(), {prefix, static_cast<uint8_t>(v), static_cast<uint8_t>(v >> 8)});
}

// Descriptors whose array fields list the usages in order, at most 12288 a field, 200 fields
// a descriptor (Linux keeps 256 a report) and about 3.5 KiB (uhid takes 4096).
std::vector<std::pair<std::vector<uint8_t>, std::vector<hid::Usage>>> usage_calibrations(const std::set<hid::Usage>& all) {
  std::vector<std::pair<std::vector<uint8_t>, std::vector<hid::Usage>>> out;
  std::vector<uint8_t> b;
  std::vector<hid::Usage> order;
  size_t fields = 0;
  auto start = [&] {
    b = {0x75, 0x08, 0x95, 0x01};   // Report Size 8, Count 1; logical 0..0
    order.clear();
    fields = 0;
  };
  auto flush = [&] {
    if (!order.empty()) out.emplace_back(b, order);
    start();
  };
  start();
  std::vector<hid::Usage> list(all.begin(), all.end());
  size_t k = 0;
  while (k < list.size()) {
    if (b.size() > 3500 || fields == 200) flush();
    // One field: runs of consecutive ids on one page, up to 12288 usages.
    const uint16_t page = hid::usage_page_of(list[k]);
    put16(b, 0x06, page);
    size_t in_field = 0;
    while (k < list.size() && hid::usage_page_of(list[k]) == page && in_field < 12288 && b.size() < 3900) {
      size_t end = k;
      while (end + 1 < list.size() && list[end + 1] == list[end] + 1 && hid::usage_page_of(list[end + 1]) == page &&
             in_field + (end + 1 - k) < 12288)
        ++end;
      if (end == k) {
        put16(b, 0x0A, hid::usage_id_of(list[k]));
      } else {
        put16(b, 0x1A, hid::usage_id_of(list[k]));
        put16(b, 0x2A, hid::usage_id_of(list[end]));
      }
      for (size_t n = k; n <= end; ++n) order.push_back(list[n]);
      in_field += end - k + 1;
      k = end + 1;
    }
    b.insert(b.end(), {0x81, 0x00});   // Input (Data, Array, Absolute)
    ++fields;
  }
  flush();
  return out;
}

std::vector<std::pair<std::vector<uint8_t>, std::vector<uint32_t>>> unit_calibrations(const std::set<uint32_t>& all) {
  std::vector<std::pair<std::vector<uint8_t>, std::vector<uint32_t>>> out;
  std::vector<uint8_t> b = {0x05, 0x01, 0x75, 0x08, 0x95, 0x01};
  std::vector<uint32_t> order;
  for (uint32_t u : all) {
    if (order.size() == 200) {
      out.emplace_back(b, order);
      b = {0x05, 0x01, 0x75, 0x08, 0x95, 0x01};
      order.clear();
    }
    b.insert(b.end(), {0x67, static_cast<uint8_t>(u), static_cast<uint8_t>(u >> 8), static_cast<uint8_t>(u >> 16),
                       static_cast<uint8_t>(u >> 24), 0x09, 0x30, 0x81, 0x02});
    order.push_back(u);
  }
  if (!order.empty()) out.emplace_back(b, order);
  return out;
}

// ---- the comparison ----

// Differences that are right by design (docs/kernel-tests.md). Each one is counted and
// printed; each is recognised by exactly its own shape, so it hides nothing else.
enum class ByDesign {
  // Linux lists a main item with usages but Report Size or Count 0 as a field of no bits; we
  // list no field for it, since it carries nothing (its report still exists on both sides).
  kZeroBitField,
  // Linux keeps 256 fields with usages a report and drops the rest (hid_register_field); we
  // keep them, since hidraw carries their bits and a driver may read them.
  kFieldBeyond256,
  // An unsigned 32-bit maximum above INT32_MAX: Linux stores it in an s32 and prints it
  // negative; we keep the minimum's sign and saturate at INT32_MAX.
  kUnsignedMaximumAboveInt32,
};
const char* by_design_name(ByDesign e) {
  switch (e) {
    case ByDesign::kZeroBitField: return "zero-bit field";
    case ByDesign::kFieldBeyond256: return "field beyond Linux's 256";
    case ByDesign::kUnsignedMaximumAboveInt32: return "unsigned maximum above INT32_MAX";
  }
  return "?";
}

struct Comparison {
  std::vector<std::string> disagreements;
  std::map<ByDesign, int> by_design;
  size_t fields_compared = 0, fields_agreeing = 0;
};

std::string text_or(const Names& names, hid::Usage u) {
  auto it = names.usage.find(u);
  return it != names.usage.end() ? it->second : fmt::format("(uncalibrated usage 0x{:08X})", u);
}

void compare_ranges(const char* what, int32_t our_min, int32_t our_max, const std::optional<std::pair<int64_t, int64_t>>& k,
                    std::vector<std::string>& diffs, Comparison& c) {
  // The kernel prints a range only when its ends differ.
  const bool saturated = our_min >= 0 && our_max == INT32_MAX && k && k->second < 0 && k->first == our_min;
  if (saturated) {
    ++c.by_design[ByDesign::kUnsignedMaximumAboveInt32];
    return;
  }
  if (our_min == our_max) {
    if (k) diffs.push_back(fmt::format("{} {}..{}, ours {}..{}", what, k->first, k->second, our_min, our_max));
    return;
  }
  if (!k || k->first != our_min || k->second != our_max)
    diffs.push_back(k ? fmt::format("{} {}..{}, ours {}..{}", what, k->first, k->second, our_min, our_max)
                      : fmt::format("{}: none (ends equal), ours {}..{}", what, our_min, our_max));
}

Comparison compare(const hid::ReportDescriptor& d, const KernelDump& k, const Names& names) {
  Comparison c;
  for (const hid::ReportKind kind : {hid::ReportKind::input, hid::ReportKind::output, hid::ReportKind::feature}) {
    std::vector<const KernelReport*> kr;
    for (const auto& r : k.reports)
      if (r.kind == kind) kr.push_back(&r);
    std::vector<const hid::Report*> ours;
    for (const auto& r : d.reports)
      if (r.kind == kind) ours.push_back(&r);
    auto ids = [](const auto& v) {
      std::string s;
      for (const auto* r : v) s += fmt::format("{}{}", s.empty() ? "" : " ", unsigned{r->id});
      return s;
    };
    if (kr.size() != ours.size() ||
        !std::equal(kr.begin(), kr.end(), ours.begin(), [](const auto* a, const auto* b) { return a->id == b->id; })) {
      c.disagreements.push_back(fmt::format("{} reports: kernel [{}], ours [{}]", hid::kind_name(kind), ids(kr), ids(ours)));
      continue;
    }
    const bool kernel_numbered = std::any_of(kr.begin(), kr.end(), [](const auto* r) { return r->id != 0; });
    if (kernel_numbered != d.numbered(kind))
      c.disagreements.push_back(fmt::format("{} reports numbered: kernel {}, ours {}", hid::kind_name(kind),
                                            kernel_numbered, d.numbered(kind)));
    for (const KernelReport* r : kr) {
      const std::string where = fmt::format("{} report {}", hid::kind_name(kind), r->id);
      std::vector<const KernelField*> kf;
      for (const auto& f : r->fields) {
        if (uint64_t{f.size} * f.count == 0) ++c.by_design[ByDesign::kZeroBitField];
        else kf.push_back(&f);
      }
      std::vector<const hid::Field*> of = fields_of(d, kind, r->id);
      // The kernel stopped at 256 fields (zero-bit ones among them, which we do not list):
      // ours after the one matching its last are those it dropped.
      if (r->fields.size() == 256 && of.size() > kf.size()) {
        c.by_design[ByDesign::kFieldBeyond256] += static_cast<int>(of.size() - kf.size());
        of.resize(kf.size());
      }
      if (kf.size() != of.size()) {
        c.disagreements.push_back(fmt::format("{}: kernel {} fields with data, ours {}", where, kf.size(), of.size()));
        continue;
      }
      for (size_t n = 0; n < kf.size(); ++n) {
        const KernelField& kfield = *kf[n];
        const hid::Field& f = *of[n];
        std::vector<std::string> diffs;
        const auto us = element_usages(f);
        if (us.size() != kfield.usages.size()) {
          diffs.push_back(fmt::format("{} usages, ours {}", kfield.usages.size(), us.size()));
        } else {
          for (size_t j = 0; j < us.size(); ++j)
            if (text_or(names, us[j]) != kfield.usages[j]) {
              diffs.push_back(fmt::format("usage {}: {}, ours {} (0x{:08X})", j, kfield.usages[j], text_or(names, us[j]), us[j]));
              break;
            }
        }
        auto collection = [&](const char* what, hid::CollectionType t, const std::optional<std::string>& kv) {
          const hid::Usage u = enclosing(d, f, t);
          const std::optional<std::string> ov = u ? std::optional<std::string>(text_or(names, u)) : std::nullopt;
          if (ov != kv) diffs.push_back(fmt::format("{} {}, ours {}", what, kv.value_or("none"), ov.value_or("none")));
        };
        collection("Physical", hid::CollectionType::physical, kfield.physical);
        collection("Logical", hid::CollectionType::logical, kfield.logical);
        collection("Application", hid::CollectionType::application, kfield.application);
        compare_ranges("Logical", f.logical_min, f.logical_max, kfield.logical_range, diffs, c);
        compare_ranges("Physical", f.physical_min, f.physical_max, kfield.physical_range, diffs, c);
        if (kfield.unit_exponent != f.unit_exponent)
          diffs.push_back(fmt::format("Unit Exponent {}, ours {}", kfield.unit_exponent, f.unit_exponent));
        std::optional<std::string> our_unit;
        if (f.unit) {
          auto it = names.unit.find(f.unit);
          our_unit = it != names.unit.end() ? it->second : fmt::format("(uncalibrated unit 0x{:X})", f.unit);
        }
        if (our_unit != kfield.unit)
          diffs.push_back(fmt::format("{}, ours {}", kfield.unit.value_or("no Unit"), our_unit.value_or("no Unit")));
        if (kfield.size != f.bit_size) diffs.push_back(fmt::format("Report Size {}, ours {}", kfield.size, f.bit_size));
        if (kfield.count != f.count) diffs.push_back(fmt::format("Report Count {}, ours {}", kfield.count, f.count));
        if (kfield.offset != f.bit_offset)
          diffs.push_back(fmt::format("Report Offset {}, ours {}", kfield.offset, f.bit_offset));
        if (kfield.flags != (f.flags & 0x1FF))
          diffs.push_back(fmt::format("Flags 0x{:X}, ours 0x{:X}", kfield.flags, f.flags & 0x1FF));
        ++c.fields_compared;
        if (diffs.empty()) {
          ++c.fields_agreeing;
          continue;
        }
        std::string all;
        for (const auto& s : diffs) all += (all.empty() ? "" : "; ") + s;
        c.disagreements.push_back(fmt::format("{} field {} (our byte {}): {}", where, n, f.descriptor_offset, all));
      }
    }
  }
  return c;
}

std::string hex(std::span<const uint8_t> b) {
  std::string s;
  for (uint8_t x : b) s += fmt::format("{:02x} ", x);
  return s;
}

TEST(HidOracle, OurDescriptorParseAgreesWithTheKernels) {
  std::string error;
  const std::vector<Descriptor> corpus = load_corpus(&error);
  ASSERT_TRUE(error.empty()) << error;
  // The corpus's own count, so that a missing /data copy cannot pass as an empty success.
  ASSERT_GE(corpus.size(), 70u) << "corpus at " << corpus_dir();
  KernelLog log;
  ASSERT_TRUE(log.ok()) << "/dev/kmsg: " << std::strerror(errno);

  // Ours first: the usages and units to calibrate.
  const hid::ParseOptions uhid{hid::kUhidMaxReportBuffer};
  std::vector<std::expected<hid::ReportDescriptor, hid::ParseError>> ours;
  std::set<hid::Usage> usages;
  std::set<uint32_t> units;
  for (const auto& c : corpus) {
    ours.push_back(hid::parse_descriptor(c.bytes, uhid));
    if (!ours.back()) continue;
    const auto& d = *ours.back();
    for (const auto& f : d.fields) {
      if (f.usages.empty()) continue;
      for (hid::Usage u : element_usages(f)) usages.insert(u);
      if (f.unit) units.insert(f.unit);
      for (auto t : {hid::CollectionType::physical, hid::CollectionType::logical, hid::CollectionType::application})
        if (hid::Usage u = enclosing(d, f, t)) usages.insert(u);
    }
  }
  Names names;
  uint16_t product = kFirstCalibrationProduct;
  for (const auto& [bytes, order] : usage_calibrations(usages)) {
    auto r = ask_kernel(log, "usage calibration", bytes, product++);
    ASSERT_TRUE(r.error.empty() && r.accepted) << "usage calibration: " << r.error << " " << hex(bytes);
    std::vector<std::string> texts;
    for (const auto& rep : r.dump.reports)
      for (const auto& f : rep.fields) texts.insert(texts.end(), f.usages.begin(), f.usages.end());
    ASSERT_EQ(texts.size(), order.size()) << "usage calibration: " << hex(bytes);
    for (size_t k = 0; k < order.size(); ++k) names.usage[order[k]] = texts[k];
  }
  for (const auto& [bytes, order] : unit_calibrations(units)) {
    auto r = ask_kernel(log, "unit calibration", bytes, product++);
    ASSERT_TRUE(r.error.empty() && r.accepted) << "unit calibration: " << r.error << " " << hex(bytes);
    ASSERT_EQ(r.dump.reports.size(), 1u);
    ASSERT_EQ(r.dump.reports[0].fields.size(), order.size());
    for (size_t k = 0; k < order.size(); ++k) {
      ASSERT_TRUE(r.dump.reports[0].fields[k].unit) << fmt::format("unit 0x{:X}: the kernel printed none", order[k]);
      names.unit[order[k]] = *r.dump.reports[0].fields[k].unit;
    }
  }
  std::printf("hid oracle: %zu usages and %zu units calibrated\n", names.usage.size(), names.unit.size());

  std::vector<std::string> failures;
  std::map<ByDesign, int> by_design_total;
  size_t verdicts_agreeing = 0, accepted_both = 0, agreeing_field_by_field = 0, fields = 0, fields_agreeing = 0;
  for (size_t i = 0; i < corpus.size(); ++i) {
    const Descriptor& c = corpus[i];
    const auto& d = ours[i];
    KernelResult k = ask_kernel(log, c.name, c.bytes, static_cast<uint16_t>(kFirstProduct + i));
    std::string kernel_said;
    for (const auto& m : k.messages)
      if (m.find("probe of") == std::string::npos) kernel_said += (kernel_said.empty() ? "" : " | ") + m;
    if (!k.error.empty()) {
      failures.push_back(fmt::format("{}: no kernel verdict: {}", c.name, k.error));
      std::printf("hid oracle: %-48s ?\n", c.name.c_str());
      continue;
    }
    std::string line = fmt::format("{:<48} kernel {:<6} ours {:<6}", c.name, k.accepted ? "accept" : "refuse",
                                   d ? "accept" : "refuse");
    if (c.kernel_accepts && *c.kernel_accepts != k.accepted)
      failures.push_back(fmt::format("{}: the file says the kernel {}s it, the kernel {}s it ({}): fix the file's '# kernel:'",
                                     c.name, *c.kernel_accepts ? "accept" : "refuse", k.accepted ? "accept" : "refuse",
                                     kernel_said));
    if (k.dump.bytes != c.bytes)
      failures.push_back(fmt::format("{}: the kernel's rdesc shows other bytes: {}", c.name, hex(k.dump.bytes)));
    if (k.accepted != d.has_value()) {
      failures.push_back(d ? fmt::format("{}: the kernel refuses it ({}), we accept it", c.name, kernel_said)
                           : fmt::format("{}: the kernel accepts it, we refuse it: {}", c.name, d.error().what()));
      std::printf("hid oracle: %s  DISAGREE\n", line.c_str());
      continue;
    }
    ++verdicts_agreeing;
    if (!k.accepted) {
      if (!k.dump.reports.empty())
        failures.push_back(fmt::format("{}: refused, yet its rdesc lists {} reports", c.name, k.dump.reports.size()));
      std::printf("hid oracle: %s  (kernel: %s; ours: %s)\n", line.c_str(), kernel_said.c_str(), d.error().what().c_str());
      continue;
    }
    ++accepted_both;
    Comparison cmp = compare(*d, k.dump, names);
    fields += cmp.fields_compared;
    fields_agreeing += cmp.fields_agreeing;
    std::string exceptions;
    for (const auto& [e, n] : cmp.by_design) {
      by_design_total[e] += n;
      exceptions += fmt::format(", {} x{}", by_design_name(e), n);
    }
    if (cmp.disagreements.empty()) ++agreeing_field_by_field;
    for (const auto& s : cmp.disagreements) failures.push_back(c.name + ": " + s);
    std::printf("hid oracle: %s  %zu/%zu fields agree%s%s\n", line.c_str(), cmp.fields_agreeing, cmp.fields_compared,
                exceptions.c_str(), cmp.disagreements.empty() ? "" : "  DISAGREE");
  }
  std::string exceptions;
  for (const auto& [e, n] : by_design_total) exceptions += fmt::format("; by design: {} x{}", by_design_name(e), n);
  std::printf("hid oracle: %zu descriptors, %zu verdicts agree, %zu accepted by both, %zu of them agree field by field "
              "(%zu of %zu fields)%s\n",
              corpus.size(), verdicts_agreeing, accepted_both, agreeing_field_by_field, fields_agreeing, fields,
              exceptions.c_str());
  std::string all;
  for (const auto& f : failures) all += "\n  " + f;
  EXPECT_TRUE(failures.empty()) << failures.size() << " disagreements with the kernel:" << all;
}

}  // namespace
}  // namespace pd
