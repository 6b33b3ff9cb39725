#include <gtest/gtest.h>

#include <fmt/format.h>

#include "core/link/codec.h"
#include "core/link/sim_link.h"

namespace pd::link {
namespace {

msg::Envelope command(uint64_t seq, double x) {
  msg::Envelope e;
  e.mutable_command()->set_sequence(seq);
  *e.mutable_command()->mutable_desired_camera() = to_msg(geo::make_pose(geo::Mat3::Identity(), {x, 0, 0}));
  return e;
}

TEST(Codec, RoundTripsAndRefusesOtherSchemasAndGarbage) {
  msg::Envelope e = command(7, 0.25);
  e.set_schema_version(kSchemaVersion);
  auto d = decode(encode(e));
  ASSERT_TRUE(d);
  EXPECT_EQ(d->command().sequence(), 7u);
  e.set_schema_version(kSchemaVersion + 1);
  auto other = decode(encode(e));
  ASSERT_FALSE(other);
  EXPECT_NE(other.error().find(fmt::format("schema version {}", kSchemaVersion + 1)), std::string::npos);
  EXPECT_FALSE(decode(std::string("\xff\xff\xff\xff\x0f garbage", 13)));
}

// The network link serializes a body before taking its lock and appends the header after:
// the two parse as one envelope, the header's fields winning over any the body had.
TEST(Codec, ABodyAndAHeaderSerializedApartParseAsOneEnvelope) {
  msg::Envelope body = command(7, 0.25);
  body.set_sequence(999);   // a stale header field in the body: the appended header wins
  msg::Envelope header;
  header.set_schema_version(kSchemaVersion);
  header.set_session(42);
  header.set_sequence(5);
  header.set_send_time_ns(123);
  auto d = decode(encode(body) + encode(header));
  ASSERT_TRUE(d) << d.error();
  EXPECT_EQ(d->command().sequence(), 7u);
  EXPECT_EQ(d->sequence(), 5u);
  EXPECT_EQ(d->session(), 42u);
  EXPECT_EQ(d->send_time_ns(), 123);
  EXPECT_EQ(d->command().desired_camera().SerializeAsString(), body.command().desired_camera().SerializeAsString());
}

TEST(Codec, FieldsFromANewerReleaseAreSkipped) {
  msg::Envelope e = command(9, 0.5);
  e.set_schema_version(kSchemaVersion);
  // What a newer sender adds: an unknown top-level field (number 99, varint 1234) and an unknown
  // field inside the command (number 50, a length-delimited "xyz").
  std::string bytes = encode(e);
  bytes += std::string("\x98\x06\xd2\x09", 4);
  msg::Envelope inner = command(9, 0.5);
  std::string cmd;
  inner.command().SerializeToString(&cmd);
  cmd += std::string("\x92\x03\x03xyz", 6);
  msg::Envelope outer;
  outer.set_schema_version(kSchemaVersion);
  std::string with_inner = encode(outer);
  with_inner += '\x52';   // field 10 (command), length-delimited
  with_inner += static_cast<char>(cmd.size());
  with_inner += cmd;
  for (const auto& b : {bytes, with_inner}) {
    auto d = decode(b);
    ASSERT_TRUE(d) << d.error();
    ASSERT_TRUE(d->has_command());
    EXPECT_EQ(d->command().sequence(), 9u);
    EXPECT_DOUBLE_EQ(from_msg(d->command().desired_camera()).translation().x(), 0.5);
  }
}

TEST(Codec, PoseAndIntrinsicsConversionsAreLossless) {
  const geo::Pose p = geo::look_at({0.1, 0.2, 0.8}, {0, 0, 0}, {0, -1, 0});
  EXPECT_TRUE(from_msg(to_msg(p)).isApprox(p, 1e-12));
  const auto c = geo::CameraIntrinsics::elbow_camera(640, 480);
  const auto back = from_msg(to_msg(c));
  EXPECT_EQ(back.width, 640);
  EXPECT_DOUBLE_EQ(back.k1, c.k1);
  EXPECT_DOUBLE_EQ(back.cx, c.cx);
  const TimePoint t = TimePoint{} + std::chrono::nanoseconds(123456789012);
  EXPECT_EQ(from_ns(to_ns(t)), t);
}

TEST(SimChannel, DeliversAfterTheLatencyInOrderAndStamped) {
  SimClock clock;
  SimChannel ch(clock, {std::chrono::milliseconds(150), std::chrono::milliseconds(0), 0.0}, 1);
  const TimePoint sent = clock.now();
  ch.send(command(1, 0.1));
  clock.advance_to(sent + std::chrono::milliseconds(10));
  ch.send(command(2, 0.2));
  clock.advance_to(sent + std::chrono::milliseconds(149));
  EXPECT_TRUE(ch.receive().empty());
  clock.advance_to(sent + std::chrono::milliseconds(150));
  auto first = ch.receive();
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].command().sequence(), 1u);
  EXPECT_EQ(from_ns(first[0].send_time_ns()), sent);
  clock.advance_to(sent + std::chrono::milliseconds(200));
  auto second = ch.receive();
  ASSERT_EQ(second.size(), 1u);
  EXPECT_EQ(second[0].command().sequence(), 2u);
}

TEST(SimChannel, JitterDelaysWithinItsBoundNeverReordersAndLossIsCounted) {
  SimClock clock;
  SimChannel ch(clock, {std::chrono::milliseconds(100), std::chrono::milliseconds(50), 0.3}, 42);
  const TimePoint start = clock.now();
  std::vector<msg::Envelope> got;
  std::vector<Duration> ages;
  uint64_t last_seq = 0;
  int late = 0;
  for (int ms = 1; ms <= 1400; ++ms) {
    clock.advance_to(start + std::chrono::milliseconds(ms));
    if (ms <= 1000) ch.send(command(ms, 0));
    for (auto& e : ch.receive()) {
      const Duration age = clock.now() - from_ns(e.send_time_ns());
      // At least the latency; at most latency + jitter, except where an earlier, later-drawn
      // message holds it back (in-order delivery).
      EXPECT_GE(age, std::chrono::milliseconds(100));
      EXPECT_LE(age, std::chrono::milliseconds(151));
      if (age > std::chrono::milliseconds(110)) ++late;
      EXPECT_GT(e.command().sequence(), last_seq);
      last_seq = e.command().sequence();
      got.push_back(std::move(e));
    }
  }
  EXPECT_EQ(got.size() + ch.counters().lost, 1000u);
  EXPECT_GT(ch.counters().lost, 200u);
  EXPECT_LT(ch.counters().lost, 400u);
  EXPECT_GT(late, 100);   // the jitter is there
}

TEST(SimLink, EndsAreCrossed) {
  SimClock clock;
  SimLink link(clock, {0.3, 0.5, 0.0, 0.0}, 3);
  const TimePoint t0 = clock.now();
  link.operator_end().send(command(5, 0));
  clock.advance_to(t0 + std::chrono::milliseconds(150));
  EXPECT_TRUE(link.operator_end().receive().empty());
  auto at_remote = link.remote_end().receive();
  ASSERT_EQ(at_remote.size(), 1u);
  EXPECT_EQ(at_remote[0].command().sequence(), 5u);
}

}  // namespace
}  // namespace pd::link
