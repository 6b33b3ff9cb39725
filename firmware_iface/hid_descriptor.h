#pragma once
// USB HID report descriptors (Device Class Definition for HID 1.11, section 6.2.2): a parser
// that turns any descriptor into the fields of its reports, an extractor that reads a field's
// value from a report by usage, and a writer that emits descriptors item by item (the Phantom
// bridge's descriptor is written with it, so firmware and host share one definition).
//
// Parsing follows the spec's item state machine: global items (usage page, logical/physical
// ranges, unit, report size/count/id) persist and can be pushed and popped; local items
// (usages, usage ranges) apply to the next main item only; main items (input, output, feature,
// collection, end collection) create fields and the collection tree.
//
// What it accepts and refuses is what Linux 6.1's HID core (hid_open_report, the kernel of
// Debian 12) accepts and refuses, decision for decision: a device that works under Linux must
// work here, and a descriptor Linux refuses never reaches a program on Linux, so accepting it
// would only hide the fault. tests/kernel/hid_oracle_test.cpp checks this against the kernel
// itself, field by field, on a corpus of real devices' descriptors and crafted edge cases
// (tests/data/hid-descriptors); docs/kernel-tests.md lists the differences that are by design.
//   Accepted as Linux does, each with a warning in ReportDescriptor::warnings:
//   - main items before the first Report ID: they form report 0 of their kind; a kind that
//     also has numbered reports then takes report 0 with a leading 0x00 byte (Linux numbers
//     each kind separately: numbered());
//   - a Delimiter set still open at a main item (the main item closes it); of the sets, the
//     usages before and inside the first count, the later sets are alternatives and dropped;
//   - collections nested to any depth (warned past 64);
//   - Usage Minimum above Usage Maximum: like any range that passes the 12288 usages one main
//     item may have, it gives the 12288 usages from the minimum up (Linux's clamp);
//   - Usage Minimum without Usage Maximum (ignored) and Usage Maximum without Minimum (from 0);
//   - wider data than a field holds: a Collection type or Usage Page wider than a byte or 16
//     bits (their low byte / 16 bits), a Delimiter value other than 0 or 1 (opens);
//   - reserved main and local tags, reserved item types and collection types (ignored);
//   - more than 256 fields with usages in one report (Linux drops the extra ones; we keep them,
//     since hidraw still carries their bits).
//   Silently, as Linux does: a logical or physical maximum is read unsigned when the minimum
//   before it is not negative (0..255 as 15 00 25 FF); a Usage Page declared after short usages
//   applies to them; Pushes left open at the end; Report Size or Count 0.
//   Refused, as Linux refuses, naming the byte: any long item (prefixes 0xF0-0xFF); a truncated
//   item; Push nested deeper than 4 and Pop without Push; Report Size above 256 bits, Report
//   Count above 12288 and Report ID 0 or above 255, at the item itself; a reserved global tag;
//   more than 12288 usages before one main item; a logical maximum below the minimum, padding
//   included; End Collection without a Collection and a Collection or Delimiter set still open
//   at the end; an empty descriptor; a report longer than the transport's buffer
//   (ParseOptions: 16384 bytes on USB, I2C and Bluetooth; uhid, whose limit is 4096, passes
//   kUhidMaxReportBuffer).
// Every rejection and every warning names the byte offset.
#include <cstdint>
#include <expected>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pd::fw::hid {

// A usage with its page: page in the high 16 bits, id in the low 16 (the spec's "extended usage").
using Usage = uint32_t;
constexpr Usage usage(uint16_t page, uint16_t id) { return (uint32_t{page} << 16) | id; }
constexpr uint16_t usage_page_of(Usage u) { return static_cast<uint16_t>(u >> 16); }
constexpr uint16_t usage_id_of(Usage u) { return static_cast<uint16_t>(u); }

namespace page {
constexpr uint16_t kGenericDesktop = 0x01;
constexpr uint16_t kSimulation = 0x02;
constexpr uint16_t kGenericDevice = 0x06;
constexpr uint16_t kKeyboard = 0x07;
constexpr uint16_t kLed = 0x08;
constexpr uint16_t kButton = 0x09;
constexpr uint16_t kConsumer = 0x0C;
constexpr uint16_t kVendorFirst = 0xFF00;
}  // namespace page

namespace gd {   // Generic Desktop usages
constexpr uint16_t kPointer = 0x01, kMouse = 0x02, kJoystick = 0x04, kGamepad = 0x05, kKeyboard = 0x06,
                   kMultiAxisController = 0x08;
constexpr uint16_t kX = 0x30, kY = 0x31, kZ = 0x32, kRx = 0x33, kRy = 0x34, kRz = 0x35, kSlider = 0x36,
                   kDial = 0x37, kWheel = 0x38, kHatSwitch = 0x39;
}  // namespace gd

enum class ReportKind : uint8_t { input, output, feature };
const char* kind_name(ReportKind k);

// Main item data bits (HID 1.11, 6.2.2.5).
namespace flag {
constexpr uint32_t kConstant = 1u << 0;   // else data
constexpr uint32_t kVariable = 1u << 1;   // else array
constexpr uint32_t kRelative = 1u << 2;   // else absolute
constexpr uint32_t kWrap = 1u << 3;
constexpr uint32_t kNonLinear = 1u << 4;
constexpr uint32_t kNoPreferred = 1u << 5;
constexpr uint32_t kNullState = 1u << 6;
constexpr uint32_t kVolatile = 1u << 7;   // output and feature only
constexpr uint32_t kBufferedBytes = 1u << 8;
constexpr uint32_t kDataVarAbs = kVariable;
constexpr uint32_t kConstPadding = kConstant | kVariable;
}  // namespace flag

enum class CollectionType : uint8_t {
  physical = 0, application = 1, logical = 2, report = 3, named_array = 4, usage_switch = 5, usage_modifier = 6
};

struct UsageRange {
  Usage min = 0, max = 0;
  friend bool operator==(const UsageRange&, const UsageRange&) = default;
};

// One main item's worth of report data: `count` elements of `bit_size` bits each.
struct Field {
  ReportKind kind = ReportKind::input;
  // 0: the descriptor uses no report ids, or the field comes before the first Report ID
  // (Linux's report 0).
  uint8_t report_id = 0;
  // Its kind's reports start with a report id byte (0x00 for report 0). Linux numbers input,
  // output and feature reports separately: a kind whose only report is report 0 is not
  // numbered even when the others are. read_element and write_element count the id byte only
  // when this and their uses_report_ids say so, so a caller passing the descriptor's
  // uses_report_ids reads every kind right.
  bool numbered = true;
  uint32_t bit_offset = 0;    // from the first data byte, after the report id byte if any
  uint32_t bit_size = 0;
  uint32_t count = 0;
  uint32_t flags = 0;
  // An unsigned 32-bit maximum above INT32_MAX (minimum not negative) reads INT32_MAX here;
  // Linux stores the same bits in an s32 and shows them negative.
  int32_t logical_min = 0, logical_max = 0;
  int32_t physical_min = 0, physical_max = 0;   // both 0: same as logical (spec)
  uint32_t unit = 0;
  int32_t unit_exponent = 0;   // a nibble 0..15 read as -8..7, any other value as written
  // Variables: one usage per element (the last repeats, as the spec says); arrays: the usages
  // an element's value indexes, in order, as ranges of consecutive usages. Empty: padding.
  std::vector<UsageRange> usages;
  int collection = -1;        // innermost enclosing collection, index into collections
  size_t descriptor_offset = 0;   // byte offset of the main item, for messages

  bool constant() const { return flags & flag::kConstant; }
  bool variable() const { return flags & flag::kVariable; }
  bool relative() const { return flags & flag::kRelative; }
  bool is_signed() const { return logical_min < 0; }
  // The usage of element `index` (variables) or the usage a logical array value selects;
  // 0 when none.
  Usage usage_of_element(uint32_t index) const;
  Usage usage_of_array_value(int64_t value) const;
};

struct Collection {
  CollectionType type = CollectionType::physical;
  Usage usage = 0;
  int parent = -1;
  size_t descriptor_offset = 0;
};

enum class ItemType : uint8_t { main = 0, global = 1, local = 2, reserved = 3 };

// One item as it appears in the descriptor (for tools that print the tree).
struct Item {
  size_t offset = 0;      // of the prefix byte
  ItemType type = ItemType::main;
  uint8_t tag = 0;
  uint8_t size = 0;       // data bytes: 0, 1, 2 or 4 (long items: their data length)
  uint32_t data = 0;      // unsigned, little-endian; long items: 0
  bool long_item = false; // never in a parsed descriptor: Linux refuses long items
  int depth = 0;          // collection nesting at this item
};
// The spec's name of an item ("Usage Page", "Logical Minimum", "Input", ...).
std::string item_name(const Item& item);

// One report: all the main items of one kind and report id.
struct Report {
  ReportKind kind = ReportKind::input;
  uint8_t id = 0;
  uint64_t bits = 0;              // data bits, padding included, the id byte not
  size_t descriptor_offset = 0;   // of its first main item
};

struct ReportDescriptor {
  std::vector<Item> items;
  std::vector<Collection> collections;
  // Main items with data bits (padding too: a constant field, or one without usages); items
  // of Report Size or Count 0 carry nothing and make no field.
  std::vector<Field> fields;
  // Every report a main item names, in the order Linux lists them per kind (first use).
  std::vector<Report> reports;
  bool uses_report_ids = false;        // some kind is numbered
  std::vector<std::string> warnings;   // "byte N: ...": what was ignored or read as Linux reads it

  // Whether `kind`'s reports start with a report id byte: some report of that kind has an id.
  bool numbered(ReportKind kind) const;
  // Report ids that carry `kind` data, ascending (one entry 0 without report ids).
  std::vector<uint8_t> report_ids(ReportKind kind) const;
  // Length of the report in bytes as it travels, the id byte included when its kind is
  // numbered; 0 if it has no data.
  size_t report_size(ReportKind kind, uint8_t report_id) const;
};

struct ParseError {
  size_t offset = 0;
  std::string message;
  std::string what() const;   // "byte N: message"
};

// Linux refuses a descriptor one of whose reports needs more than the transport's report
// buffer, one byte kept for the report id (hid_add_field's check, at parse time): 16384 bytes
// (HID_MAX_BUFFER_SIZE) on USB, I2C and Bluetooth, 4096 (UHID_DATA_MAX) on uhid. The limit
// belongs to the transport, not the descriptor, so it is an option: the default is the
// common one, and code that creates uhid devices (or checks a descriptor for them) passes
// kUhidMaxReportBuffer.
constexpr size_t kMaxReportBuffer = 16384;
constexpr size_t kUhidMaxReportBuffer = 4096;
struct ParseOptions {
  size_t max_report_buffer = kMaxReportBuffer;   // bytes, the id byte included
};

std::expected<ReportDescriptor, ParseError> parse_descriptor(std::span<const uint8_t> bytes,
                                                             const ParseOptions& options = {});

// A field element found by usage.
struct FieldRef {
  const Field* field = nullptr;
  uint32_t index = 0;
};
// The first data variable of `kind` declaring `u`; with `report_id` set, only in that report.
std::optional<FieldRef> find_usage(const ReportDescriptor& d, ReportKind kind, Usage u,
                                   std::optional<uint8_t> report_id = std::nullopt);

// The report id of a received report of `kind`: its first byte when that kind is numbered,
// else 0.
std::expected<uint8_t, std::string> report_id_of(const ReportDescriptor& d, std::span<const uint8_t> report,
                                                 ReportKind kind = ReportKind::input);

// The raw logical value of element `index`, sign-extended when the logical minimum is
// negative. `report` includes the id byte when ids are used (uses_report_ids, and the field's
// kind is numbered). Errors: wrong report id, a report too short for the field, a field wider
// than 32 bits.
std::expected<int32_t, std::string> read_element(const Field& f, uint32_t index, std::span<const uint8_t> report,
                                                 bool uses_report_ids);
// Writes the element (truncated to its bit size); the report buffer must be long enough.
std::expected<void, std::string> write_element(const Field& f, uint32_t index, int64_t value,
                                               std::span<uint8_t> report, bool uses_report_ids);
// Logical value to physical units (the physical range when declared, else logical), before
// the unit exponent.
double to_physical(const Field& f, int32_t logical);
// The value scaled to [-1, 1] (signed ranges, by the larger magnitude) or [0, 1].
double normalized(const Field& f, int32_t logical);
// An axis's deflection in [-1, 1]: signed ranges as normalized(), unsigned ones about their
// middle (a 0..255 stick at rest reads 0, not 0.5).
double centered(const Field& f, int32_t logical);

// Emits a descriptor item by item in the shortest encoding.
class DescriptorWriter {
 public:
  DescriptorWriter& usage_page(uint16_t page);
  DescriptorWriter& usage(uint16_t id);
  DescriptorWriter& usage_extended(Usage u);
  DescriptorWriter& usage_min(uint16_t id);
  DescriptorWriter& usage_max(uint16_t id);
  DescriptorWriter& collection(CollectionType type);
  DescriptorWriter& end_collection();
  DescriptorWriter& logical_min(int32_t v);
  DescriptorWriter& logical_max(int32_t v);
  DescriptorWriter& physical_min(int32_t v);
  DescriptorWriter& physical_max(int32_t v);
  DescriptorWriter& unit(uint32_t u);
  DescriptorWriter& unit_exponent(int8_t e);
  DescriptorWriter& report_size(uint32_t bits);
  DescriptorWriter& report_count(uint32_t n);
  DescriptorWriter& report_id(uint8_t id);
  DescriptorWriter& push();
  DescriptorWriter& pop();
  DescriptorWriter& input(uint32_t flags);
  DescriptorWriter& output(uint32_t flags);
  DescriptorWriter& feature(uint32_t flags);
  const std::vector<uint8_t>& bytes() const { return bytes_; }

 private:
  DescriptorWriter& item_unsigned(ItemType type, uint8_t tag, uint32_t v);
  DescriptorWriter& item_signed(ItemType type, uint8_t tag, int32_t v);
  void emit(ItemType type, uint8_t tag, uint32_t v, int size);
  std::vector<uint8_t> bytes_;
};

// HID unit codes (6.2.2.7): nibbles are system, length, mass, time, temperature, current,
// luminous intensity; each a signed 4-bit exponent.
namespace unit {
constexpr uint32_t kNone = 0;
constexpr uint32_t kSiLinear = 0x1, kSiRotation = 0x2;
constexpr uint32_t kCentimetre = 0x11;            // SI linear, length^1
constexpr uint32_t kRadian = 0x12;                // SI rotation, length^1 (rad)
constexpr uint32_t kNewtonInSiLinear = 0xE111;    // g cm s^-2 (dyn); exponent 5 makes it N
}  // namespace unit
// A usage in words: "X", "Button 3", "Multi-axis Controller", "LED:0x4B", "0xFF00:0x0010".
std::string usage_name(Usage u);

// A unit code in words, e.g. "cm", "g cm s^-2", "rad".
std::string unit_name(uint32_t unit);

}  // namespace pd::fw::hid
