#include <gtest/gtest.h>
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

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
      // Linux's global stack holds 4: the fifth Push is refused (was 16 here).
      {"push overflow", std::vector<uint8_t>(17, 0xA4), 4, "Push nested deeper than 4"},
      // Report Size and Count are checked at their own item, as Linux does, used or not (was
      // at the next main item here).
      {"report size absurd", {0x76, 0x00, 0x10, 0x95, 0x01, 0x81, 0x02}, 0, "Report Size 4096 bits"},
      {"report count absurd", {0x75, 0x08, 0x97, 0xA0, 0x86, 0x01, 0x00, 0x81, 0x02}, 2, "Report Count 100000"},
      {"report too long", {0x76, 0x00, 0x01, 0x96, 0x00, 0x30, 0x81, 0x02}, 6, "grows past 16384 bytes"},
      {"report id 0", {0x85, 0x00}, 0, "Report ID 0 is reserved"},
      {"reserved global tag", {0xC5, 0x00}, 0, "global item tag 0xC"},
      // Usage Maximum without Minimum, Minimum without Maximum, Minimum above Maximum, items
      // before the first Report ID and a Collection's data wider than a byte were refused
      // here; Linux takes them, and so does the parser now (tests below).
      {"logical range backwards", {0x15, 0x10, 0x25, 0x05, 0x75, 0x08, 0x95, 0x01, 0x81, 0x02}, 8,
       "Logical Minimum 16 above Logical Maximum 5"},
      {"logical range backwards in padding", {0x15, 0x10, 0x25, 0x05, 0x75, 0x08, 0x95, 0x01, 0x81, 0x03}, 8,
       "Logical Minimum 16 above Logical Maximum 5"},
      {"unbalanced delimiter", {0xA9, 0x00}, 0, "Delimiter close without an open set"},
      {"nested delimiters", {0xA9, 0x01, 0xA9, 0x01, 0x09, 0x30, 0x81, 0x02}, 2, "nested Delimiter sets"},
      {"delimiter open at the end", {0x09, 0x30, 0x75, 0x08, 0x95, 0x01, 0x81, 0x02, 0xA9, 0x01, 0x09, 0x31}, 8,
       "Delimiter set never closed"},
      {"long item", {0x05, 0x01, 0xA1, 0x01, 0xFE, 0x02, 0x10, 0xAA, 0xBB, 0xC0}, 4, "Linux refuses descriptors with long items"},
      // Any prefix 0xF0-0xFF is a long item, whatever its type bits: 0xF0 is not a main item.
      {"long item of main type", {0x05, 0x01, 0xA1, 0x01, 0xF0, 0x00, 0x00, 0xC0}, 4, "long item (prefix 0xF0"},
      {"report size 257 unused", {0x05, 0x01, 0xA1, 0x01, 0x76, 0x01, 0x01, 0xC0}, 4, "Report Size 257 bits exceeds 256"},
      {"report id 256", {0x86, 0x00, 0x01}, 0, "Report ID 256 does not fit one byte"},
      {"usage index exceeded",
       {0x06, 0x00, 0xFF, 0x19, 0x00, 0x2A, 0xFF, 0x2F, 0x09, 0x01, 0x75, 0x01, 0x95, 0x01, 0x81, 0x02}, 8,
       "more than 12288 usages before one main item"},
      {"no usage left", {0x06, 0x00, 0xFF, 0x19, 0x00, 0x2A, 0xFE, 0x2F, 0x19, 0x00, 0x29, 0x01}, 10,
       "no usage left for this Usage Maximum"},
      // A 4-byte range ending at 0xFFFFFFFF: Linux's unsigned loop wraps to 0 and runs on.
      {"usage range wraps",
       {0x1B, 0xF0, 0xFF, 0xFF, 0xFF, 0x2B, 0xFF, 0xFF, 0xFF, 0xFF, 0x75, 0x01, 0x95, 0x01, 0x81, 0x02}, 5,
       "more than 12288 usages"},
  };
  for (const Malformed& c : cases) {
    auto d = parse_descriptor(c.bytes);
    ASSERT_FALSE(d) << c.what;
    EXPECT_EQ(d.error().offset, c.offset) << c.what << ": " << d.error().what();
    EXPECT_NE(d.error().message.find(c.message), std::string::npos) << c.what << ": " << d.error().what();
    EXPECT_EQ(d.error().what().rfind("byte ", 0), 0u) << c.what;
  }
}

// ---- what Linux 6.1 accepts that this parser once refused, each with a warning ----

bool has_warning(const ReportDescriptor& d, const std::string& start, const std::string& text) {
  for (const auto& w : d.warnings)
    if (w.rfind(start, 0) == 0 && w.find(text) != std::string::npos) return true;
  return false;
}

std::string warnings_of(const ReportDescriptor& d) {
  std::string s;
  for (const auto& w : d.warnings) s += "\n  " + w;
  return s;
}

TEST(HidDescriptorLikeLinux, ItemsBeforeTheFirstReportIdAreReportZero) {
  // Three buttons and 5 bits of padding with no Report ID, then report 2 with X and Y.
  const std::vector<uint8_t> bytes = {0x05, 0x01, 0x09, 0x02, 0xA1, 0x01, 0x05, 0x09, 0x19, 0x01, 0x29, 0x03, 0x15,
                                      0x00, 0x25, 0x01, 0x75, 0x01, 0x95, 0x03, 0x81, 0x02, 0x95, 0x05, 0x81, 0x01,
                                      0x85, 0x02, 0x05, 0x01, 0x09, 0x30, 0x09, 0x31, 0x15, 0x81, 0x25, 0x7F, 0x75,
                                      0x08, 0x95, 0x02, 0x81, 0x06, 0xC0};
  const ReportDescriptor d = parsed(bytes);
  EXPECT_TRUE(d.uses_report_ids);
  EXPECT_TRUE(d.numbered(ReportKind::input));
  ASSERT_EQ(d.reports.size(), 2u);
  EXPECT_EQ(d.reports[0].id, 0u);
  EXPECT_EQ(d.reports[0].bits, 8u);
  EXPECT_EQ(d.reports[1].id, 2u);
  EXPECT_EQ(d.report_ids(ReportKind::input), (std::vector<uint8_t>{0, 2}));
  // Report 0 of a numbered kind travels with a 0x00 id byte, as Linux reads it.
  EXPECT_EQ(d.report_size(ReportKind::input, 0), 2u);
  EXPECT_EQ(d.report_size(ReportKind::input, 2), 3u);
  expect_field(d, usage(page::kButton, 3), 0, 2, 1, 0, 1);
  expect_field(d, usage(page::kGenericDesktop, gd::kY), 2, 8, 8, -127, 127);
  ASSERT_TRUE(has_warning(d, "byte 20: ", "input item with no Report ID in force (the first is at byte 26)"))
      << warnings_of(d);
  EXPECT_TRUE(has_warning(d, "byte 20: ", "leading 0x00 byte"));
  const std::vector<uint8_t> buttons = {0x00, 0x05};
  EXPECT_EQ(*report_id_of(d, buttons), 0u);
  auto b3 = find_usage(d, ReportKind::input, usage(page::kButton, 3));
  EXPECT_EQ(*read_element(*b3->field, b3->index, buttons, d.uses_report_ids), 1);
  const std::vector<uint8_t> axes = {0x02, 0xFB, 0x10};
  EXPECT_FALSE(read_element(*b3->field, b3->index, axes, d.uses_report_ids));   // report 2, not 0
  auto x = find_usage(d, ReportKind::input, usage(page::kGenericDesktop, gd::kX));
  EXPECT_EQ(*read_element(*x->field, x->index, axes, d.uses_report_ids), -5);
}

TEST(HidDescriptorLikeLinux, EachKindIsNumberedOnItsOwn) {
  // Mouse axes with no Report ID, then a vendor feature report 1: Linux numbers the feature
  // reports only, so the input reports carry no id byte although the descriptor uses ids.
  const std::vector<uint8_t> bytes = {0x05, 0x01, 0x09, 0x02, 0xA1, 0x01, 0x09, 0x30, 0x09, 0x31, 0x15, 0x81, 0x25,
                                      0x7F, 0x75, 0x08, 0x95, 0x02, 0x81, 0x06, 0x85, 0x01, 0x06, 0x00, 0xFF, 0x09,
                                      0x01, 0x15, 0x00, 0x26, 0xFF, 0x00, 0x75, 0x08, 0x95, 0x01, 0xB1, 0x02, 0xC0};
  const ReportDescriptor d = parsed(bytes);
  EXPECT_TRUE(d.uses_report_ids);
  EXPECT_FALSE(d.numbered(ReportKind::input));
  EXPECT_TRUE(d.numbered(ReportKind::feature));
  EXPECT_EQ(d.report_size(ReportKind::input, 0), 2u);
  EXPECT_EQ(d.report_size(ReportKind::feature, 1), 2u);
  EXPECT_TRUE(has_warning(d, "byte 18: ", "no input report has an id, so they carry no id byte")) << warnings_of(d);
  const std::vector<uint8_t> report = {0xFB, 0x64};
  EXPECT_EQ(*report_id_of(d, report), 0u);
  auto y = find_usage(d, ReportKind::input, usage(page::kGenericDesktop, gd::kY));
  ASSERT_TRUE(y);
  EXPECT_FALSE(y->field->numbered);
  // The caller passes the descriptor's uses_report_ids, as the drivers do: still no id byte.
  EXPECT_EQ(*read_element(*y->field, y->index, report, d.uses_report_ids), 100);
  auto v = find_usage(d, ReportKind::feature, usage(page::kVendorFirst, 0x01));
  const std::vector<uint8_t> feature = {0x01, 0x7E};
  EXPECT_EQ(*read_element(*v->field, v->index, feature, d.uses_report_ids), 0x7E);
  std::vector<uint8_t> out(2, 0);
  ASSERT_TRUE(write_element(*y->field, y->index, -2, out, d.uses_report_ids));
  EXPECT_EQ(out, (std::vector<uint8_t>{0x00, 0xFE}));
}

TEST(HidDescriptorLikeLinux, APopCanFallBackToReportZero) {
  // Push, Report ID 1, buttons; Pop restores the state without a Report ID: X is report 0.
  const std::vector<uint8_t> bytes = {0x05, 0x01, 0x09, 0x04, 0xA1, 0x01, 0x15, 0x00, 0x25, 0x01, 0x75, 0x01, 0x95, 0x08,
                                      0xA4, 0x85, 0x01, 0x05, 0x09, 0x19, 0x01, 0x29, 0x08, 0x81, 0x02, 0xB4, 0x05, 0x01,
                                      0x09, 0x30, 0x26, 0xFF, 0x00, 0x75, 0x08, 0x95, 0x01, 0x81, 0x02, 0xC0};
  const ReportDescriptor d = parsed(bytes);
  ASSERT_EQ(d.reports.size(), 2u);
  EXPECT_EQ(d.reports[0].id, 1u);
  EXPECT_EQ(d.reports[1].id, 0u);
  expect_field(d, usage(page::kGenericDesktop, gd::kX), 0, 0, 8, 0, 255);
  EXPECT_TRUE(has_warning(d, "byte 37: ", "Linux makes it input report 0")) << warnings_of(d);
}

TEST(HidDescriptorLikeLinux, AnOpenDelimiterSetClosesAtTheMainItem) {
  const std::vector<uint8_t> open = {0x05, 0x01, 0x09, 0x02, 0xA1, 0x01, 0xA9, 0x01, 0x09, 0x30, 0x09, 0x31,
                                     0x15, 0x81, 0x25, 0x7F, 0x75, 0x08, 0x95, 0x02, 0x81, 0x06, 0xC0};
  const ReportDescriptor d = parsed(open);
  expect_field(d, usage(page::kGenericDesktop, gd::kX), 0, 0, 8, -127, 127);
  expect_field(d, usage(page::kGenericDesktop, gd::kY), 0, 8, 8, -127, 127);
  EXPECT_TRUE(has_warning(d, "byte 6: ", "Delimiter set still open at the Input at byte 20")) << warnings_of(d);
  // Linux keeps the usages of the first set, all of them, and drops the later sets.
  const std::vector<uint8_t> sets = {0x05, 0x01, 0x09, 0x02, 0xA1, 0x01, 0xA9, 0x01, 0x09, 0x30, 0x09, 0x31, 0xA9, 0x00,
                                     0xA9, 0x01, 0x09, 0x32, 0xA9, 0x00, 0x15, 0x81, 0x25, 0x7F, 0x75, 0x08, 0x95, 0x03,
                                     0x81, 0x06, 0xC0};
  const ReportDescriptor s = parsed(sets);
  ASSERT_EQ(s.fields.size(), 1u);
  EXPECT_EQ(s.fields[0].usages, (std::vector<UsageRange>{{usage(page::kGenericDesktop, gd::kX),
                                                          usage(page::kGenericDesktop, gd::kY)}}));
  EXPECT_EQ(s.fields[0].usage_of_element(2), usage(page::kGenericDesktop, gd::kY));   // not Z
  EXPECT_TRUE(s.warnings.empty()) << warnings_of(s);
  // Delimiter (2) opens a set, as any value but 0 does there.
  std::vector<uint8_t> two = open;
  two[7] = 0x02;
  EXPECT_TRUE(has_warning(parsed(two), "byte 6: ", "Delimiter value 2: opens a set"));
}

TEST(HidDescriptorLikeLinux, CollectionsNestToAnyDepth) {
  DescriptorWriter w;
  w.usage_page(page::kGenericDesktop).usage(gd::kMouse).collection(CollectionType::application);
  for (int k = 0; k < 69; ++k) w.collection(CollectionType::logical);
  w.usage(gd::kX).logical_min(-127).logical_max(127).report_size(8).report_count(1).input(flag::kDataVarAbs | flag::kRelative);
  for (int k = 0; k < 70; ++k) w.end_collection();
  const ReportDescriptor d = parsed(w.bytes());
  EXPECT_EQ(d.collections.size(), 70u);
  ASSERT_EQ(d.fields.size(), 1u);
  int depth = 0;
  for (int c = d.fields[0].collection; c >= 0; c = d.collections[static_cast<size_t>(c)].parent) ++depth;
  EXPECT_EQ(depth, 70);
  ASSERT_EQ(d.warnings.size(), 1u) << warnings_of(d);
  EXPECT_EQ(d.warnings[0], fmt::format("byte {}: collections nested deeper than 64: accepted (Linux sets no limit)",
                                       d.collections[64].descriptor_offset));
}

TEST(HidDescriptorLikeLinux, UsageMinimumAboveMaximumTakesLinuxsClamp) {
  // Button page, Usage Minimum 5, Maximum 3: Linux's unsigned count wraps past its 12288
  // usages and it takes the 12288 from the minimum: Button 5 .. Button 0x3004.
  const std::vector<uint8_t> bytes = {0x05, 0x09, 0x09, 0x01, 0xA1, 0x01, 0x19, 0x05, 0x29, 0x03, 0x15,
                                      0x00, 0x25, 0x01, 0x75, 0x01, 0x95, 0x03, 0x81, 0x02, 0xC0};
  const ReportDescriptor d = parsed(bytes);
  ASSERT_EQ(d.fields.size(), 1u);
  EXPECT_EQ(d.fields[0].usages, (std::vector<UsageRange>{{usage(page::kButton, 5), usage(page::kButton, 0x3004)}}));
  expect_field(d, usage(page::kButton, 7), 0, 2, 1, 0, 1);
  ASSERT_EQ(d.warnings.size(), 1u) << warnings_of(d);
  EXPECT_EQ(d.warnings[0],
            "byte 8: Usage Minimum 0x5 (byte 6) above Usage Maximum 0x3: Linux takes the 12288 usages from the minimum up");
  // After one Usage the wrapped count lands below the limit: no usage from the range.
  const std::vector<uint8_t> after = {0x05, 0x09, 0x09, 0x01, 0xA1, 0x01, 0x09, 0x01, 0x19, 0x05, 0x29, 0x04,
                                      0x15, 0x00, 0x25, 0x01, 0x75, 0x01, 0x95, 0x03, 0x81, 0x02, 0xC0};
  const ReportDescriptor a = parsed(after);
  ASSERT_EQ(a.fields.size(), 1u);
  EXPECT_EQ(a.fields[0].usages, (std::vector<UsageRange>{{usage(page::kButton, 1), usage(page::kButton, 1)}}));
  EXPECT_TRUE(has_warning(a, "byte 10: ", "above Usage Maximum 0x4: no usages")) << warnings_of(a);
}

TEST(HidDescriptorLikeLinux, AUsageRangeIsCutAtTheUsagesOfOneMainItem) {
  // 0..0xFFFF on a vendor page (as an ITE keyboard writes it): Linux keeps 0..0x2FFF.
  const std::vector<uint8_t> bytes = {0x06, 0x00, 0xFF, 0x09, 0x01, 0xA1, 0x01, 0x19, 0x00, 0x2A, 0xFF, 0xFF,
                                      0x15, 0x00, 0x26, 0xFF, 0x00, 0x75, 0x08, 0x95, 0x04, 0x81, 0x00, 0xC0};
  const ReportDescriptor d = parsed(bytes);
  ASSERT_EQ(d.fields.size(), 1u);
  EXPECT_EQ(d.fields[0].usages, (std::vector<UsageRange>{{usage(0xFF00, 0), usage(0xFF00, 0x2FFF)}}));
  EXPECT_EQ(d.fields[0].usage_of_array_value(255), usage(0xFF00, 0xFF));   // logical 0..255 indexes the first 256
  EXPECT_TRUE(has_warning(d, "byte 9: ", "usage range 0x0..0xFFFF passes the 12288 usages of one main item: cut to "
                                         "0x0..0x2FFF"))
      << warnings_of(d);
}

TEST(HidDescriptorLikeLinux, AHalfUsageRange) {
  // Usage Minimum alone: ignored, the Input is padding.
  const std::vector<uint8_t> min_only = {0x05, 0x09, 0x09, 0x01, 0xA1, 0x01, 0x19, 0x01, 0x15, 0x00,
                                         0x25, 0x01, 0x75, 0x01, 0x95, 0x03, 0x81, 0x02, 0xC0};
  const ReportDescriptor m = parsed(min_only);
  ASSERT_EQ(m.fields.size(), 1u);
  EXPECT_TRUE(m.fields[0].usages.empty());
  EXPECT_EQ(m.report_size(ReportKind::input, 0), 1u);
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_EQ(m.warnings[0], "byte 6: Usage Minimum without a Usage Maximum before the Input at byte 16: ignored, as Linux does");
  // Usage Maximum alone: the range starts at 0 (Button 0 .. 3).
  const std::vector<uint8_t> max_only = {0x05, 0x09, 0x09, 0x01, 0xA1, 0x01, 0x29, 0x03, 0x15, 0x00,
                                         0x25, 0x01, 0x75, 0x01, 0x95, 0x04, 0x81, 0x02, 0xC0};
  const ReportDescriptor x = parsed(max_only);
  ASSERT_EQ(x.fields.size(), 1u);
  EXPECT_EQ(x.fields[0].usages, (std::vector<UsageRange>{{usage(page::kButton, 0), usage(page::kButton, 3)}}));
  EXPECT_TRUE(has_warning(x, "byte 6: ", "Usage Maximum without a Usage Minimum: the range starts at 0"));
  // A Usage Page between Minimum and Maximum: the range takes the page in force at the Maximum.
  const std::vector<uint8_t> between = {0x05, 0x09, 0x19, 0x01, 0x05, 0x01, 0x29, 0x03, 0x15, 0x81,
                                        0x25, 0x7F, 0x75, 0x08, 0x95, 0x03, 0x81, 0x02};
  const ReportDescriptor b = parsed(between);
  ASSERT_EQ(b.fields.size(), 1u);
  EXPECT_EQ(b.fields[0].usages, (std::vector<UsageRange>{{usage(page::kGenericDesktop, 1), usage(page::kGenericDesktop, 3)}}));
  EXPECT_TRUE(b.warnings.empty()) << warnings_of(b);
}

TEST(HidDescriptorLikeLinux, DataWiderThanItsFieldIsCutAsLinuxCutsIt) {
  // A 4-byte Usage Page 0x00010001, a Collection with 2-byte data 0x0101.
  const std::vector<uint8_t> bytes = {0x07, 0x01, 0x00, 0x01, 0x00, 0x09, 0x02, 0xA2, 0x01, 0x01, 0x09, 0x30, 0x09,
                                      0x31, 0x15, 0x81, 0x25, 0x7F, 0x75, 0x08, 0x95, 0x02, 0x81, 0x06, 0xC0};
  const ReportDescriptor d = parsed(bytes);
  ASSERT_EQ(d.collections.size(), 1u);
  EXPECT_EQ(d.collections[0].type, CollectionType::application);
  EXPECT_EQ(d.collections[0].usage, usage(page::kGenericDesktop, gd::kMouse));
  expect_field(d, usage(page::kGenericDesktop, gd::kY), 0, 8, 8, -127, 127);
  ASSERT_EQ(d.warnings.size(), 2u) << warnings_of(d);
  EXPECT_EQ(d.warnings[0], "byte 0: Usage Page 0x10001 is wider than 16 bits: usages take its low 16 bits, as in Linux");
  EXPECT_EQ(d.warnings[1], "byte 7: Collection data 0x101 is wider than a byte: its type is the low byte 0x01, as in Linux");
}

TEST(HidDescriptorLikeLinux, AMaximumIsReadByTheMinimumInForce) {
  // Logical Maximum 0xFF while the minimum is 0 reads 255; a later Minimum of -127 does not
  // change it (Linux reads each item once): -127..255.
  const ReportDescriptor d =
      parsed(std::vector<uint8_t>{0x09, 0x30, 0x25, 0xFF, 0x15, 0x81, 0x75, 0x08, 0x95, 0x01, 0x81, 0x02});
  EXPECT_EQ(d.fields[0].logical_min, -127);
  EXPECT_EQ(d.fields[0].logical_max, 255);
  // 0..0xFFFFFFFF: unsigned, beyond int32: saturated (Linux's s32 shows -1).
  const ReportDescriptor u = parsed(std::vector<uint8_t>{0x09, 0x30, 0x15, 0x00, 0x27, 0xFF, 0xFF, 0xFF, 0xFF, 0x35,
                                                         0x00, 0x47, 0xFF, 0xFF, 0xFF, 0xFF, 0x75, 0x20, 0x95, 0x01,
                                                         0x81, 0x02});
  EXPECT_EQ(u.fields[0].logical_min, 0);
  EXPECT_EQ(u.fields[0].logical_max, INT32_MAX);
  EXPECT_EQ(u.fields[0].physical_max, INT32_MAX);
  EXPECT_FALSE(u.fields[0].is_signed());
}

TEST(HidDescriptorLikeLinux, UnitExponentsAsLinuxReadsThem) {
  auto exponent = [](std::vector<uint8_t> item) {
    std::vector<uint8_t> bytes = {0x09, 0x30};
    bytes.insert(bytes.end(), item.begin(), item.end());
    for (uint8_t b : {0x75, 0x08, 0x95, 0x01, 0x81, 0x02}) bytes.push_back(b);
    return parsed(bytes).fields.at(0).unit_exponent;
  };
  EXPECT_EQ(exponent({0x55, 0x0E}), -2);          // the spec's nibble
  EXPECT_EQ(exponent({0x55, 0x07}), 7);
  EXPECT_EQ(exponent({0x55, 0xFE}), -2);          // a whole signed byte
  EXPECT_EQ(exponent({0x56, 0x10, 0x00}), 16);    // neither: as written
  EXPECT_EQ(exponent({0x57, 0x00, 0x01, 0x00, 0x00}), 256);
}

TEST(HidDescriptorLikeLinux, AReportHasTheTransportsLimit) {
  // Report 1: 4095 bytes of data, then 4096.
  auto descriptor = [](uint16_t count) {
    return std::vector<uint8_t>{0x06, 0x00, 0xFF, 0x09, 0x01, 0xA1, 0x01, 0x85, 0x01, 0x09, 0x01, 0x15,
                                0x00, 0x26, 0xFF, 0x00, 0x75, 0x08, 0x96, static_cast<uint8_t>(count),
                                static_cast<uint8_t>(count >> 8), 0x81, 0x02, 0xC0};
  };
  const ParseOptions uhid{kUhidMaxReportBuffer};
  auto most = parse_descriptor(descriptor(4095), uhid);
  ASSERT_TRUE(most) << most.error().what();
  EXPECT_EQ(most->report_size(ReportKind::input, 1), 4096u);
  auto over = parse_descriptor(descriptor(4096), uhid);
  ASSERT_FALSE(over);
  EXPECT_EQ(over.error().what(), "byte 21: input report 1 grows past 4096 bytes (4096 bytes of data and the id byte)");
  // USB, I2C and Bluetooth take 16384.
  EXPECT_TRUE(parse_descriptor(descriptor(4096)));
}

TEST(HidDescriptorLikeLinux, ItemsWithoutDataMakeAReportButNoField) {
  // Report Size 0 with a usage: Linux lists a field of no bits; it carries nothing, so we
  // list none, but the report is there.
  const ReportDescriptor d =
      parsed(std::vector<uint8_t>{0x05, 0x01, 0x09, 0x02, 0xA1, 0x01, 0x09, 0x30, 0x75, 0x00, 0x95, 0x01, 0x81, 0x02, 0xC0});
  EXPECT_TRUE(d.fields.empty());
  ASSERT_EQ(d.reports.size(), 1u);
  EXPECT_EQ(d.reports[0].bits, 0u);
  EXPECT_EQ(d.report_size(ReportKind::input, 0), 0u);
}

TEST(HidDescriptorLikeLinux, FieldsBeyondLinuxs256AreKeptWithAWarning) {
  DescriptorWriter w;
  w.usage_page(page::kGenericDesktop).usage(gd::kJoystick).collection(CollectionType::application);
  w.logical_min(0).logical_max(1).report_size(1).report_count(1);
  for (int k = 0; k < 257; ++k) w.usage(gd::kX).input(flag::kDataVarAbs);
  w.end_collection();
  const ReportDescriptor d = parsed(w.bytes());
  EXPECT_EQ(d.fields.size(), 257u);
  EXPECT_EQ(d.fields.back().bit_offset, 256u);
  ASSERT_EQ(d.warnings.size(), 1u) << warnings_of(d);
  EXPECT_EQ(d.warnings[0], fmt::format("byte {}: input report 0 has more than 256 fields with usages: Linux drops this "
                                       "one and those after it (hidraw still carries their bits)",
                                       d.fields.back().descriptor_offset));
}

TEST(HidDescriptorLikeLinux, PushesNestFourDeepAndMayStayOpen) {
  std::vector<uint8_t> bytes = {0x05, 0x01, 0xA4, 0xA4, 0xA4, 0xA4, 0x09, 0x30, 0x75, 0x08, 0x95, 0x01, 0x81, 0x02};
  EXPECT_TRUE(parse_descriptor(bytes));
  bytes.insert(bytes.begin() + 2, 0xA4);
  auto five = parse_descriptor(bytes);
  ASSERT_FALSE(five);
  EXPECT_EQ(five.error().what(), "byte 6: Push nested deeper than 4 (Linux's global stack)");
}

// ---- the corpus, against the verdicts its files record for Linux ----

struct CorpusFile {
  std::string name;
  std::vector<uint8_t> bytes;
  std::string kernel;   // "accept" or "refuse ..."
};

std::vector<CorpusFile> corpus() {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(__FILE__).parent_path().parent_path() / "data" / "hid-descriptors";
  std::vector<CorpusFile> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".hex") continue;
    CorpusFile c;
    c.name = e.path().filename().string();
    std::ifstream in(e.path());
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("# kernel: ", 0) == 0) c.kernel = line.substr(10);
      if (line.empty() || line[0] == '#') continue;
      std::istringstream words(line);
      std::string w;
      while (words >> w) c.bytes.push_back(static_cast<uint8_t>(std::stoul(w, nullptr, 16)));
    }
    out.push_back(std::move(c));
  }
  std::sort(out.begin(), out.end(), [](const CorpusFile& a, const CorpusFile& b) { return a.name < b.name; });
  return out;
}

TEST(HidDescriptorCorpus, EveryFileGetsTheVerdictLinuxGaveIt) {
  const auto files = corpus();
  ASSERT_GE(files.size(), 70u);
  size_t accepted = 0;
  for (const CorpusFile& c : files) {
    ASSERT_FALSE(c.bytes.empty()) << c.name;
    ASSERT_TRUE(c.kernel == "accept" || c.kernel.rfind("refuse", 0) == 0) << c.name << ": '# kernel: " << c.kernel << "'";
    // The verdicts are uhid's (the oracle test creates the devices there).
    auto d = parse_descriptor(c.bytes, ParseOptions{kUhidMaxReportBuffer});
    if (c.kernel == "accept") {
      EXPECT_TRUE(d) << c.name << ": " << d.error().what();
      accepted += d.has_value();
    } else {
      EXPECT_FALSE(d) << c.name << ": accepted, Linux: " << c.kernel;
    }
  }
  EXPECT_GE(accepted, 40u);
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
