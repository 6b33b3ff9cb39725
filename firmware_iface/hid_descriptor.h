#pragma once
// USB HID report descriptors (Device Class Definition for HID 1.11, section 6.2.2): a parser
// that turns any descriptor into the fields of its reports, an extractor that reads a field's
// value from a report by usage, and a writer that emits descriptors item by item (the Phantom
// bridge's descriptor is written with it, so firmware and host share one definition).
//
// Parsing follows the spec's item state machine: global items (usage page, logical/physical
// ranges, unit, report size/count/id) persist and can be pushed and popped; local items
// (usages, usage ranges) apply to the next main item only; main items (input, output, feature,
// collection, end collection) create fields and the collection tree. Like the Linux HID core,
// a logical or physical maximum that reads negative while its minimum is not is taken as
// unsigned (descriptors write 0..255 as 15 00 25 FF), a Usage Page declared after short
// usages applies to them, and reserved main and local tags, reserved item types and collection
// types are ignored with a warning (a device that works under Linux must work here). Every
// rejection names the byte offset.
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
  uint8_t report_id = 0;      // 0: the descriptor uses no report ids
  uint32_t bit_offset = 0;    // from the first data byte, after the report id byte if any
  uint32_t bit_size = 0;
  uint32_t count = 0;
  uint32_t flags = 0;
  int32_t logical_min = 0, logical_max = 0;
  int32_t physical_min = 0, physical_max = 0;   // both 0: same as logical (spec)
  uint32_t unit = 0;
  int8_t unit_exponent = 0;
  // Variables: one usage per element (the last repeats, as the spec says); arrays: the usages
  // an element's value indexes, in order, as ranges.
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
  bool long_item = false;
  int depth = 0;          // collection nesting at this item
};
// The spec's name of an item ("Usage Page", "Logical Minimum", "Input", ...).
std::string item_name(const Item& item);

struct ReportDescriptor {
  std::vector<Item> items;
  std::vector<Collection> collections;
  std::vector<Field> fields;
  bool uses_report_ids = false;
  std::vector<std::string> warnings;   // "byte N: ...": what was ignored

  // Report ids that carry `kind` data, ascending (one entry 0 without report ids).
  std::vector<uint8_t> report_ids(ReportKind kind) const;
  // Length of the report in bytes including the id byte when ids are used; 0 if none.
  size_t report_size(ReportKind kind, uint8_t report_id) const;
};

struct ParseError {
  size_t offset = 0;
  std::string message;
  std::string what() const;   // "byte N: message"
};

std::expected<ReportDescriptor, ParseError> parse_descriptor(std::span<const uint8_t> bytes);

// A field element found by usage.
struct FieldRef {
  const Field* field = nullptr;
  uint32_t index = 0;
};
// The first data variable of `kind` declaring `u`; with `report_id` set, only in that report.
std::optional<FieldRef> find_usage(const ReportDescriptor& d, ReportKind kind, Usage u,
                                   std::optional<uint8_t> report_id = std::nullopt);

// The report id of a received report: its first byte when ids are used, else 0.
std::expected<uint8_t, std::string> report_id_of(const ReportDescriptor& d, std::span<const uint8_t> report);

// The raw logical value of element `index`, sign-extended when the logical minimum is
// negative. `report` includes the id byte when ids are used. Errors: wrong report id, a report
// too short for the field, a field wider than 32 bits.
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
