#include <gtest/gtest.h>

#include "firmware_iface/candump.h"

#include <variant>

namespace pd::fw {
namespace {

TEST(Candump, ParsesTheCanonicalLine) {
  auto l = parse_candump("(1700000000.000100) can0 123#DEADBEEF");
  ASSERT_TRUE(l) << l.error();
  EXPECT_EQ(l->timestamp_us, 1700000000000100);
  EXPECT_EQ(l->interface, "can0");
  EXPECT_EQ(l->frame.id, 0x123u);
  EXPECT_EQ(l->frame.len, 4);
  EXPECT_EQ(l->frame.data[0], 0xDE);
  EXPECT_EQ(l->frame.data[3], 0xEF);
  EXPECT_FALSE(l->frame.extended);
  EXPECT_EQ(format_candump(*l), "(1700000000.000100) can0 123#DEADBEEF");
}

TEST(Candump, ExtendedRemoteErrorAndEmptyFramesRoundTrip) {
  for (const char* s : {"(1.000001) vcan0 12345678#00FF", "(2.500000) can1 404#R", "(3.000000) can0 20000004#0000080000000000",
                        "(4.000000) wamcan0 004#", "(5.123456) can0 1FFFFFFF#0102030405060708"}) {
    auto l = parse_candump(s);
    ASSERT_TRUE(l) << s << ": " << l.error();
    EXPECT_EQ(format_candump(*l), s);
  }
  auto err = parse_candump("(3.000000) can0 20000004#0000080000000000");
  EXPECT_TRUE(err->frame.error);
  EXPECT_EQ(err->frame.id, 0x4u);
  auto rtr = parse_candump("(2.500000) can1 404#R");
  EXPECT_TRUE(rtr->frame.remote);
}

TEST(Candump, MalformedLinesAreRefusedWithAReason) {
  const char* bad[] = {"1700000000.000100) can0 123#DEADBEEF", "(1700000000.0001) can0 123#00",
                       "(1.000000) can0 123DEADBEEF",           "(1.000000) can0 12#00",
                       "(1.000000) can0 800#00",                "(1.000000) can0 123#ABC",
                       "(1.000000) can0 123#000102030405060708", "(1.000000) can0 123#zz",
                       "(1.000000)can0 123#00",                 "(x.000000) can0 123#00"};
  for (const char* s : bad) {
    auto l = parse_candump(s);
    EXPECT_FALSE(l) << s;
    if (!l) {
      EXPECT_NE(l.error().find("candump line"), std::string::npos);
    }
  }
}

TEST(Candump, TimestampsAreDigitsOnly) {
  EXPECT_FALSE(parse_candump("(5.-00001) can0 123#00"));
  EXPECT_FALSE(parse_candump("(+5.000001) can0 123#00"));
  EXPECT_FALSE(parse_candump("(99999999999999.000001) can0 123#00"));
  EXPECT_FALSE(parse_candump("(.000001) can0 123#00"));
}

TEST(Candump, DirectionSuffixOfCandumpX) {
  auto rx = parse_candump("(1.000000) can0 463#012345 R");
  ASSERT_TRUE(rx);
  EXPECT_EQ(rx->direction, CandumpDirection::Rx);
  EXPECT_EQ(rx->frame.id, 0x463u);
  EXPECT_EQ(rx->frame.len, 3);
  EXPECT_EQ(format_candump(*rx), "(1.000000) can0 463#012345 R");
  auto tx = parse_candump("(1.000000) can0 404#R T");
  ASSERT_TRUE(tx);
  EXPECT_EQ(tx->direction, CandumpDirection::Tx);
  EXPECT_TRUE(tx->frame.remote);
  EXPECT_EQ(format_candump(*tx), "(1.000000) can0 404#R T");
  for (const char* s : {"(1.000000) can0 463#01 X", "(1.000000) can0 463#01 ", "(1.000000) can0 463#01 RT"})
    EXPECT_FALSE(parse_candump(s)) << s;
}

TEST(Candump, RemoteLengthSurvivesTheRoundTrip) {
  auto l = parse_candump("(2.000001) can0 123#R4");
  ASSERT_TRUE(l);
  EXPECT_EQ(l->frame.len, 4);
  EXPECT_EQ(format_candump(*l), "(2.000001) can0 123#R4");
}


// candump -L writes CAN FD frames as ID##<flags digit><data>; `can decode` reads them.
TEST(Candump, CanFdLinesRoundTrip) {
  for (const char* s : {"(1.000000) vcan0 123##1DEADBEEF", "(2.000002) can0 1ABCDEF0##3", "(3.000000) can0 7FF##0" 
                        "00112233445566778899AABBCCDDEEFF00112233445566778899AABBCCDDEEFF00112233445566778899AABBCCDDEEFF"
                        "00112233445566778899AABBCCDDEEFF"}) {
    auto l = parse_candump(s);
    ASSERT_TRUE(l) << s << ": " << l.error();
    ASSERT_TRUE(l->fd) << s;
    EXPECT_EQ(format_candump(*l), s);
  }
  auto l = parse_candump("(1.000000) vcan0 123##1DEADBEEF");
  EXPECT_EQ(l->fd->id, 0x123u);
  EXPECT_FALSE(l->fd->extended);
  EXPECT_EQ(l->fd->flags, kCanFdBrs);
  EXPECT_EQ(l->fd->len, 4);
  EXPECT_EQ(l->fd->data[3], 0xEF);
  EXPECT_TRUE(parse_candump("(2.000002) can0 1ABCDEF0##3")->fd->extended);
  // What the old parser said of it: "data byte '#4' is not hexadecimal".
  for (const char* bad : {"(1.000000) can0 123##", "(1.000000) can0 123##G00", "(1.000000) can0 123##1ABC",
                          "(1.000000) can0 800##100", "(1.000000) can0 20000001##000"}) {
    auto b = parse_candump(bad);
    EXPECT_FALSE(b) << bad;
  }
}

// candump right-aligns interface names to the longest one it records.
TEST(Candump, PaddedInterfaceNamesOfAMultiInterfaceDumpParse) {
  auto l = parse_candump("(1700000000.000100)  can0 123#00");
  ASSERT_TRUE(l) << l.error();
  EXPECT_EQ(l->interface, "can0");
}

TEST(Candump, DropcountAndCommentLinesAreTold) {
  EXPECT_EQ(format_dropcount("vcan0", 1, 1), "DROPCOUNT: dropped 1 CAN frame on 'vcan0' socket (total drops 1)");
  EXPECT_EQ(format_dropcount("can0", 5, 12), "DROPCOUNT: dropped 5 CAN frames on 'can0' socket (total drops 12)");
  EXPECT_EQ(candump_comment("DROPCOUNT: dropped 5 CAN frames on 'can0' socket (total drops 12)\n"),
            "DROPCOUNT: dropped 5 CAN frames on 'can0' socket (total drops 12)");
  EXPECT_EQ(candump_comment("# recorded at the bench"), "# recorded at the bench");
  EXPECT_FALSE(candump_comment("(1.000000) can0 123#00"));
  EXPECT_FALSE(candump_comment("garbage"));
}

CanFrame classic(std::string_view s) {
  auto r = parse_cansend(s);
  EXPECT_TRUE(r) << s << ": " << (r ? "" : r.error());
  if (!r || !std::holds_alternative<CanFrame>(*r)) {
    ADD_FAILURE() << s << ": not a classic frame";
    return {};
  }
  return std::get<CanFrame>(*r);
}

// The forms cansend (can-utils 2020.11, lib.c parse_canframe) takes and sends as written.
TEST(Cansend, AcceptsWhatCansendSendsAsWritten) {
  CanFrame f = classic("5A1#11.22.33");
  EXPECT_EQ(f.id, 0x5A1u);
  EXPECT_EQ(f.len, 3);
  EXPECT_EQ(f.data[2], 0x33);
  EXPECT_EQ(classic("5A1#112233"), f);
  EXPECT_EQ(classic("5a1#11.2233"), f);   // lower case, dots before any byte
  EXPECT_EQ(classic("5A1#11.22.33."), f); // a last dot
  f = classic("123#R");
  EXPECT_TRUE(f.remote);
  EXPECT_EQ(f.len, 0);
  EXPECT_EQ(classic("123#r"), f);
  f = classic("123#R4");
  EXPECT_TRUE(f.remote);
  EXPECT_EQ(f.len, 4);
  f = classic("1F334455#1122334455667788");
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.id, 0x1F334455u);
  EXPECT_EQ(f.len, 8);
  f = classic("00000123#R2");
  EXPECT_TRUE(f.extended && f.remote);
  EXPECT_EQ(f.len, 2);
  EXPECT_EQ(classic("123#").len, 0);
  EXPECT_EQ(classic("7FF#00").id, 0x7FFu);

  auto fd = parse_cansend("213##311");
  ASSERT_TRUE(fd && std::holds_alternative<CanFdFrame>(*fd));
  const auto& d = std::get<CanFdFrame>(*fd);
  EXPECT_EQ(d.id, 0x213u);
  EXPECT_EQ(d.flags, kCanFdBrs | kCanFdEsi);
  EXPECT_EQ(d.len, 1);
  EXPECT_EQ(d.data[0], 0x11);
  // Nine bytes are no CAN FD length: padded with zeros to twelve, as cansend pads them.
  auto nine = parse_cansend("213##0112233445566778899");
  ASSERT_TRUE(nine);
  const auto& n = std::get<CanFdFrame>(*nine);
  EXPECT_EQ(n.len, 12);
  EXPECT_EQ(n.data[8], 0x99);
  EXPECT_EQ(n.data[11], 0x00);
  EXPECT_EQ(std::get<CanFdFrame>(*parse_cansend("213##0")).len, 0);
}

TEST(Cansend, RefusesWhatCansendRefusesAndWhatItWouldChange) {
  struct Case {
    const char* text;
    const char* reason;   // a part of the message
  };
  const Case cases[] = {
      // cansend refuses these too ("Wrong CAN-frame format!")
      {"12345", "ID#DATA"},
      {"12#00", "3 hex digits"},
      {"1234#00", "3 hex digits"},
      {"12G#00", "not hexadecimal"},
      {"123#1", "odd number"},
      {"123#112", "odd number"},
      {"123#11..22", "two hex digits"},
      {"123#zz", "two hex digits"},
      {"123##", "flags"},
      {"123##G11", "flags"},
      // cansend would send these, changed
      {"FFF#00", "does not fit 11 bits"},
      {"800#00", "0x000"},
      {"20000123#00", "error-frame flag"},
      {"80000123#00", "does not fit 29 bits"},
      {"40000123#00", "remote-request"},
      {"123#112233445566778899", "first 8"},
      {"123#1122334455667788ZZ", "first 8"},
      {"123#R9", "ignore '9'"},
      {"123#R12", "length 1 and ignore '2'"},
      {"123#Rxyz", "ignore 'xyz'"},
  };
  for (const auto& c : cases) {
    auto r = parse_cansend(c.text);
    ASSERT_FALSE(r) << c.text;
    EXPECT_NE(r.error().find(c.reason), std::string::npos) << c.text << ": " << r.error();
    EXPECT_NE(r.error().find(c.text), std::string::npos) << "the message names the input: " << r.error();
  }
  std::string long_fd = "123##0";
  for (int i = 0; i < 65; ++i) long_fd += "AA";
  auto r = parse_cansend(long_fd);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("first 64"), std::string::npos) << r.error();
}

}  // namespace
}  // namespace pd::fw
