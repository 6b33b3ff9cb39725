#include <gtest/gtest.h>

#include "firmware_iface/hid_recording.h"
#include "firmware_iface/phantom_hid_report.h"

namespace pd::fw::hid {
namespace {

Recording sample() {
  Recording r;
  r.vendor_id = 0x1209;
  r.product_id = 0x0001;
  r.serial = "PD \"0001\"";
  r.product = "PD Phantom bridge";
  r.descriptor = phantom::report_descriptor();
  r.reports = {{0, {0x01, 0x02}}, {1000, {0x01, 0x03, 0xFF}}, {2'000'123, {0x03}}};
  return r;
}

std::string text_of(const Recording& r) {
  std::string t = format_recording_header(r);
  for (const auto& x : r.reports) t += format_recorded_report(x) + "\n";
  return t;
}

TEST(HidRecording, RoundTripsHeaderAndReports) {
  const Recording r = sample();
  const std::string t = text_of(r);
  EXPECT_NE(t.find("# device 1209:0001 serial \"PD \\\"0001\\\"\""), std::string::npos) << t;
  EXPECT_NE(t.find("(2.000123) 03"), std::string::npos) << t;
  auto back = parse_recording(t + "# a comment\n\n");
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->vendor_id, r.vendor_id);
  EXPECT_EQ(back->product_id, r.product_id);
  EXPECT_EQ(back->serial, r.serial);
  EXPECT_EQ(back->product, r.product);
  EXPECT_EQ(back->descriptor, r.descriptor);
  EXPECT_EQ(back->reports, r.reports);
}

TEST(HidRecording, ErrorsNameTheLine) {
  const std::string good = text_of(sample());
  struct Case {
    std::string text;
    const char* expect;
  };
  const std::string header = format_recording_header(sample());
  const std::vector<Case> cases = {
      {"", "ends inside its header"},
      {"hello\n", "line 1: not a pd-hid-recording"},
      {"# pd-hid-recording 9\n", "line 1: recording version 9"},
      {"# pd-hid-recording 1\n# device 12:34\n", "line 2: device id"},
      {"# pd-hid-recording 1\n# device 1209:0001 serial \"x product \"y\"\n", "line 2: expected 'product"},
      {"# pd-hid-recording 1\n# device 1209:0001 serial \"x\" product \"y\"\n# descriptor 0G\n", "line 3: descriptor"},
      {header + "(0.000000) 01\n(0.5) 01\n", "line 5: time stamp"},
      {header + "(1.000000) 01\n(0.000001) 01\n", "line 5: time stamp 0.000001 goes back"},
      {header + "(0.000000) 0\n", "line 4: report: 1 hex digits"},
      {header + "(0.000000)\n", "line 4: empty report"},
      {header + "0.000000 01\n", "line 4: expected '(SECONDS.MICROS) HEX'"},
  };
  for (const Case& c : cases) {
    auto r = parse_recording(c.text);
    ASSERT_FALSE(r) << c.text;
    EXPECT_NE(r.error().find(c.expect), std::string::npos) << r.error();
  }
}

}  // namespace
}  // namespace pd::fw::hid
