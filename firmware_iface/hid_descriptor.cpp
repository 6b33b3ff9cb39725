#include "firmware_iface/hid_descriptor.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include <fmt/format.h>

namespace pd::fw::hid {
namespace {

// Limits as the Linux HID core applies them (HID_MAX_USAGES, HID_MAX_BUFFER_SIZE, report size).
constexpr uint32_t kMaxReportSizeBits = 256;
constexpr uint32_t kMaxReportCount = 12288;
constexpr uint32_t kMaxReportBytes = 16384;
constexpr size_t kMaxPushDepth = 16;
constexpr size_t kMaxCollectionDepth = 64;

namespace main_tag {
constexpr uint8_t kInput = 0x8, kOutput = 0x9, kCollection = 0xA, kFeature = 0xB, kEndCollection = 0xC;
}
namespace global_tag {
constexpr uint8_t kUsagePage = 0x0, kLogicalMin = 0x1, kLogicalMax = 0x2, kPhysicalMin = 0x3, kPhysicalMax = 0x4,
                  kUnitExponent = 0x5, kUnit = 0x6, kReportSize = 0x7, kReportId = 0x8, kReportCount = 0x9,
                  kPush = 0xA, kPop = 0xB;
}
namespace local_tag {
constexpr uint8_t kUsage = 0x0, kUsageMin = 0x1, kUsageMax = 0x2, kDesignatorIndex = 0x3, kDesignatorMin = 0x4,
                  kDesignatorMax = 0x5, kStringIndex = 0x7, kStringMin = 0x8, kStringMax = 0x9, kDelimiter = 0xA;
}

struct Globals {
  uint16_t usage_page = 0;
  uint32_t logical_min_raw = 0, logical_max_raw = 0, physical_min_raw = 0, physical_max_raw = 0;
  uint8_t logical_min_size = 0, logical_max_size = 0, physical_min_size = 0, physical_max_size = 0;
  int8_t unit_exponent = 0;
  uint32_t unit = 0;
  uint32_t report_size = 0;
  uint32_t report_count = 0;
  uint8_t report_id = 0;
};

struct Locals {
  std::vector<UsageRange> usages;
  std::vector<bool> short_usage;   // declared in 1-2 bytes: its page is the usage page's
  std::optional<Usage> usage_min;
  size_t usage_min_offset = 0;
  bool usage_min_short = false;
  int delimiter_depth = 0;
  bool delimited_taken = false;   // inside a delimiter set only the first usage counts
};

int32_t sign_extend(uint32_t raw, uint8_t size) {
  switch (size) {
    case 1: return static_cast<int8_t>(raw);
    case 2: return static_cast<int16_t>(raw);
    case 4: return static_cast<int32_t>(raw);
    default: return 0;
  }
}

// The spec makes logical and physical extents signed; descriptors commonly write an unsigned
// maximum in a short item (0..255 as 15 00 25 FF). As Linux does: a minimum that is not
// negative makes the maximum unsigned.
std::pair<int64_t, int64_t> extent(uint32_t min_raw, uint8_t min_size, uint32_t max_raw, uint8_t max_size) {
  const int64_t lo = sign_extend(min_raw, min_size);
  int64_t hi = sign_extend(max_raw, max_size);
  if (lo >= 0 && hi < 0) hi = max_raw;
  return {lo, hi};
}

Usage local_usage(uint32_t data, uint8_t size, uint16_t page) {
  return size == 4 ? data : usage(page, static_cast<uint16_t>(data));
}

}  // namespace

const char* kind_name(ReportKind k) {
  switch (k) {
    case ReportKind::input: return "input";
    case ReportKind::output: return "output";
    case ReportKind::feature: return "feature";
  }
  return "?";
}

Usage Field::usage_of_element(uint32_t index) const {
  uint64_t n = 0;
  for (const UsageRange& r : usages) {
    const uint64_t span = uint64_t{r.max} - r.min + 1;
    if (index < n + span) return r.min + static_cast<uint32_t>(index - n);
    n += span;
  }
  return usages.empty() ? 0 : usages.back().max;   // the last usage repeats
}

Usage Field::usage_of_array_value(int64_t value) const {
  if (value < logical_min || value > logical_max) return 0;
  uint64_t index = static_cast<uint64_t>(value - logical_min);
  for (const UsageRange& r : usages) {
    const uint64_t span = uint64_t{r.max} - r.min + 1;
    if (index < span) return r.min + static_cast<uint32_t>(index);
    index -= span;
  }
  return 0;
}

std::string ParseError::what() const { return fmt::format("byte {}: {}", offset, message); }

std::string item_name(const Item& item) {
  if (item.long_item) return "Long Item";
  static constexpr std::array<const char*, 16> kMain = {"?", "?", "?", "?", "?", "?", "?", "?",
                                                        "Input", "Output", "Collection", "Feature",
                                                        "End Collection", "?", "?", "?"};
  static constexpr std::array<const char*, 16> kGlobal = {
      "Usage Page", "Logical Minimum", "Logical Maximum", "Physical Minimum", "Physical Maximum",
      "Unit Exponent", "Unit", "Report Size", "Report ID", "Report Count", "Push", "Pop", "?", "?", "?", "?"};
  static constexpr std::array<const char*, 16> kLocal = {
      "Usage", "Usage Minimum", "Usage Maximum", "Designator Index", "Designator Minimum", "Designator Maximum",
      "?", "String Index", "String Minimum", "String Maximum", "Delimiter", "?", "?", "?", "?", "?"};
  switch (item.type) {
    case ItemType::main: return kMain[item.tag & 0xF];
    case ItemType::global: return kGlobal[item.tag & 0xF];
    case ItemType::local: return kLocal[item.tag & 0xF];
    case ItemType::reserved: break;
  }
  return "Reserved";
}

std::vector<uint8_t> ReportDescriptor::report_ids(ReportKind kind) const {
  std::vector<uint8_t> ids;
  for (const Field& f : fields)
    if (f.kind == kind && std::find(ids.begin(), ids.end(), f.report_id) == ids.end()) ids.push_back(f.report_id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

size_t ReportDescriptor::report_size(ReportKind kind, uint8_t report_id) const {
  uint64_t bits = 0;
  bool any = false;
  for (const Field& f : fields)
    if (f.kind == kind && f.report_id == report_id) {
      any = true;
      bits = std::max<uint64_t>(bits, uint64_t{f.bit_offset} + uint64_t{f.bit_size} * f.count);
    }
  if (!any) return 0;
  return static_cast<size_t>((bits + 7) / 8) + (uses_report_ids ? 1 : 0);
}

std::expected<ReportDescriptor, ParseError> parse_descriptor(std::span<const uint8_t> bytes) {
  auto fail = [](size_t at, std::string m) { return std::unexpected(ParseError{at, std::move(m)}); };
  ReportDescriptor d;
  Globals g;
  std::vector<Globals> stack;
  Locals l;
  std::vector<int> open;   // collection indices, innermost last
  std::map<std::pair<ReportKind, uint8_t>, uint64_t> bits_so_far;
  size_t first_report_id_offset = 0;

  size_t i = 0;
  while (i < bytes.size()) {
    const size_t at = i;
    const uint8_t prefix = bytes[i];
    Item item;
    item.offset = at;
    item.depth = static_cast<int>(open.size());
    if (prefix == 0xFE) {   // long item: size byte, tag byte, data
      if (i + 3 > bytes.size()) return fail(at, "long item truncated: its size and tag bytes are missing");
      const size_t n = bytes[i + 1];
      if (i + 3 + n > bytes.size())
        return fail(at, fmt::format("long item truncated: declares {} data bytes, {} remain", n, bytes.size() - i - 3));
      item.long_item = true;
      item.tag = bytes[i + 2];
      item.size = static_cast<uint8_t>(n);
      d.items.push_back(item);
      i += 3 + n;
      continue;   // no long item tags are defined: skipped, as the spec allows
    }
    static constexpr std::array<uint8_t, 4> kSizes = {0, 1, 2, 4};
    const uint8_t size = kSizes[prefix & 0x3];
    item.type = static_cast<ItemType>((prefix >> 2) & 0x3);
    item.tag = prefix >> 4;
    item.size = size;
    if (i + 1 + size > bytes.size())
      return fail(at, fmt::format("{} item truncated: declares {} data bytes, {} remain", item_name(item), size,
                                  bytes.size() - i - 1));
    uint32_t data = 0;
    for (int b = 0; b < size; ++b) data |= uint32_t{bytes[i + 1 + b]} << (8 * b);
    item.data = data;
    i += 1 + size;

    switch (item.type) {
      case ItemType::main: {
        // A Usage Page declared after short usages applies to them (HID 1.11 6.2.2.8; Linux's
        // hid_concatenate_last_usage_page): re-page the trailing ones back to the first that
        // already has the current page.
        for (size_t k = l.usages.size(); k-- > 0;) {
          if (!l.short_usage[k]) continue;
          if (usage_page_of(l.usages[k].min) == g.usage_page) break;
          l.usages[k] = {usage(g.usage_page, usage_id_of(l.usages[k].min)), usage(g.usage_page, usage_id_of(l.usages[k].max))};
        }
        switch (item.tag) {
          case main_tag::kInput:
          case main_tag::kOutput:
          case main_tag::kFeature: {
            const ReportKind kind = item.tag == main_tag::kInput    ? ReportKind::input
                                    : item.tag == main_tag::kOutput ? ReportKind::output
                                                                    : ReportKind::feature;
            if (g.report_size > kMaxReportSizeBits)
              return fail(at, fmt::format("{}: Report Size {} bits exceeds {}", item_name(item), g.report_size,
                                          kMaxReportSizeBits));
            if (g.report_count > kMaxReportCount)
              return fail(at, fmt::format("{}: Report Count {} exceeds {}", item_name(item), g.report_count,
                                          kMaxReportCount));
            if (l.usage_min) return fail(l.usage_min_offset, "Usage Minimum without a Usage Maximum");
            if (l.delimiter_depth != 0) return fail(at, fmt::format("{} inside an open Delimiter set", item_name(item)));
            Field f;
            f.kind = kind;
            f.report_id = g.report_id;
            f.bit_size = g.report_size;
            f.count = g.report_count;
            f.flags = data;
            const auto [lmin, lmax] = extent(g.logical_min_raw, g.logical_min_size, g.logical_max_raw, g.logical_max_size);
            const auto [pmin, pmax] =
                extent(g.physical_min_raw, g.physical_min_size, g.physical_max_raw, g.physical_max_size);
            if (!f.constant() && lmin > lmax)
              return fail(at, fmt::format("{}: Logical Minimum {} above Logical Maximum {}", item_name(item), lmin, lmax));
            // Extents beyond int32 only arise from unsigned 32-bit maxima; saturate them.
            f.logical_min = static_cast<int32_t>(std::clamp<int64_t>(lmin, INT32_MIN, INT32_MAX));
            f.logical_max = static_cast<int32_t>(std::clamp<int64_t>(lmax, INT32_MIN, INT32_MAX));
            f.physical_min = static_cast<int32_t>(std::clamp<int64_t>(pmin, INT32_MIN, INT32_MAX));
            f.physical_max = static_cast<int32_t>(std::clamp<int64_t>(pmax, INT32_MIN, INT32_MAX));
            f.unit = g.unit;
            f.unit_exponent = g.unit_exponent;
            f.usages = std::move(l.usages);
            f.collection = open.empty() ? -1 : open.back();
            f.descriptor_offset = at;
            uint64_t& pos = bits_so_far[{kind, g.report_id}];
            f.bit_offset = static_cast<uint32_t>(pos);
            pos += uint64_t{f.bit_size} * f.count;
            if ((pos + 7) / 8 + 1 > kMaxReportBytes)
              return fail(at, fmt::format("{} report {} grows past {} bytes", kind_name(kind), g.report_id,
                                          kMaxReportBytes));
            if (f.count > 0 && f.bit_size > 0) d.fields.push_back(std::move(f));
            break;
          }
          case main_tag::kCollection: {
            if (data > 0xFF) return fail(at, fmt::format("Collection type 0x{:X} does not fit one byte", data));
            if (data > 0x06 && data < 0x80)
              d.warnings.push_back(fmt::format("byte {}: Collection type 0x{:02X} is reserved", at, data));
            if (open.size() >= kMaxCollectionDepth)
              return fail(at, fmt::format("collections nested deeper than {}", kMaxCollectionDepth));
            Collection c;
            c.type = static_cast<CollectionType>(data);
            c.usage = l.usages.empty() ? 0 : l.usages.front().min;
            c.parent = open.empty() ? -1 : open.back();
            c.descriptor_offset = at;
            open.push_back(static_cast<int>(d.collections.size()));
            d.collections.push_back(c);
            break;
          }
          case main_tag::kEndCollection:
            if (open.empty()) return fail(at, "End Collection without an open Collection");
            open.pop_back();
            item.depth = static_cast<int>(open.size());
            break;
          default:   // Linux warns and goes on; so do we, so that what works there works here
            d.warnings.push_back(fmt::format("byte {}: main item tag 0x{:X} is reserved; ignored", at, item.tag));
            break;
        }
        l = Locals{};   // local items apply to one main item
        break;
      }
      case ItemType::global: {
        switch (item.tag) {
          case global_tag::kUsagePage:
            if (data > 0xFFFF) return fail(at, fmt::format("Usage Page 0x{:X} does not fit 16 bits", data));
            g.usage_page = static_cast<uint16_t>(data);
            break;
          case global_tag::kLogicalMin: g.logical_min_raw = data, g.logical_min_size = size; break;
          case global_tag::kLogicalMax: g.logical_max_raw = data, g.logical_max_size = size; break;
          case global_tag::kPhysicalMin: g.physical_min_raw = data, g.physical_min_size = size; break;
          case global_tag::kPhysicalMax: g.physical_max_raw = data, g.physical_max_size = size; break;
          case global_tag::kUnitExponent:
            // Spec: a 4-bit signed nibble; some descriptors write a whole signed byte.
            g.unit_exponent = (data & ~0xFu) == 0 ? static_cast<int8_t>(data >= 8 ? int(data) - 16 : int(data))
                                                  : static_cast<int8_t>(sign_extend(data, size));
            break;
          case global_tag::kUnit: g.unit = data; break;
          case global_tag::kReportSize: g.report_size = data; break;
          case global_tag::kReportCount: g.report_count = data; break;
          case global_tag::kReportId:
            if (data == 0) return fail(at, "Report ID 0 is reserved");
            if (data > 0xFF) return fail(at, fmt::format("Report ID {} does not fit one byte", data));
            g.report_id = static_cast<uint8_t>(data);
            if (!d.uses_report_ids) first_report_id_offset = at;
            d.uses_report_ids = true;
            break;
          case global_tag::kPush:
            if (stack.size() >= kMaxPushDepth) return fail(at, fmt::format("Push nested deeper than {}", kMaxPushDepth));
            stack.push_back(g);
            break;
          case global_tag::kPop:
            if (stack.empty()) return fail(at, "Pop without a Push (global stack underflow)");
            g = stack.back();
            stack.pop_back();
            break;
          default: return fail(at, fmt::format("global item tag 0x{:X} is reserved", item.tag));
        }
        break;
      }
      case ItemType::local: {
        switch (item.tag) {
          case local_tag::kUsage: {
            const Usage u = local_usage(data, size, g.usage_page);
            if (l.delimiter_depth > 0) {
              if (l.delimited_taken) break;
              l.delimited_taken = true;
            }
            l.usages.push_back({u, u});
            l.short_usage.push_back(size <= 2);
            break;
          }
          case local_tag::kUsageMin:
            l.usage_min = local_usage(data, size, g.usage_page);
            l.usage_min_offset = at;
            l.usage_min_short = size <= 2;
            break;
          case local_tag::kUsageMax: {
            if (!l.usage_min) return fail(at, "Usage Maximum without a Usage Minimum");
            const Usage hi = local_usage(data, size, g.usage_page);
            if (usage_page_of(hi) != usage_page_of(*l.usage_min))
              return fail(at, "Usage Minimum and Maximum on different usage pages");
            if (hi < *l.usage_min)
              return fail(at, fmt::format("Usage Maximum 0x{:X} below Usage Minimum 0x{:X}", usage_id_of(hi),
                                          usage_id_of(*l.usage_min)));
            l.usages.push_back({*l.usage_min, hi});
            l.short_usage.push_back(size <= 2 && l.usage_min_short);
            l.usage_min.reset();
            break;
          }
          case local_tag::kDesignatorIndex:
          case local_tag::kDesignatorMin:
          case local_tag::kDesignatorMax:
          case local_tag::kStringIndex:
          case local_tag::kStringMin:
          case local_tag::kStringMax: break;   // physical descriptors and strings: not used here
          case local_tag::kDelimiter:
            if (data == 1) {
              if (l.delimiter_depth > 0) return fail(at, "nested Delimiter sets");
              l.delimiter_depth = 1;
              l.delimited_taken = false;
            } else if (data == 0) {
              if (l.delimiter_depth == 0) return fail(at, "Delimiter close without an open set");
              l.delimiter_depth = 0;
            } else {
              return fail(at, fmt::format("Delimiter value {} (0 closes, 1 opens)", data));
            }
            break;
          default:
            d.warnings.push_back(fmt::format("byte {}: local item tag 0x{:X} is reserved; ignored", at, item.tag));
            break;
        }
        break;
      }
      case ItemType::reserved:
        d.warnings.push_back(fmt::format("byte {}: item type 3 (reserved) in prefix 0x{:02X}; ignored", at, prefix));
        break;
    }
    d.items.push_back(item);
  }
  if (!open.empty()) {
    const Collection& c = d.collections[static_cast<size_t>(open.back())];
    return fail(c.descriptor_offset, fmt::format("Collection never closed ({} open at the end)", open.size()));
  }
  if (d.uses_report_ids)
    for (const Field& f : d.fields)
      if (f.report_id == 0)
        return fail(f.descriptor_offset,
                    fmt::format("{} item before the first Report ID (byte {}) in a descriptor that uses report ids",
                                kind_name(f.kind), first_report_id_offset));
  if (d.fields.empty() && d.items.empty()) return fail(0, "empty descriptor");
  return d;
}

std::optional<FieldRef> find_usage(const ReportDescriptor& d, ReportKind kind, Usage u,
                                   std::optional<uint8_t> report_id) {
  for (const Field& f : d.fields) {
    if (f.kind != kind || f.constant() || !f.variable()) continue;
    if (report_id && f.report_id != *report_id) continue;
    for (uint32_t k = 0; k < f.count; ++k)
      if (f.usage_of_element(k) == u) return FieldRef{&f, k};
  }
  return std::nullopt;
}

std::expected<uint8_t, std::string> report_id_of(const ReportDescriptor& d, std::span<const uint8_t> report) {
  if (!d.uses_report_ids) return uint8_t{0};
  if (report.empty()) return std::unexpected(std::string("empty report (no report id byte)"));
  return report[0];
}

namespace {

std::expected<uint64_t, std::string> element_position(const Field& f, uint32_t index, size_t report_bytes,
                                                      uint8_t first_byte, bool uses_report_ids) {
  if (index >= f.count)
    return std::unexpected(fmt::format("element {} of a field of {}", index, f.count));
  if (f.bit_size > 32) return std::unexpected(fmt::format("field of {} bits: wider than 32", f.bit_size));
  if (uses_report_ids) {
    if (report_bytes == 0) return std::unexpected(std::string("empty report"));
    if (first_byte != f.report_id)
      return std::unexpected(fmt::format("byte 0: report id {}, the field is in report {}", first_byte, f.report_id));
  }
  const uint64_t pos = (uses_report_ids ? 8u : 0u) + uint64_t{f.bit_offset} + uint64_t{index} * f.bit_size;
  const uint64_t need = (pos + f.bit_size + 7) / 8;
  if (report_bytes < need)
    return std::unexpected(fmt::format("report of {} bytes: the field needs {}", report_bytes, need));
  return pos;
}

}  // namespace

std::expected<int32_t, std::string> read_element(const Field& f, uint32_t index, std::span<const uint8_t> report,
                                                 bool uses_report_ids) {
  auto pos = element_position(f, index, report.size(), report.empty() ? 0 : report[0], uses_report_ids);
  if (!pos) return std::unexpected(pos.error());
  uint64_t v = 0;
  for (uint32_t b = 0; b < f.bit_size; ++b) {
    const uint64_t p = *pos + b;
    if (report[p / 8] & (1u << (p % 8))) v |= uint64_t{1} << b;
  }
  if (f.is_signed() && f.bit_size > 0 && f.bit_size < 64 && (v >> (f.bit_size - 1)) & 1)
    v |= ~uint64_t{0} << f.bit_size;
  return static_cast<int32_t>(static_cast<uint32_t>(v));
}

std::expected<void, std::string> write_element(const Field& f, uint32_t index, int64_t value,
                                               std::span<uint8_t> report, bool uses_report_ids) {
  if (uses_report_ids && !report.empty()) report[0] = f.report_id;
  auto pos = element_position(f, index, report.size(), report.empty() ? 0 : report[0], uses_report_ids);
  if (!pos) return std::unexpected(pos.error());
  const auto v = static_cast<uint64_t>(value);
  for (uint32_t b = 0; b < f.bit_size; ++b) {
    const uint64_t p = *pos + b;
    const uint8_t mask = static_cast<uint8_t>(1u << (p % 8));
    if ((v >> b) & 1) report[p / 8] |= mask;
    else report[p / 8] &= static_cast<uint8_t>(~mask);
  }
  return {};
}

double to_physical(const Field& f, int32_t logical) {
  if ((f.physical_min == 0 && f.physical_max == 0) || f.logical_max == f.logical_min) return logical;
  return f.physical_min + (double(logical) - f.logical_min) * (double(f.physical_max) - f.physical_min) /
                              (double(f.logical_max) - f.logical_min);
}

double normalized(const Field& f, int32_t logical) {
  if (f.logical_min < 0) {
    const double full = std::max(-double(f.logical_min), double(f.logical_max));
    return full > 0 ? std::clamp(logical / full, -1.0, 1.0) : 0.0;
  }
  const double span = double(f.logical_max) - f.logical_min;
  return span > 0 ? std::clamp((logical - double(f.logical_min)) / span, 0.0, 1.0) : 0.0;
}

double centered(const Field& f, int32_t logical) {
  if (f.logical_min < 0) return normalized(f, logical);
  const double span = double(f.logical_max) - f.logical_min;
  return span > 0 ? std::clamp(2.0 * (logical - double(f.logical_min)) / span - 1.0, -1.0, 1.0) : 0.0;
}

std::string unit_name(uint32_t unit) {
  if (unit == 0) return "none";
  const uint32_t system = unit & 0xF;
  static constexpr std::array<std::array<const char*, 5>, 7> kNames = {{
      {"?", "cm", "rad", "in", "deg"},   // length
      {"?", "g", "g", "slug", "slug"},   // mass
      {"s", "s", "s", "s", "s"},         // time
      {"?", "K", "K", "F", "F"},         // temperature
      {"A", "A", "A", "A", "A"},         // current
      {"cd", "cd", "cd", "cd", "cd"},    // luminous intensity
      {"?", "?", "?", "?", "?"},
  }};
  if (system == 0 || system > 4) return fmt::format("0x{:X} (vendor or reserved system)", unit);
  std::string out;
  for (int n = 0; n < 6; ++n) {
    const int e4 = static_cast<int>((unit >> (4 * (n + 1))) & 0xF);
    if (e4 == 0) continue;
    const int e = e4 >= 8 ? e4 - 16 : e4;
    if (!out.empty()) out += ' ';
    out += kNames[static_cast<size_t>(n)][system];
    if (e != 1) out += fmt::format("^{}", e);
  }
  return out.empty() ? "none" : out;
}

std::string usage_name(Usage u) {
  const uint16_t p = usage_page_of(u), id = usage_id_of(u);
  switch (p) {
    case page::kGenericDesktop: {
      static constexpr std::array<std::pair<uint16_t, const char*>, 18> kNames = {{
          {gd::kPointer, "Pointer"}, {gd::kMouse, "Mouse"}, {gd::kJoystick, "Joystick"}, {gd::kGamepad, "Gamepad"},
          {gd::kKeyboard, "Keyboard"}, {0x07, "Keypad"}, {gd::kMultiAxisController, "Multi-axis Controller"},
          {gd::kX, "X"}, {gd::kY, "Y"}, {gd::kZ, "Z"}, {gd::kRx, "Rx"}, {gd::kRy, "Ry"}, {gd::kRz, "Rz"},
          {gd::kSlider, "Slider"}, {gd::kDial, "Dial"}, {gd::kWheel, "Wheel"}, {gd::kHatSwitch, "Hat switch"},
          {0x3A, "Counted Buffer"}}};
      for (const auto& [k, n] : kNames)
        if (k == id) return n;
      return fmt::format("GD:0x{:02X}", id);
    }
    case page::kButton: return fmt::format("Button {}", id);
    case page::kLed: return fmt::format("LED:0x{:02X}", id);
    case page::kKeyboard: return fmt::format("Key:0x{:02X}", id);
    case page::kConsumer: return fmt::format("Consumer:0x{:03X}", id);
    default: return fmt::format("0x{:04X}:0x{:04X}", p, id);
  }
}

// ---- writer ----

void DescriptorWriter::emit(ItemType type, uint8_t tag, uint32_t v, int size) {
  const uint8_t size_code = size == 4 ? 3 : static_cast<uint8_t>(size);
  bytes_.push_back(static_cast<uint8_t>((tag << 4) | (static_cast<uint8_t>(type) << 2) | size_code));
  for (int b = 0; b < size; ++b) bytes_.push_back(static_cast<uint8_t>(v >> (8 * b)));
}

DescriptorWriter& DescriptorWriter::item_unsigned(ItemType type, uint8_t tag, uint32_t v) {
  emit(type, tag, v, v <= 0xFF ? 1 : v <= 0xFFFF ? 2 : 4);
  return *this;
}

DescriptorWriter& DescriptorWriter::item_signed(ItemType type, uint8_t tag, int32_t v) {
  const int size = (v >= INT8_MIN && v <= INT8_MAX) ? 1 : (v >= INT16_MIN && v <= INT16_MAX) ? 2 : 4;
  emit(type, tag, static_cast<uint32_t>(v), size);
  return *this;
}

DescriptorWriter& DescriptorWriter::usage_page(uint16_t p) { return item_unsigned(ItemType::global, global_tag::kUsagePage, p); }
DescriptorWriter& DescriptorWriter::usage(uint16_t id) { return item_unsigned(ItemType::local, local_tag::kUsage, id); }
DescriptorWriter& DescriptorWriter::usage_extended(Usage u) {
  emit(ItemType::local, local_tag::kUsage, u, 4);
  return *this;
}
DescriptorWriter& DescriptorWriter::usage_min(uint16_t id) { return item_unsigned(ItemType::local, local_tag::kUsageMin, id); }
DescriptorWriter& DescriptorWriter::usage_max(uint16_t id) { return item_unsigned(ItemType::local, local_tag::kUsageMax, id); }
DescriptorWriter& DescriptorWriter::collection(CollectionType t) {
  return item_unsigned(ItemType::main, main_tag::kCollection, static_cast<uint8_t>(t));
}
DescriptorWriter& DescriptorWriter::end_collection() {
  emit(ItemType::main, main_tag::kEndCollection, 0, 0);
  return *this;
}
DescriptorWriter& DescriptorWriter::logical_min(int32_t v) { return item_signed(ItemType::global, global_tag::kLogicalMin, v); }
DescriptorWriter& DescriptorWriter::logical_max(int32_t v) { return item_signed(ItemType::global, global_tag::kLogicalMax, v); }
DescriptorWriter& DescriptorWriter::physical_min(int32_t v) { return item_signed(ItemType::global, global_tag::kPhysicalMin, v); }
DescriptorWriter& DescriptorWriter::physical_max(int32_t v) { return item_signed(ItemType::global, global_tag::kPhysicalMax, v); }
DescriptorWriter& DescriptorWriter::unit(uint32_t u) { return item_unsigned(ItemType::global, global_tag::kUnit, u); }
DescriptorWriter& DescriptorWriter::unit_exponent(int8_t e) {
  // The spec's nibble holds -8..7; beyond that, a whole signed byte (which parsers also read).
  if (e >= -8 && e <= 7) return item_unsigned(ItemType::global, global_tag::kUnitExponent, static_cast<uint32_t>(e) & 0xF);
  emit(ItemType::global, global_tag::kUnitExponent, static_cast<uint8_t>(e), 1);
  return *this;
}
DescriptorWriter& DescriptorWriter::report_size(uint32_t bits) { return item_unsigned(ItemType::global, global_tag::kReportSize, bits); }
DescriptorWriter& DescriptorWriter::report_count(uint32_t n) { return item_unsigned(ItemType::global, global_tag::kReportCount, n); }
DescriptorWriter& DescriptorWriter::report_id(uint8_t id) { return item_unsigned(ItemType::global, global_tag::kReportId, id); }
DescriptorWriter& DescriptorWriter::push() {
  emit(ItemType::global, global_tag::kPush, 0, 0);
  return *this;
}
DescriptorWriter& DescriptorWriter::pop() {
  emit(ItemType::global, global_tag::kPop, 0, 0);
  return *this;
}
DescriptorWriter& DescriptorWriter::input(uint32_t f) { return item_unsigned(ItemType::main, main_tag::kInput, f); }
DescriptorWriter& DescriptorWriter::output(uint32_t f) { return item_unsigned(ItemType::main, main_tag::kOutput, f); }
DescriptorWriter& DescriptorWriter::feature(uint32_t f) { return item_unsigned(ItemType::main, main_tag::kFeature, f); }

}  // namespace pd::fw::hid
