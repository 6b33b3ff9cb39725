#include <gtest/gtest.h>

#include <random>

#include "firmware_iface/hid_descriptor.h"
#include "firmware_iface/phantom_hid_report.h"
#include "firmware_iface/spacemouse_hid.h"

namespace pd::fw::hid {
namespace {

// The boot mouse of HID 1.11, appendix E.10, byte for byte.
const std::vector<uint8_t> kBootMouse = {
    0x05, 0x01, 0x09, 0x02, 0xA1, 0x01, 0x09, 0x01, 0xA1, 0x00, 0x05, 0x09, 0x19, 0x01, 0x29, 0x03,
    0x15, 0x00, 0x25, 0x01, 0x95, 0x03, 0x75, 0x01, 0x81, 0x02, 0x95, 0x01, 0x75, 0x05, 0x81, 0x01,
    0x05, 0x01, 0x09, 0x30, 0x09, 0x31, 0x15, 0x81, 0x25, 0x7F, 0x75, 0x08, 0x95, 0x02, 0x81, 0x06,
    0xC0, 0xC0};

// A generic USB gamepad: report 1 = four 8-bit axes (0..255 written as 26 FF 00), a hat switch
// with a null state in degrees, twelve buttons; report 2 = a two-motor rumble output.
const std::vector<uint8_t> kGamepad = {
    0x05, 0x01, 0x09, 0x05, 0xA1, 0x01, 0x85, 0x01,                    // GD, Gamepad, App, Report 1
    0x09, 0x01, 0xA1, 0x00,                                            // Pointer, Physical
    0x09, 0x30, 0x09, 0x31, 0x09, 0x32, 0x09, 0x35,                    // X Y Z Rz
    0x15, 0x00, 0x26, 0xFF, 0x00, 0x75, 0x08, 0x95, 0x04, 0x81, 0x02,  // 0..255, 8 x 4, Input
    0xC0,                                                              // End Physical
    0x09, 0x39, 0x15, 0x00, 0x25, 0x07, 0x35, 0x00, 0x46, 0x3B, 0x01,  // Hat 0..7, 0..315
    0x65, 0x14, 0x75, 0x04, 0x95, 0x01, 0x81, 0x42,                    // degrees, 4 bits, null state
    0x65, 0x00, 0x45, 0x00,                                            // unit none, physical = logical
    0x05, 0x09, 0x19, 0x01, 0x29, 0x0C, 0x15, 0x00, 0x25, 0x01,        // Buttons 1-12
    0x75, 0x01, 0x95, 0x0C, 0x81, 0x02,
    0x85, 0x02, 0x06, 0x00, 0xFF, 0x09, 0x21, 0x15, 0x00, 0x26, 0xFF, 0x00,   // Report 2, vendor rumble
    0x75, 0x08, 0x95, 0x02, 0x91, 0x02,
    0xC0};

ReportDescriptor parsed(std::span<const uint8_t> bytes) {
  auto d = parse_descriptor(bytes);
  EXPECT_TRUE(d) << d.error().what();
  return d ? *d : ReportDescriptor{};
}

void expect_field(const ReportDescriptor& d, Usage u, uint8_t id, uint32_t bit_offset, uint32_t bits, int32_t lmin,
                  int32_t lmax, ReportKind kind = ReportKind::input) {
  auto f = find_usage(d, kind, u);
  ASSERT_TRUE(f) << std::hex << u;
  const uint32_t at = f->field->bit_offset + f->index * f->field->bit_size;
  EXPECT_EQ(f->field->report_id, id) << std::hex << u;
  EXPECT_EQ(at, bit_offset) << std::hex << u;
  EXPECT_EQ(f->field->bit_size, bits) << std::hex << u;
  EXPECT_EQ(f->field->logical_min, lmin) << std::hex << u;
  EXPECT_EQ(f->field->logical_max, lmax) << std::hex << u;
}

TEST(HidDescriptor, TheBootMouse) {
  const ReportDescriptor d = parsed(kBootMouse);
  EXPECT_FALSE(d.uses_report_ids);
  EXPECT_EQ(d.report_size(ReportKind::input, 0), 3u);
  ASSERT_EQ(d.collections.size(), 2u);
  EXPECT_EQ(d.collections[0].type, CollectionType::application);
  EXPECT_EQ(d.collections[0].usage, usage(page::kGenericDesktop, gd::kMouse));
  EXPECT_EQ(d.collections[1].usage, usage(page::kGenericDesktop, gd::kPointer));
  EXPECT_EQ(d.collections[1].parent, 0);
  for (uint16_t b = 1; b <= 3; ++b) expect_field(d, usage(page::kButton, b), 0, b - 1u, 1, 0, 1);
  expect_field(d, usage(page::kGenericDesktop, gd::kX), 0, 8, 8, -127, 127);
  expect_field(d, usage(page::kGenericDesktop, gd::kY), 0, 16, 8, -127, 127);
  auto x = find_usage(d, ReportKind::input, usage(page::kGenericDesktop, gd::kX));
  EXPECT_TRUE(x->field->relative());
  // The five padding bits are a constant field at bit 3.
  ASSERT_EQ(d.fields.size(), 3u);
  EXPECT_TRUE(d.fields[1].constant());
  EXPECT_EQ(d.fields[1].bit_offset, 3u);
  EXPECT_EQ(d.fields[1].bit_size, 5u);
  // A report: button 1 and 3, X = -5, Y = 100.
  const std::vector<uint8_t> report = {0x05, 0xFB, 0x64};
  EXPECT_EQ(*read_element(*x->field, x->index, report, false), -5);
  auto y = find_usage(d, ReportKind::input, usage(page::kGenericDesktop, gd::kY));
  EXPECT_EQ(*read_element(*y->field, y->index, report, false), 100);
  auto b3 = find_usage(d, ReportKind::input, usage(page::kButton, 3));
  EXPECT_EQ(*read_element(*b3->field, b3->index, report, false), 1);
  auto b2 = find_usage(d, ReportKind::input, usage(page::kButton, 2));
  EXPECT_EQ(*read_element(*b2->field, b2->index, report, false), 0);
}

TEST(HidDescriptor, AGamepadWithAHatSwitchAndARumbleOutput) {
  const ReportDescriptor d = parsed(kGamepad);
  EXPECT_TRUE(d.uses_report_ids);
  // Offsets count from the first data byte; the report id is byte 0 of the report.
  expect_field(d, usage(page::kGenericDesktop, gd::kX), 1, 0, 8, 0, 255);
  expect_field(d, usage(page::kGenericDesktop, gd::kY), 1, 8, 8, 0, 255);
  expect_field(d, usage(page::kGenericDesktop, gd::kZ), 1, 16, 8, 0, 255);
  expect_field(d, usage(page::kGenericDesktop, gd::kRz), 1, 24, 8, 0, 255);
  expect_field(d, usage(page::kGenericDesktop, gd::kHatSwitch), 1, 32, 4, 0, 7);
  for (uint16_t b = 1; b <= 12; ++b) expect_field(d, usage(page::kButton, b), 1, 35u + b, 1, 0, 1);
  expect_field(d, usage(page::kVendorFirst, 0x21), 2, 0, 8, 0, 255, ReportKind::output);
  EXPECT_EQ(d.report_size(ReportKind::input, 1), 7u);
  EXPECT_EQ(d.report_size(ReportKind::output, 2), 3u);
  EXPECT_EQ(d.report_ids(ReportKind::input), std::vector<uint8_t>{1});
  auto hat = find_usage(d, ReportKind::input, usage(page::kGenericDesktop, gd::kHatSwitch));
  EXPECT_EQ(hat->field->physical_max, 315);
  EXPECT_EQ(unit_name(hat->field->unit), "deg");
  EXPECT_TRUE(hat->field->flags & flag::kNullState);
  // The unsigned 0..255 axis: 255 reads as 255, not -1; the hat at 6 is 270 degrees.
  const std::vector<uint8_t> report = {0x01, 0xFF, 0x80, 0x00, 0x10, 0x06, 0x10};
  auto x = find_usage(d, ReportKind::input, usage(page::kGenericDesktop, gd::kX));
  EXPECT_EQ(*read_element(*x->field, x->index, report, true), 255);
  EXPECT_DOUBLE_EQ(normalized(*x->field, 255), 1.0);
  EXPECT_NEAR(to_physical(*hat->field, *read_element(*hat->field, hat->index, report, true)), 270.0, 1e-9);
  auto b9 = find_usage(d, ReportKind::input, usage(page::kButton, 9));   // data bit 44: report byte 6, bit 4
  EXPECT_EQ(*read_element(*b9->field, b9->index, report, true), 1);
  // Wrong report id and short reports are named.
  const std::vector<uint8_t> other = {0x02, 0x00, 0x00};
  EXPECT_NE(read_element(*x->field, x->index, other, true).error().find("report id 2"), std::string::npos);
  const std::vector<uint8_t> shorty = {0x01, 0x00};
  EXPECT_FALSE(read_element(*b9->field, b9->index, shorty, true));
}

TEST(HidDescriptor, TheSplitSpaceMouse) {
  const ReportDescriptor d = parsed(spacemouse::split_report_descriptor());
  const uint16_t gdp = page::kGenericDesktop;
  expect_field(d, usage(gdp, gd::kX), 1, 0, 16, -350, 350);
  expect_field(d, usage(gdp, gd::kY), 1, 16, 16, -350, 350);
  expect_field(d, usage(gdp, gd::kZ), 1, 32, 16, -350, 350);
  expect_field(d, usage(gdp, gd::kRx), 2, 0, 16, -350, 350);
  expect_field(d, usage(gdp, gd::kRy), 2, 16, 16, -350, 350);
  expect_field(d, usage(gdp, gd::kRz), 2, 32, 16, -350, 350);
  expect_field(d, usage(page::kButton, 1), 3, 0, 1, 0, 1);
  expect_field(d, usage(page::kButton, 2), 3, 1, 1, 0, 1);
  expect_field(d, usage(page::kLed, 0x4B), 4, 0, 1, 0, 1, ReportKind::output);
  EXPECT_EQ(d.report_size(ReportKind::input, 1), 7u);
  EXPECT_EQ(d.report_size(ReportKind::input, 2), 7u);
  EXPECT_EQ(d.report_size(ReportKind::input, 3), 3u);
  EXPECT_EQ(d.report_size(ReportKind::output, 4), 2u);
  EXPECT_EQ(d.report_ids(ReportKind::feature), (std::vector<uint8_t>{5, 6}));
  auto x = find_usage(d, ReportKind::input, usage(gdp, gd::kX));
  EXPECT_EQ(x->field->physical_min, -1400);
  EXPECT_EQ(x->field->physical_max, 1400);
  EXPECT_EQ(x->field->unit_exponent, -4);
  EXPECT_EQ(unit_name(x->field->unit), "cm");
  EXPECT_TRUE(x->field->relative());
  // -350 in report 1's X: A2 FE.
  const std::vector<uint8_t> report = {0x01, 0xA2, 0xFE, 0x5E, 0x01, 0x00, 0x00};
  EXPECT_EQ(*read_element(*x->field, x->index, report, true), -350);
  EXPECT_DOUBLE_EQ(normalized(*x->field, -350), -1.0);
  EXPECT_DOUBLE_EQ(to_physical(*x->field, -350), -1400.0);
}

TEST(HidDescriptor, TheCombinedSpaceMouse) {
  const ReportDescriptor d = parsed(spacemouse::combined_report_descriptor());
  const uint16_t gdp = page::kGenericDesktop;
  const uint16_t axes[] = {gd::kX, gd::kY, gd::kZ, gd::kRx, gd::kRy, gd::kRz};
  for (uint32_t i = 0; i < 6; ++i) expect_field(d, usage(gdp, axes[i]), 1, 16 * i, 16, -350, 350);
  EXPECT_EQ(d.report_size(ReportKind::input, 1), 13u);
  EXPECT_EQ(d.report_size(ReportKind::input, 3), 3u);
}

TEST(HidDescriptor, ThePhantomBridgeDescriptorDeclaresExactlyTheEncodedLayout) {
  const ReportDescriptor d = parsed(phantom::report_descriptor());
  ASSERT_TRUE(d.uses_report_ids);
  EXPECT_EQ(d.report_size(ReportKind::input, phantom::kInputReportId), phantom::kInputReportSize);
  EXPECT_EQ(d.report_size(ReportKind::output, phantom::kOutputReportId), phantom::kOutputReportSize);
  const uint16_t vp = phantom::kUsagePage;
  expect_field(d, usage(vp, phantom::kUsageSequence), 1, 0, 16, 0, 0xFFFF);
  for (int j = 0; j < 6; ++j)
    expect_field(d, usage(vp, phantom::kUsageEncoderFirst + j), 1, 32u + 32u * j, 32, INT32_MIN, INT32_MAX);
  auto force = find_usage(d, ReportKind::output, usage(vp, phantom::kUsageForceFirst));
  ASSERT_TRUE(force);
  EXPECT_EQ(unit_name(force->field->unit), "cm g s^-2");
  EXPECT_EQ(force->field->unit_exponent, 2);   // 10^2 dyn = 1 mN
  EXPECT_EQ(force->field->logical_max, phantom::kMaxForceMilliNewton);

  // Random reports read through the descriptor give what decode_input gives.
  std::mt19937 rng(7);
  for (int n = 0; n < 200; ++n) {
    phantom::InputReport r;
    r.sequence = static_cast<uint16_t>(rng());
    r.status = static_cast<uint8_t>(rng() & 0x0F);
    r.buttons = static_cast<uint8_t>(rng() & 0x07);
    for (auto& c : r.counts) c = static_cast<int32_t>(rng());
    const auto bytes = phantom::encode_input(r);
    auto seq = find_usage(d, ReportKind::input, usage(vp, phantom::kUsageSequence));
    EXPECT_EQ(*read_element(*seq->field, seq->index, bytes, true), r.sequence);
    for (int b = 0; b < phantom::kStatusBits; ++b) {
      auto f = find_usage(d, ReportKind::input, usage(vp, phantom::kUsageStatusFirst + b));
      EXPECT_EQ(*read_element(*f->field, f->index, bytes, true), (r.status >> b) & 1);
    }
    for (int b = 0; b < phantom::kButtonCount; ++b) {
      auto f = find_usage(d, ReportKind::input, usage(page::kButton, b + 1));
      EXPECT_EQ(*read_element(*f->field, f->index, bytes, true), (r.buttons >> b) & 1);
    }
    for (int j = 0; j < 6; ++j) {
      auto f = find_usage(d, ReportKind::input, usage(vp, phantom::kUsageEncoderFirst + j));
      EXPECT_EQ(*read_element(*f->field, f->index, bytes, true), r.counts[j]);
    }
    phantom::OutputReport o;
    for (auto& f : o.force_milli) f = static_cast<int16_t>(static_cast<int>(rng() % 6601) - 3300);
    o.motors_enabled = rng() & 1;
    const auto ob = phantom::encode_output(o);
    for (int i = 0; i < 3; ++i) {
      auto f = find_usage(d, ReportKind::output, usage(vp, phantom::kUsageForceFirst + i));
      EXPECT_EQ(*read_element(*f->field, f->index, ob, true), o.force_milli[i]);
    }
    auto en = find_usage(d, ReportKind::output, usage(vp, phantom::kUsageMotorsEnable));
    EXPECT_EQ(*read_element(*en->field, en->index, ob, true), o.motors_enabled ? 1 : 0);
  }
}

TEST(HidDescriptor, ItemsAreListedWithOffsetsAndDepth) {
  const ReportDescriptor d = parsed(kBootMouse);
  ASSERT_EQ(d.items.size(), 26u);
  EXPECT_EQ(item_name(d.items[0]), "Usage Page");
  EXPECT_EQ(d.items[2].offset, 4u);
  EXPECT_EQ(item_name(d.items[2]), "Collection");
  EXPECT_EQ(d.items[3].depth, 1);
  EXPECT_EQ(item_name(d.items.back()), "End Collection");
  EXPECT_EQ(d.items.back().depth, 0);
}

TEST(HidDescriptor, PushAndPopRestoreTheGlobals) {
  DescriptorWriter w;
  w.usage_page(page::kGenericDesktop).usage(gd::kJoystick).collection(CollectionType::application);
  w.logical_min(-100).logical_max(100).report_size(8).report_count(1);
  w.push().logical_min(0).logical_max(1).report_size(1).report_count(8);
  w.usage_page(page::kButton).usage_min(1).usage_max(8).input(flag::kDataVarAbs).pop();
  w.usage_page(page::kGenericDesktop).usage(gd::kX).input(flag::kDataVarAbs);
  w.end_collection();
  const ReportDescriptor d = parsed(w.bytes());
  expect_field(d, usage(page::kButton, 8), 0, 7, 1, 0, 1);
  expect_field(d, usage(page::kGenericDesktop, gd::kX), 0, 8, 8, -100, 100);
}

TEST(HidDescriptor, ArraysIndexTheirUsageList) {
  // A keyboard-like array: two slots, each a usage index into 0x04..0x1D (a..z).
  DescriptorWriter w;
  w.usage_page(page::kGenericDesktop).usage(gd::kKeyboard).collection(CollectionType::application);
  w.usage_page(page::kKeyboard).usage_min(0x04).usage_max(0x1D).logical_min(0).logical_max(25);
  w.report_size(8).report_count(2).input(0);   // data, array, absolute
  w.end_collection();
  const ReportDescriptor d = parsed(w.bytes());
  ASSERT_EQ(d.fields.size(), 1u);
  const Field& f = d.fields[0];
  EXPECT_FALSE(f.variable());
  EXPECT_EQ(f.usage_of_array_value(0), usage(page::kKeyboard, 0x04));
  EXPECT_EQ(f.usage_of_array_value(25), usage(page::kKeyboard, 0x1D));
  EXPECT_EQ(f.usage_of_array_value(26), 0u);
  EXPECT_FALSE(find_usage(d, ReportKind::input, usage(page::kKeyboard, 0x04)));   // not a variable
}

TEST(HidDescriptor, ExtendedUsagesAndUnitExponentBytes) {
  // A 4-byte usage carries its own page; a unit exponent written as a whole byte (0xFD = -3).
  const std::vector<uint8_t> bytes = {0x0B, 0x30, 0x00, 0x01, 0x00, 0x55, 0xFD, 0x15, 0x00, 0x25, 0x64,
                                      0x75, 0x08, 0x95, 0x01, 0x81, 0x02};
  const ReportDescriptor d = parsed(bytes);
  ASSERT_EQ(d.fields.size(), 1u);
  EXPECT_EQ(d.fields[0].usage_of_element(0), usage(page::kGenericDesktop, gd::kX));
  EXPECT_EQ(d.fields[0].unit_exponent, -3);
}

struct Malformed {
  const char* what;
  std::vector<uint8_t> bytes;
  size_t offset;
  const char* message;
};

TEST(HidDescriptor, MalformedDescriptorsAreRejectedNamingTheByte) {
  const std::vector<Malformed> cases = {
      {"empty", {}, 0, "empty descriptor"},
      {"truncated short item", {0x05, 0x01, 0x26, 0xFF}, 2, "Logical Maximum item truncated"},
      {"truncated prefix data", {0x05}, 0, "Usage Page item truncated"},
      {"truncated long item", {0x05, 0x01, 0xFE, 0x05, 0x00, 0x01}, 2, "long item truncated"},
      {"end without collection", {0x05, 0x01, 0xC0}, 2, "End Collection without an open Collection"},
      {"collection never closed", {0x05, 0x01, 0xA1, 0x01, 0xA1, 0x00, 0xC0}, 2, "Collection never closed"},
      {"pop underflow", {0x05, 0x01, 0xB4}, 2, "Pop without a Push"},
      {"push overflow", std::vector<uint8_t>(17, 0xA4), 16, "Push nested deeper"},
      {"report size absurd", {0x76, 0x00, 0x10, 0x95, 0x01, 0x81, 0x02}, 5, "Report Size 4096 bits"},
      {"report count absurd", {0x75, 0x08, 0x97, 0xA0, 0x86, 0x01, 0x00, 0x81, 0x02}, 7, "Report Count 100000"},
      {"report too long", {0x76, 0x00, 0x01, 0x96, 0x00, 0x30, 0x81, 0x02}, 6, "grows past 16384 bytes"},
      {"report id 0", {0x85, 0x00}, 0, "Report ID 0 is reserved"},
      {"reserved global tag", {0xC5, 0x00}, 0, "global item tag 0xC"},
      {"usage max without min", {0x05, 0x09, 0x29, 0x03}, 2, "Usage Maximum without a Usage Minimum"},
      {"usage min without max", {0x05, 0x09, 0x19, 0x01, 0x75, 0x01, 0x95, 0x01, 0x81, 0x02}, 2,
       "Usage Minimum without a Usage Maximum"},
      {"usage range backwards", {0x05, 0x09, 0x19, 0x05, 0x29, 0x03}, 4, "Usage Maximum 0x3 below"},
      {"logical range backwards", {0x15, 0x10, 0x25, 0x05, 0x75, 0x08, 0x95, 0x01, 0x81, 0x02}, 8,
       "Logical Minimum 16 above Logical Maximum 5"},
      {"field before the first report id", {0x75, 0x08, 0x95, 0x01, 0x81, 0x02, 0x85, 0x01, 0x81, 0x02}, 4,
       "before the first Report ID"},
      {"unbalanced delimiter", {0xA9, 0x00}, 0, "Delimiter close without an open set"},
      {"collection type beyond a byte", {0xA2, 0x00, 0x01, 0xC0}, 0, "Collection type 0x100 does not fit one byte"},
  };
  for (const Malformed& c : cases) {
    auto d = parse_descriptor(c.bytes);
    ASSERT_FALSE(d) << c.what;
    EXPECT_EQ(d.error().offset, c.offset) << c.what << ": " << d.error().what();
    EXPECT_NE(d.error().message.find(c.message), std::string::npos) << c.what << ": " << d.error().what();
    EXPECT_EQ(d.error().what().rfind("byte ", 0), 0u) << c.what;
  }
}

TEST(HidDescriptor, ReservedItemsAreIgnoredWithAWarningAsLinuxDoes) {
  // A reserved item type, a reserved main tag, a reserved local tag and a reserved collection
  // type around a boot mouse: Linux binds such devices, so the fields must still be found.
  std::vector<uint8_t> bytes = {0x0C, 0xD1, 0x00, 0xB9, 0x01, 0xA1, 0x10};
  bytes.insert(bytes.end(), kBootMouse.begin(), kBootMouse.end());
  bytes.push_back(0xC0);
  const ReportDescriptor d = parsed(bytes);
  ASSERT_EQ(d.warnings.size(), 4u);
  EXPECT_EQ(d.warnings[0], "byte 0: item type 3 (reserved) in prefix 0x0C; ignored");
  EXPECT_EQ(d.warnings[1], "byte 1: main item tag 0xD is reserved; ignored");
  EXPECT_EQ(d.warnings[2], "byte 3: local item tag 0xB is reserved; ignored");
  EXPECT_EQ(d.warnings[3], "byte 5: Collection type 0x10 is reserved");
  expect_field(d, usage(page::kGenericDesktop, gd::kY), 0, 16, 8, -127, 127);
}

TEST(HidDescriptor, AnUnsignedMaximumInAShortItem) {
  // 15 00 25 FF: 0..255, not 0..-1 (as Linux reads it); and with a negative minimum, signed.
  const ReportDescriptor u = parsed(std::vector<uint8_t>{0x09, 0x30, 0x15, 0x00, 0x25, 0xFF, 0x75, 0x08, 0x95, 0x01, 0x81, 0x02});
  EXPECT_EQ(u.fields[0].logical_min, 0);
  EXPECT_EQ(u.fields[0].logical_max, 255);
  EXPECT_FALSE(u.fields[0].is_signed());
  const std::vector<uint8_t> report = {0xFF};
  EXPECT_EQ(*read_element(u.fields[0], 0, report, false), 255);
  EXPECT_DOUBLE_EQ(centered(u.fields[0], 255), 1.0);
  EXPECT_NEAR(centered(u.fields[0], 128), 0.0, 0.005);   // a stick at rest
  EXPECT_DOUBLE_EQ(centered(u.fields[0], 0), -1.0);
  const ReportDescriptor s = parsed(std::vector<uint8_t>{0x09, 0x30, 0x15, 0x81, 0x25, 0x7F, 0x75, 0x08, 0x95, 0x01, 0x81, 0x02});
  EXPECT_EQ(*read_element(s.fields[0], 0, report, false), -1);
}

TEST(HidDescriptor, AUsagePageAfterShortUsagesAppliesToThem) {
  // Usage (X), Usage Page (Generic Desktop), Input: X is a Generic Desktop usage (HID 1.11
  // 6.2.2.8; Linux concatenates the last usage page at the main item).
  const ReportDescriptor d = parsed(std::vector<uint8_t>{0x05, 0x09, 0x09, 0x30, 0x09, 0x31, 0x05, 0x01, 0x15, 0x81,
                                                         0x25, 0x7F, 0x75, 0x08, 0x95, 0x02, 0x81, 0x02});
  expect_field(d, usage(page::kGenericDesktop, gd::kX), 0, 0, 8, -127, 127);
  expect_field(d, usage(page::kGenericDesktop, gd::kY), 0, 8, 8, -127, 127);
  // Usages already on the current page stop the re-paging; extended usages keep their page.
  const ReportDescriptor e = parsed(std::vector<uint8_t>{0x0B, 0x01, 0x00, 0x09, 0x00, 0x05, 0x01, 0x09, 0x30,
                                                         0x75, 0x08, 0x95, 0x02, 0x81, 0x02});
  EXPECT_EQ(e.fields[0].usage_of_element(0), usage(page::kButton, 1));
  EXPECT_EQ(e.fields[0].usage_of_element(1), usage(page::kGenericDesktop, gd::kX));
}

TEST(HidDescriptor, WriteThenReadEveryElementBack) {
  const ReportDescriptor d = parsed(kGamepad);
  std::mt19937 rng(3);
  for (const Field& f : d.fields) {
    if (f.constant()) continue;
    std::vector<uint8_t> report(d.report_size(f.kind, f.report_id), 0);
    for (uint32_t k = 0; k < f.count; ++k) {
      const int64_t span = int64_t{f.logical_max} - f.logical_min + 1;
      const int64_t v = f.logical_min + static_cast<int64_t>(rng() % static_cast<uint64_t>(span));
      ASSERT_TRUE(write_element(f, k, v, report, true));
      EXPECT_EQ(*read_element(f, k, report, true), v);
    }
  }
}

TEST(HidDescriptor, UnitNamesReadLikeUnits) {
  EXPECT_EQ(unit_name(0), "none");
  EXPECT_EQ(unit_name(unit::kCentimetre), "cm");
  EXPECT_EQ(unit_name(unit::kRadian), "rad");
  EXPECT_EQ(unit_name(0xF011), "cm s^-1");   // velocity
  EXPECT_EQ(unit_name(0x1001), "s");
}

}  // namespace
}  // namespace pd::fw::hid
