#include "firmware_iface/hid_descriptor.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include <fmt/format.h>

namespace pd::fw::hid {
namespace {

// Linux 6.1's limits (include/linux/hid.h), which decide what it accepts.
constexpr uint32_t kMaxReportSizeBits = 256;
constexpr uint32_t kMaxUsages = 12288;          // HID_MAX_USAGES: per main item, and Report Count
constexpr size_t kMaxPushDepth = 4;             // HID_GLOBAL_STACK_SIZE
constexpr size_t kMaxFieldsPerReport = 256;     // HID_MAX_FIELDS: more with usages are dropped
// Linux nests collections without limit; past this depth no real device goes, so say so.
constexpr size_t kDeepCollections = 64;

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
constexpr uint8_t kLongItemTag = 0xF;   // any prefix 0xF0-0xFF, whatever its type and size bits

// The global state as Linux keeps it: values already read as they will be used (a maximum's
// sign decided by the minimum in force when it is read), so that later items and Push/Pop
// give the same numbers they give there.
struct Globals {
  uint32_t usage_page = 0;       // as written; usages take its low 16 bits
  int32_t logical_min = 0, logical_max = 0, physical_min = 0, physical_max = 0;
  int32_t unit_exponent = 0;
  uint32_t unit = 0;
  uint32_t report_size = 0;
  uint32_t report_count = 0;
  uint8_t report_id = 0;
};

struct LocalUsage {
  Usage usage;
  bool extended;   // 4-byte item: carries its own page, the usage page does not apply
};

struct Locals {
  std::vector<LocalUsage> usages;
  uint32_t usage_min = 0;          // as written: the page is applied per usage of the range
  bool usage_min_seen = false;
  bool usage_min_pending = false;  // a Usage Minimum no Usage Maximum has used yet
  size_t usage_min_offset = 0;
  int delimiter_depth = 0;
  int delimiter_sets = 0;          // sets opened so far; usages in the second and later are dropped
  size_t delimiter_offset = 0;
};

int32_t sign_extend(uint32_t raw, uint8_t size) {
  switch (size) {
    case 1: return static_cast<int8_t>(raw);
    case 2: return static_cast<int16_t>(raw);
    case 4: return static_cast<int32_t>(raw);
    default: return 0;
  }
}

// A maximum as the field gives it: read unsigned (the minimum is not negative) it may pass
// INT32_MAX, which saturates rather than turning negative as Linux's s32 does.
int32_t field_maximum(int32_t min, int32_t max) {
  if (min >= 0 && static_cast<uint32_t>(max) > static_cast<uint32_t>(INT32_MAX)) return INT32_MAX;
  return max;
}

std::vector<UsageRange> as_ranges(const std::vector<LocalUsage>& usages) {
  std::vector<UsageRange> out;
  for (const LocalUsage& u : usages) {
    if (!out.empty() && out.back().max != UINT32_MAX && u.usage == out.back().max + 1) out.back().max = u.usage;
    else out.push_back({u.usage, u.usage});
  }
  return out;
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

bool ReportDescriptor::numbered(ReportKind kind) const {
  return std::any_of(reports.begin(), reports.end(), [&](const Report& r) { return r.kind == kind && r.id != 0; });
}

std::vector<uint8_t> ReportDescriptor::report_ids(ReportKind kind) const {
  std::vector<uint8_t> ids;
  for (const Field& f : fields)
    if (f.kind == kind && std::find(ids.begin(), ids.end(), f.report_id) == ids.end()) ids.push_back(f.report_id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

size_t ReportDescriptor::report_size(ReportKind kind, uint8_t report_id) const {
  for (const Report& r : reports)
    if (r.kind == kind && r.id == report_id)
      return r.bits == 0 ? 0 : static_cast<size_t>((r.bits + 7) / 8) + (numbered(kind) ? 1 : 0);
  return 0;
}

namespace {

// One pass over the items, deciding as Linux 6.1's hid_open_report decides (see the header).
class Parser {
 public:
  Parser(std::span<const uint8_t> bytes, const ParseOptions& options) : bytes_(bytes), options_(options) {}

  std::expected<ReportDescriptor, ParseError> run() {
    if (bytes_.empty()) return fail(0, "empty descriptor");
    size_t i = 0;
    while (i < bytes_.size()) {
      const size_t at = i;
      const uint8_t prefix = bytes_[i];
      if ((prefix >> 4) == kLongItemTag) {
        // Linux reads a long item's size and tag bytes and its data, then refuses it: no
        // long item tags are defined, and hid_open_report takes short items only.
        if (bytes_.size() - i < 3) return fail(at, "long item truncated: its size and tag bytes are missing");
        const size_t n = bytes_[i + 1];
        if (bytes_.size() - i - 3 < n)
          return fail(at, fmt::format("long item truncated: declares {} data bytes, {} remain", n,
                                      bytes_.size() - i - 3));
        return fail(at, fmt::format("long item (prefix 0x{:02X}, tag 0x{:02X}, {} data bytes): Linux refuses "
                                    "descriptors with long items",
                                    prefix, bytes_[i + 2], n));
      }
      static constexpr std::array<uint8_t, 4> kSizes = {0, 1, 2, 4};
      Item item;
      item.offset = at;
      item.depth = static_cast<int>(open_.size());
      item.type = static_cast<ItemType>((prefix >> 2) & 0x3);
      item.tag = prefix >> 4;
      item.size = kSizes[prefix & 0x3];
      if (bytes_.size() - i - 1 < item.size)
        return fail(at, fmt::format("{} item truncated: declares {} data bytes, {} remain", item_name(item), item.size,
                                    bytes_.size() - i - 1));
      for (int b = 0; b < item.size; ++b) item.data |= uint32_t{bytes_[i + 1 + b]} << (8 * b);
      i += 1 + item.size;
      std::optional<ParseError> e;
      switch (item.type) {
        case ItemType::main: e = main_item(item); break;
        case ItemType::global: e = global_item(item); break;
        case ItemType::local: e = local_item(item); break;
        case ItemType::reserved:
          warn(at, fmt::format("item type 3 (reserved) in prefix 0x{:02X}; ignored", prefix));
          break;
      }
      if (e) return std::unexpected(*e);
      d_.items.push_back(item);
    }
    if (!open_.empty()) {
      const Collection& c = d_.collections[static_cast<size_t>(open_.back())];
      return fail(c.descriptor_offset, fmt::format("Collection never closed ({} open at the end)", open_.size()));
    }
    if (l_.delimiter_depth != 0)
      return fail(l_.delimiter_offset, "Delimiter set never closed: no main item follows it");
    finish();
    return std::move(d_);
  }

 private:
  static std::unexpected<ParseError> fail(size_t at, std::string m) { return std::unexpected(ParseError{at, std::move(m)}); }
  static ParseError error(size_t at, std::string m) { return ParseError{at, std::move(m)}; }
  void warn(size_t at, const std::string& m) { d_.warnings.push_back(fmt::format("byte {}: {}", at, m)); }

  // A short usage takes the usage page's low 16 bits; a 4-byte one carries its own.
  LocalUsage with_page(uint32_t data, uint8_t size) const {
    if (size > 2) return {data, true};
    return {usage(static_cast<uint16_t>(g_.usage_page), static_cast<uint16_t>(data)), false};
  }

  std::optional<ParseError> add_usage(size_t at, uint32_t data, uint8_t size) {
    if (l_.usages.size() >= kMaxUsages)
      return error(at, fmt::format("more than {} usages before one main item", kMaxUsages));
    l_.usages.push_back(with_page(data, size));
    return std::nullopt;
  }

  std::optional<ParseError> main_item(Item& item) {
    const size_t at = item.offset;
    // A Usage Page declared after short usages applies to them (HID 1.11 6.2.2.8): re-page the
    // trailing ones back to the first that already has the current page, as Linux does
    // (comparing the page as written, all 32 bits of it).
    for (size_t k = l_.usages.size(); k-- > 0;) {
      if (l_.usages[k].extended) continue;
      if (usage_page_of(l_.usages[k].usage) == g_.usage_page) break;
      l_.usages[k].usage = usage(static_cast<uint16_t>(g_.usage_page), usage_id_of(l_.usages[k].usage));
    }
    if (l_.usage_min_pending)
      warn(l_.usage_min_offset,
           fmt::format("Usage Minimum without a Usage Maximum before the {} at byte {}: ignored, as Linux does",
                       item_name(item), at));
    if (l_.delimiter_depth != 0)
      warn(l_.delimiter_offset,
           fmt::format("Delimiter set still open at the {} at byte {}: it closes there, as in Linux", item_name(item), at));
    std::optional<ParseError> e;
    switch (item.tag) {
      case main_tag::kInput: e = data_item(item, ReportKind::input); break;
      case main_tag::kOutput: e = data_item(item, ReportKind::output); break;
      case main_tag::kFeature: e = data_item(item, ReportKind::feature); break;
      case main_tag::kCollection: {
        if (item.data > 0xFF)
          warn(at, fmt::format("Collection data 0x{:X} is wider than a byte: its type is the low byte 0x{:02X}, as in "
                               "Linux",
                               item.data, item.data & 0xFF));
        const uint32_t type = item.data & 0xFF;
        if (type > 0x06 && type < 0x80) warn(at, fmt::format("Collection type 0x{:02X} is reserved", type));
        if (open_.size() == kDeepCollections)
          warn(at, fmt::format("collections nested deeper than {}: accepted (Linux sets no limit)", kDeepCollections));
        Collection c;
        c.type = static_cast<CollectionType>(type);
        c.usage = l_.usages.empty() ? 0 : l_.usages.front().usage;
        c.parent = open_.empty() ? -1 : open_.back();
        c.descriptor_offset = at;
        open_.push_back(static_cast<int>(d_.collections.size()));
        d_.collections.push_back(c);
        break;
      }
      case main_tag::kEndCollection:
        if (open_.empty()) return error(at, "End Collection without an open Collection");
        open_.pop_back();
        item.depth = static_cast<int>(open_.size());
        break;
      default:   // Linux warns and goes on; so do we, so that what works there works here
        warn(at, fmt::format("main item tag 0x{:X} is reserved; ignored", item.tag));
        break;
    }
    l_ = Locals{};   // local items apply to one main item
    return e;
  }

  std::optional<ParseError> data_item(const Item& item, ReportKind kind) {
    const size_t at = item.offset;
    // The report exists from its first main item on, whether that item has data or not.
    Report* report = nullptr;
    for (Report& r : d_.reports)
      if (r.kind == kind && r.id == g_.report_id) report = &r;
    if (!report) {
      d_.reports.push_back(Report{kind, g_.report_id, 0, at});
      report = &d_.reports.back();
    }
    // Linux's check, padding included: unsigned when the minimum is not negative.
    const bool range_ok = g_.logical_min < 0
                              ? g_.logical_max >= g_.logical_min
                              : static_cast<uint32_t>(g_.logical_max) >= static_cast<uint32_t>(g_.logical_min);
    if (!range_ok)
      return error(at, fmt::format("{}: Logical Minimum {} above Logical Maximum {}", item_name(item), g_.logical_min,
                                   field_maximum(g_.logical_min, g_.logical_max)));
    Field f;
    f.kind = kind;
    f.report_id = g_.report_id;
    f.bit_size = g_.report_size;
    f.count = g_.report_count;
    f.flags = item.data;
    f.logical_min = g_.logical_min;
    f.logical_max = field_maximum(g_.logical_min, g_.logical_max);
    f.physical_min = g_.physical_min;
    f.physical_max = field_maximum(g_.physical_min, g_.physical_max);
    f.unit = g_.unit;
    f.unit_exponent = g_.unit_exponent;
    f.usages = as_ranges(l_.usages);
    f.collection = open_.empty() ? -1 : open_.back();
    f.descriptor_offset = at;
    f.bit_offset = static_cast<uint32_t>(report->bits);
    report->bits += uint64_t{f.bit_size} * f.count;
    // One byte of the buffer is kept for the report id, numbered or not.
    if (report->bits > (uint64_t{options_.max_report_buffer} - 1) * 8)
      return error(at, fmt::format("{} report {} grows past {} bytes ({} bytes of data and the id byte)", kind_name(kind),
                                   g_.report_id, options_.max_report_buffer, (report->bits + 7) / 8));
    if (!f.usages.empty()) {
      size_t& n = usage_fields_[{kind, g_.report_id}];
      if (++n == kMaxFieldsPerReport + 1)
        warn(at, fmt::format("{} report {} has more than {} fields with usages: Linux drops this one and those after it "
                             "(hidraw still carries their bits)",
                             kind_name(kind), g_.report_id, kMaxFieldsPerReport));
    }
    if (f.count > 0 && f.bit_size > 0) d_.fields.push_back(std::move(f));
    return std::nullopt;
  }

  std::optional<ParseError> global_item(const Item& item) {
    const size_t at = item.offset;
    const uint32_t data = item.data;
    const int32_t sdata = sign_extend(data, item.size);
    switch (item.tag) {
      case global_tag::kUsagePage:
        if (data > 0xFFFF)
          warn(at, fmt::format("Usage Page 0x{:X} is wider than 16 bits: usages take its low 16 bits, as in Linux", data));
        g_.usage_page = data;
        break;
      case global_tag::kLogicalMin: g_.logical_min = sdata; break;
      // The spec makes extents signed; descriptors commonly write an unsigned maximum in a
      // short item (0..255 as 15 00 25 FF). As Linux does: the minimum in force decides.
      case global_tag::kLogicalMax: g_.logical_max = g_.logical_min < 0 ? sdata : static_cast<int32_t>(data); break;
      case global_tag::kPhysicalMin: g_.physical_min = sdata; break;
      case global_tag::kPhysicalMax: g_.physical_max = g_.physical_min < 0 ? sdata : static_cast<int32_t>(data); break;
      case global_tag::kUnitExponent:
        // Spec: a 4-bit signed nibble; some descriptors write a whole signed value.
        g_.unit_exponent = (static_cast<uint32_t>(sdata) & ~0xFu) == 0 ? (sdata >= 8 ? sdata - 16 : sdata) : sdata;
        break;
      case global_tag::kUnit: g_.unit = data; break;
      case global_tag::kReportSize:
        if (data > kMaxReportSizeBits)
          return error(at, fmt::format("Report Size {} bits exceeds {}", data, kMaxReportSizeBits));
        g_.report_size = data;
        break;
      case global_tag::kReportCount:
        if (data > kMaxUsages) return error(at, fmt::format("Report Count {} exceeds {}", data, kMaxUsages));
        g_.report_count = data;
        break;
      case global_tag::kReportId:
        if (data == 0) return error(at, "Report ID 0 is reserved");
        if (data > 0xFF) return error(at, fmt::format("Report ID {} does not fit one byte", data));
        g_.report_id = static_cast<uint8_t>(data);
        if (!first_report_id_) first_report_id_ = at;
        break;
      case global_tag::kPush:
        if (stack_.size() >= kMaxPushDepth)
          return error(at, fmt::format("Push nested deeper than {} (Linux's global stack)", kMaxPushDepth));
        stack_.push_back(g_);
        break;
      case global_tag::kPop:
        if (stack_.empty()) return error(at, "Pop without a Push (global stack underflow)");
        g_ = stack_.back();   // the report id too: items after a Pop may be report 0 again
        stack_.pop_back();
        break;
      default: return error(at, fmt::format("global item tag 0x{:X} is reserved", item.tag));
    }
    return std::nullopt;
  }

  std::optional<ParseError> local_item(const Item& item) {
    const size_t at = item.offset;
    const uint32_t data = item.data;
    const bool alternative = l_.delimiter_sets > 1;   // a later Delimiter set: Linux keeps the first
    switch (item.tag) {
      case local_tag::kUsage:
        if (!alternative) return add_usage(at, data, item.size);
        break;
      case local_tag::kUsageMin:
        if (alternative) break;
        l_.usage_min = data;
        l_.usage_min_seen = l_.usage_min_pending = true;
        l_.usage_min_offset = at;
        break;
      case local_tag::kUsageMax: {
        if (alternative) break;
        if (!l_.usage_min_seen)
          warn(at, "Usage Maximum without a Usage Minimum: the range starts at 0, as in Linux");
        l_.usage_min_pending = false;
        // Linux's arithmetic, unsigned 32-bit throughout: a range that would pass the usages
        // one main item may have (a Minimum above the Maximum wraps to such a range) is cut
        // to the usages left, counted from the minimum.
        const uint32_t min = l_.usage_min;
        const auto used = static_cast<uint32_t>(l_.usages.size());
        uint32_t last = data;
        if (data - min + used >= kMaxUsages) {
          last = kMaxUsages - used + min - 1;
          if (min > data)
            warn(at, fmt::format("Usage Minimum 0x{:X} (byte {}) above Usage Maximum 0x{:X}: Linux takes the {} usages "
                                 "from the minimum up",
                                 min, l_.usage_min_offset, data, kMaxUsages - used));
          else
            warn(at, fmt::format("usage range 0x{:X}..0x{:X} passes the {} usages of one main item: cut to 0x{:X}..0x{:X}"
                                 ", as in Linux",
                                 min, data, kMaxUsages, min, last));
          if (last == 0) return error(at, fmt::format("no usage left for this Usage Maximum ({} before one main item)",
                                                      kMaxUsages));
        } else if (min > data) {
          warn(at, fmt::format("Usage Minimum 0x{:X} (byte {}) above Usage Maximum 0x{:X}: no usages, as in Linux", min,
                               l_.usage_min_offset, data));
        }
        // Each usage of the range takes the page as the Maximum's size says. The loop is
        // Linux's too: a range ending at 0xFFFFFFFF wraps on until the usages run out.
        for (uint32_t n = min; n <= last; ++n)
          if (auto e = add_usage(at, n, item.size)) return e;
        break;
      }
      case local_tag::kDesignatorIndex:
      case local_tag::kDesignatorMin:
      case local_tag::kDesignatorMax:
      case local_tag::kStringIndex:
      case local_tag::kStringMin:
      case local_tag::kStringMax: break;   // physical descriptors and strings: not used here
      case local_tag::kDelimiter:
        if (data != 0) {
          if (l_.delimiter_depth > 0) return error(at, "nested Delimiter sets");
          if (data != 1) warn(at, fmt::format("Delimiter value {}: opens a set, as any value but 0 does in Linux", data));
          l_.delimiter_depth = 1;
          ++l_.delimiter_sets;
          l_.delimiter_offset = at;
        } else {
          if (l_.delimiter_depth == 0) return error(at, "Delimiter close without an open set");
          l_.delimiter_depth = 0;
        }
        break;
      default:
        warn(at, fmt::format("local item tag 0x{:X} is reserved; ignored", item.tag));
        break;
    }
    return std::nullopt;
  }

  // Linux numbers each kind on its own: a kind is numbered when one of its reports has an id.
  void finish() {
    for (const ReportKind kind : {ReportKind::input, ReportKind::output, ReportKind::feature}) {
      const bool numbered = d_.numbered(kind);
      d_.uses_report_ids = d_.uses_report_ids || numbered;
      for (Field& f : d_.fields)
        if (f.kind == kind) f.numbered = numbered;
    }
    for (const Report& r : d_.reports) {
      if (r.id != 0 || !first_report_id_) continue;
      const char* k = kind_name(r.kind);
      // Before the first Report ID, or after a Pop back to a state without one.
      if (d_.numbered(r.kind))
        warn(r.descriptor_offset,
             fmt::format("{} item with no Report ID in force (the first is at byte {}): Linux makes it {} report 0, "
                         "which the device sends with a leading 0x00 byte",
                         k, *first_report_id_, k));
      else
        warn(r.descriptor_offset,
             fmt::format("{} item with no Report ID in force (the first is at byte {}): Linux makes it {} report 0; "
                         "no {} report has an id, so they carry no id byte",
                         k, *first_report_id_, k, k));
    }
    // In descriptor order: some warnings are only known later than the byte they name.
    std::stable_sort(d_.warnings.begin(), d_.warnings.end(), [](const std::string& a, const std::string& b) {
      return std::stoul(a.substr(5)) < std::stoul(b.substr(5));
    });
  }

  std::span<const uint8_t> bytes_;
  ParseOptions options_;
  ReportDescriptor d_;
  Globals g_;
  std::vector<Globals> stack_;
  Locals l_;
  std::vector<int> open_;   // collection indices, innermost last
  std::map<std::pair<ReportKind, uint8_t>, size_t> usage_fields_;
  std::optional<size_t> first_report_id_;
};

}  // namespace

std::expected<ReportDescriptor, ParseError> parse_descriptor(std::span<const uint8_t> bytes,
                                                             const ParseOptions& options) {
  return Parser(bytes, options).run();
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

std::expected<uint8_t, std::string> report_id_of(const ReportDescriptor& d, std::span<const uint8_t> report,
                                                 ReportKind kind) {
  if (!d.numbered(kind)) return uint8_t{0};
  if (report.empty()) return std::unexpected(std::string("empty report (no report id byte)"));
  return report[0];
}

namespace {

std::expected<uint64_t, std::string> element_position(const Field& f, uint32_t index, size_t report_bytes,
                                                      uint8_t first_byte, bool uses_report_ids) {
  uses_report_ids = uses_report_ids && f.numbered;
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
  if (uses_report_ids && f.numbered && !report.empty()) report[0] = f.report_id;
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
