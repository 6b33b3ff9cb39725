// The network link on loopback: CURVE and the ZAP allow-list, the version handshake, order,
// clock offset, congestion and an outage through a proxy that can be cut.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include <fmt/format.h>
#include <zmq.hpp>

#include "core/link/clock_sync.h"
#include "core/link/curve_keys.h"
#include "core/link/frame_codec.h"
#include "core/link/zmq_link.h"
#include "tests/support/tcp_proxy.h"

namespace pd::link {
namespace {

using namespace std::chrono_literals;

bool eventually(const std::function<bool()>& done, Duration timeout = 5s) {
  const auto end = Clock_t::now() + timeout;
  while (Clock_t::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(2ms);
  }
  return done();
}

msg::Envelope command(uint64_t seq) {
  msg::Envelope e;
  e.mutable_command()->set_sequence(seq);
  e.mutable_command()->mutable_desired_camera()->set_qw(1);
  return e;
}

msg::Envelope frame(uint32_t seq, size_t bytes) {
  msg::Envelope e;
  e.mutable_frame()->set_sequence(seq);
  e.mutable_frame()->set_data(std::string(bytes, static_cast<char>(seq)));
  return e;
}

msg::Envelope arm_state(uint64_t n) {
  msg::Envelope e;
  e.mutable_arm_state()->set_last_command_sequence(n);
  return e;
}

uint16_t port_of(const std::string& endpoint) {
  return static_cast<uint16_t>(std::stoi(endpoint.substr(endpoint.rfind(':') + 1)));
}

struct Pair {
  CurveKeyPair remote_keys = *generate_keypair();
  CurveKeyPair operator_keys = *generate_keypair();
  SteadyClock clock;

  NetworkConfig remote_config() const {
    NetworkConfig c;
    c.endpoint = "tcp://127.0.0.1:*";
    c.keys = remote_keys;
    c.allowed_operators = {operator_keys.public_key};
    c.program = "test-remote";
    return c;
  }
  NetworkConfig operator_config(const std::string& endpoint) const {
    NetworkConfig c;
    c.endpoint = endpoint;
    c.keys = operator_keys;
    c.server_public_key = remote_keys.public_key;
    c.program = "test-console";
    return c;
  }
};

std::vector<msg::Envelope> collect(ZmqLink& link, const std::function<bool(const std::vector<msg::Envelope>&)>& enough,
                                   Duration timeout = 5s) {
  std::vector<msg::Envelope> all;
  eventually([&] {
    for (auto& e : link.receive()) all.push_back(std::move(e));
    return enough(all);
  }, timeout);
  return all;
}

size_t count_if(const std::vector<msg::Envelope>& v, bool (msg::Envelope::*has)() const) {
  return static_cast<size_t>(std::count_if(v.begin(), v.end(), [&](const auto& e) { return (e.*has)(); }));
}

TEST(ClockSync, TakesTheExchangeWithTheSmallestRoundTrip) {
  ClockSync sync;
  const int64_t offset = 2'500'000'000;   // the peer's clock is 2.5 s ahead
  // Symmetric 1 ms each way; then exchanges that queued 40 ms on the way back only.
  sync.add({0, 1'000'000 + offset, 1'100'000 + offset, 2'100'000});
  for (int i = 1; i < 20; ++i) {
    const int64_t t1 = i * 100'000'000;
    sync.add({t1, t1 + 1'000'000 + offset, t1 + 1'100'000 + offset, t1 + 42'100'000});
  }
  const auto e = sync.estimate();
  ASSERT_TRUE(e);
  EXPECT_EQ(e->offset_ns, offset);
  EXPECT_EQ(e->rtt_min_ns, 2'000'000);
  EXPECT_EQ(e->offset_bound_ns, 1'000'000);
  EXPECT_EQ(e->rtt_ns, 42'000'000);   // the median: what messages usually see
  EXPECT_EQ(*sync.to_local_ns(offset + 5), 5);
  // A reply before its request is not an exchange.
  EXPECT_FALSE(sync.add({100, 0, 0, 50}));
  EXPECT_EQ(sync.refused(), 1u);
}

TEST(ClockSync, ForgetsExchangesOutsideItsWindow) {
  ClockSync sync(1'000'000'000);
  sync.add({0, 10, 10, 20});   // a 20 ns round trip, offset 0
  sync.add({5'000'000'000, 5'000'000'000 + 7'000'000 + 300, 5'000'000'000 + 7'000'000 + 300, 5'000'000'000 + 14'000'000});
  const auto e = sync.estimate();
  ASSERT_TRUE(e);
  EXPECT_EQ(e->samples, 1u);
  EXPECT_EQ(e->offset_ns, 300);
}

TEST(CurveKeys, WriteReadAndRefuseDamagedFiles) {
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("pd-keys-{}", ::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto k = generate_keypair();
  ASSERT_TRUE(k);
  const std::string base = (dir / "operator").string();
  ASSERT_TRUE(write_keypair(base, *k, false));
  struct stat st{};
  ASSERT_EQ(::stat((base + ".key").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u) << "the secret key must be the owner's only";
  const auto back = read_keypair(base + ".key");
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->public_key, k->public_key);
  EXPECT_EQ(back->secret_key, k->secret_key);
  const auto pub = read_public_keys(base + ".pub");
  ASSERT_TRUE(pub) << pub.error();
  EXPECT_EQ(*pub, std::vector<std::string>{k->public_key});
  // Never over a key that exists.
  const auto again = write_keypair(base, *generate_keypair(), false);
  ASSERT_FALSE(again);
  EXPECT_NE(again.error().find("exists"), std::string::npos);
  // A list: bare keys with labels and comments.
  const auto k2 = *generate_keypair();
  { std::ofstream(dir / "allowed") << "# operators\n" << k->public_key << "  bench-console\n\n" << k2.public_key << "\n"; }
  EXPECT_EQ(read_public_keys((dir / "allowed").string())->size(), 2u);
  // A damaged key names the file and line.
  { std::ofstream(dir / "bad") << k->public_key << "\n" << k2.public_key.substr(0, 39) << "\n"; }
  const auto bad = read_public_keys((dir / "bad").string());
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("bad:2"), std::string::npos) << bad.error();
  // A secret key that is not the public key's.
  { std::ofstream(dir / "mixed.key") << "public-key = " << k2.public_key << "\nsecret-key = " << k->secret_key << "\n"; }
  // Readable by others: refused, saying how to fix it.
  const auto open_key = read_keypair((dir / "mixed.key").string());
  ASSERT_FALSE(open_key);
  EXPECT_NE(open_key.error().find("chmod 600"), std::string::npos) << open_key.error();
  std::filesystem::permissions(dir / "mixed.key", std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  const auto mixed = read_keypair((dir / "mixed.key").string());
  ASSERT_FALSE(mixed);
  EXPECT_NE(mixed.error().find("not the secret-key's"), std::string::npos) << mixed.error();
  EXPECT_FALSE(read_keypair(base + ".pub"));
  std::filesystem::remove_all(dir);
}

TEST(FrameCodec, JpegRoundTripsAndDamageIsRefused) {
  const int w = 64, h = 48;
  std::vector<uint8_t> rgb(w * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) rgb[(y * w + x) * 3 + c] = static_cast<uint8_t>(x * 3 + y * 2 + c * 40);
  msg::CameraFrame f;
  f.set_sequence(9);
  f.mutable_intrinsics()->set_width(w);
  f.mutable_intrinsics()->set_height(h);
  ASSERT_TRUE(set_frame_pixels(f, rgb, w, h, 95));
  EXPECT_EQ(f.encoding(), msg::CameraFrame::JPEG);
  EXPECT_LT(f.data().size(), rgb.size());
  std::vector<uint8_t> back;
  ASSERT_TRUE(frame_pixels(f, back));
  ASSERT_EQ(back.size(), rgb.size());
  double err = 0;
  for (size_t i = 0; i < rgb.size(); ++i) err += std::abs(int(back[i]) - int(rgb[i]));
  EXPECT_LT(err / rgb.size(), 6.0);   // 4:2:0 chroma on a colour ramp
  // Another size than the intrinsics say; truncated; raw of the wrong length; no encoding.
  f.mutable_intrinsics()->set_width(32);
  EXPECT_NE(frame_pixels(f, back).error().find("the JPEG is 64x48"), std::string::npos);
  f.mutable_intrinsics()->set_width(w);
  f.set_data(f.data().substr(0, f.data().size() / 2));
  EXPECT_FALSE(frame_pixels(f, back));
  ASSERT_TRUE(set_frame_pixels(f, rgb, w, h, 0));
  f.set_data(f.data().substr(1));
  EXPECT_NE(frame_pixels(f, back).error().find("bytes for 64x48 RGB"), std::string::npos);
  f.set_encoding(static_cast<msg::CameraFrame::Encoding>(7));
  EXPECT_FALSE(frame_pixels(f, back));
}

TEST(ZmqLink, HandshakesAndCarriesBothWays) {
  Pair p;
  auto remote = ZmqLink::open(LinkRole::Remote, p.remote_config(), p.clock);
  ASSERT_TRUE(remote) << remote.error();
  auto op = ZmqLink::open(LinkRole::Operator, p.operator_config((*remote)->endpoint()), p.clock);
  ASSERT_TRUE(op) << op.error();
  ASSERT_TRUE(eventually([&] { return (*op)->peer_present() && (*remote)->peer_present(); }));
  for (uint64_t i = 1; i <= 5; ++i) (*op)->send(command(i));
  const auto at_remote = collect(**remote, [](const auto& v) { return count_if(v, &msg::Envelope::has_command) == 5; });
  ASSERT_EQ(count_if(at_remote, &msg::Envelope::has_hello), 1u) << "the site hears of the new console";
  ASSERT_EQ(count_if(at_remote, &msg::Envelope::has_command), 5u);
  uint64_t expect = 1;
  for (const auto& e : at_remote) {
    if (e.has_command()) {
      EXPECT_EQ(e.command().sequence(), expect++);
    }
  }
  (*remote)->send(arm_state(5));
  const auto at_op = collect(**op, [](const auto& v) { return count_if(v, &msg::Envelope::has_arm_state) == 1; });
  EXPECT_EQ(count_if(at_op, &msg::Envelope::has_arm_state), 1u);
  EXPECT_EQ(count_if(at_op, &msg::Envelope::has_hello_reply), 1u);
  const auto s = (*op)->status();
  EXPECT_EQ(s.state, LinkState::Up);
  EXPECT_EQ(s.peer_program, "test-remote");
  EXPECT_EQ((*remote)->status().peer_program, "test-console");
  EXPECT_EQ(s.counters.malformed + s.counters.duplicates, 0u);
}

TEST(ZmqLink, AnotherSchemaVersionIsRefusedNamingBoth) {
  Pair p;
  auto remote = ZmqLink::open(LinkRole::Remote, p.remote_config(), p.clock);
  ASSERT_TRUE(remote) << remote.error();
  auto oc = p.operator_config((*remote)->endpoint());
  oc.schema_version = kSchemaVersion + 1;
  auto op = ZmqLink::open(LinkRole::Operator, oc, p.clock);
  ASSERT_TRUE(op) << op.error();
  ASSERT_TRUE(eventually([&] { return (*op)->status().state == LinkState::Refused; }));
  const std::string why = (*op)->status().error;
  EXPECT_NE(why.find(fmt::format("version {}", kSchemaVersion)), std::string::npos) << why;
  EXPECT_NE(why.find(fmt::format("version {}", kSchemaVersion + 1)), std::string::npos) << why;
  for (uint64_t i = 1; i <= 3; ++i) (*op)->send(command(i));
  std::this_thread::sleep_for(200ms);
  EXPECT_TRUE((*remote)->receive().empty()) << "nothing from a refused console reaches the site";
  EXPECT_FALSE((*remote)->peer_present());
  EXPECT_GE((*remote)->status().counters.incompatible, 1u);
}

TEST(ZmqLink, AnUnlistedKeyGetsNothingThroughAndIsTold) {
  Pair p;
  auto remote = ZmqLink::open(LinkRole::Remote, p.remote_config(), p.clock);
  ASSERT_TRUE(remote) << remote.error();
  auto oc = p.operator_config((*remote)->endpoint());
  oc.keys = *generate_keypair();   // a valid key, but not listed
  auto op = ZmqLink::open(LinkRole::Operator, oc, p.clock);
  ASSERT_TRUE(op) << op.error();
  for (uint64_t i = 1; i <= 3; ++i) (*op)->send(command(i));
  ASSERT_TRUE(eventually([&] { return (*remote)->status().counters.auth_denied >= 1; }));
  ASSERT_TRUE(eventually([&] { return (*op)->status().state == LinkState::Refused; }));
  EXPECT_NE((*op)->status().error.find("refused this console's key"), std::string::npos) << (*op)->status().error;
  EXPECT_NE((*remote)->status().last_refusal.find(oc.keys.public_key), std::string::npos);
  std::this_thread::sleep_for(200ms);
  EXPECT_TRUE((*remote)->receive().empty());
  EXPECT_FALSE((*remote)->peer_present());
}

TEST(ZmqLink, APlainTextPeerGetsNothingThrough) {
  Pair p;
  auto remote = ZmqLink::open(LinkRole::Remote, p.remote_config(), p.clock);
  ASSERT_TRUE(remote) << remote.error();
  zmq::context_t ctx;
  zmq::socket_t plain(ctx, zmq::socket_type::dealer);
  plain.set(zmq::sockopt::linger, 0);
  plain.connect((*remote)->endpoint());
  msg::Envelope hello;
  hello.set_schema_version(kSchemaVersion);
  hello.set_session(1);
  hello.set_sequence(1);
  hello.mutable_hello()->set_program("intruder");
  (void)plain.send(zmq::buffer(encode(hello)), zmq::send_flags::dontwait);
  (void)plain.send(zmq::buffer(encode(command(2))), zmq::send_flags::dontwait);
  std::this_thread::sleep_for(300ms);
  EXPECT_TRUE((*remote)->receive().empty());
  EXPECT_FALSE((*remote)->peer_present());
}

TEST(ZmqLink, ASecondConsoleWaitsWhileOneIsInControlAndTakesOverWhenItGoes) {
  Pair p;
  auto remote = ZmqLink::open(LinkRole::Remote, p.remote_config(), p.clock);
  ASSERT_TRUE(remote) << remote.error();
  auto first = ZmqLink::open(LinkRole::Operator, p.operator_config((*remote)->endpoint()), p.clock);
  ASSERT_TRUE(first) << first.error();
  ASSERT_TRUE(eventually([&] { return (*first)->peer_present(); }));
  // The same key on a second console (a copied key file, a forgotten process).
  auto oc = p.operator_config((*remote)->endpoint());
  oc.peer_timeout = 300ms;   // asks again sooner
  auto second = ZmqLink::open(LinkRole::Operator, oc, p.clock);
  ASSERT_TRUE(second) << second.error();
  ASSERT_TRUE(eventually([&] { return (*second)->status().counters.refused_second_operator >= 1; }));
  EXPECT_NE((*second)->status().state, LinkState::Up);
  EXPECT_NE((*second)->status().state, LinkState::Refused) << "told to wait, not refused for good";
  EXPECT_NE((*second)->status().error.find("another console"), std::string::npos) << (*second)->status().error;
  EXPECT_NE((*second)->status().error.find(p.operator_keys.public_key), std::string::npos) << "names the key in control";
  (*second)->send(command(1));
  (*first)->send(command(1));
  const auto got = collect(**remote, [](const auto& v) { return count_if(v, &msg::Envelope::has_command) >= 1; });
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(count_if(got, &msg::Envelope::has_command) + count_if((*remote)->receive(), &msg::Envelope::has_command), 1u);
  EXPECT_TRUE((*first)->peer_present()) << "the console in control keeps it";
  EXPECT_GE((*remote)->status().counters.refused_second_operator, 1u);
  const uint64_t epoch = (*remote)->link_epoch();
  first->reset();   // the first console goes
  ASSERT_TRUE(eventually([&] { return (*second)->peer_present(); }, 5s)) << (*second)->status().error;
  EXPECT_GT((*remote)->link_epoch(), epoch) << "a new epoch: what the old console knew is stale";
}

TEST(ZmqLink, DuplicatesAreDroppedAndLateAndMissingOnesCounted) {
  Pair p;
  auto remote = ZmqLink::open(LinkRole::Remote, p.remote_config(), p.clock);
  ASSERT_TRUE(remote) << remote.error();
  // A console that speaks the protocol by hand, to replay and reorder what it sends.
  zmq::context_t ctx;
  zmq::socket_t raw(ctx, zmq::socket_type::dealer);
  raw.set(zmq::sockopt::linger, 0);
  raw.set(zmq::sockopt::curve_serverkey, p.remote_keys.public_key);
  raw.set(zmq::sockopt::curve_publickey, p.operator_keys.public_key);
  raw.set(zmq::sockopt::curve_secretkey, p.operator_keys.secret_key);
  raw.connect((*remote)->endpoint());
  auto stamped = [](msg::Envelope e, uint64_t seq) {
    e.set_schema_version(kSchemaVersion);
    e.set_session(77);
    e.set_sequence(seq);
    return encode(e);
  };
  msg::Envelope hello;
  hello.mutable_hello()->set_program("replayer");
  ASSERT_TRUE(raw.send(zmq::buffer(stamped(hello, 1))));
  for (uint64_t seq : {2, 2, 4, 3, 4}) ASSERT_TRUE(raw.send(zmq::buffer(stamped(command(seq), seq))));
  ASSERT_TRUE(raw.send(zmq::buffer(std::string("\xff\xff\xff garbage"))));
  const auto got = collect(**remote, [](const auto& v) { return count_if(v, &msg::Envelope::has_command) >= 3; });
  std::vector<uint64_t> seqs;
  for (const auto& e : got)
    if (e.has_command()) seqs.push_back(e.command().sequence());
  EXPECT_EQ(seqs, (std::vector<uint64_t>{2, 4, 3}));
  ASSERT_TRUE(eventually([&] { return (*remote)->status().counters.malformed == 1; }));
  const auto c = (*remote)->status().counters;
  EXPECT_EQ(c.duplicates, 2u);
  EXPECT_EQ(c.late, 1u);
  EXPECT_EQ(c.gaps, 1u);
}

TEST(ZmqLink, EstimatesAClockOffsetWithinAMillisecond) {
  Pair p;
  OffsetClock remote_clock(2500ms);   // the remote's clock reads 2.5 s ahead
  auto remote = ZmqLink::open(LinkRole::Remote, p.remote_config(), remote_clock);
  ASSERT_TRUE(remote) << remote.error();
  auto oc = p.operator_config((*remote)->endpoint());
  oc.time_sync_period = 20ms;
  auto op = ZmqLink::open(LinkRole::Operator, oc, p.clock);
  ASSERT_TRUE(op) << op.error();
  ASSERT_TRUE(eventually([&] {
    const auto s = (*op)->status();
    return s.clock && s.clock->samples >= 20;
  }));
  const auto c = *(*op)->status().clock;
  EXPECT_NEAR(c.offset_ns / 1e6, 2500.0, 1.0);
  EXPECT_LT(c.offset_bound_ns, 1'000'000) << "loopback: a round trip well under 2 ms";
  const int64_t remote_now = to_ns(remote_clock.now());
  EXPECT_NEAR(static_cast<double>(*(*op)->peer_to_local_ns(remote_now) - to_ns(p.clock.now())) / 1e6, 0.0, 1.0);
}

TEST(ZmqLink, AddedDelayShowsInTheRoundTrip) {
  Pair p;
  auto rc = p.remote_config();
  rc.impairment.delay = 60ms;
  auto remote = ZmqLink::open(LinkRole::Remote, rc, p.clock);
  ASSERT_TRUE(remote) << remote.error();
  auto oc = p.operator_config((*remote)->endpoint());
  oc.impairment.delay = 40ms;
  oc.time_sync_period = 50ms;
  auto op = ZmqLink::open(LinkRole::Operator, oc, p.clock);
  ASSERT_TRUE(op) << op.error();
  ASSERT_TRUE(eventually([&] {
    const auto s = (*op)->status();
    return s.clock && s.clock->samples >= 5;
  }));
  const auto c = *(*op)->status().clock;
  EXPECT_NEAR(c.rtt_ns / 1e6, 100.0, 15.0);
  // 40 ms up, 60 ms down: the estimate is off by half the difference, within the bound it reports.
  EXPECT_NEAR(c.offset_ns / 1e6, -10.0, 3.0);
  EXPECT_GE(c.offset_bound_ns / 1e6, 49.0);
  const auto sent = Clock_t::now();
  (*op)->send(command(100));
  ASSERT_TRUE(eventually([&] {
    for (const auto& e : (*remote)->receive())
      if (e.has_command()) return true;
    return false;
  }));
  EXPECT_GE(Clock_t::now() - sent, 40ms);
}

TEST(ZmqLink, UnderCongestionOldVideoGoesFirstAndNothingElse) {
  Pair p;
  auto rc = p.remote_config();
  rc.impairment.delay = 500ms;           // everything waits in the queue: a slow link
  rc.send_queue_bytes = 8 * 40'000;      // room for 8 frames
  auto remote = ZmqLink::open(LinkRole::Remote, rc, p.clock);
  ASSERT_TRUE(remote) << remote.error();
  auto op = ZmqLink::open(LinkRole::Operator, p.operator_config((*remote)->endpoint()), p.clock);
  ASSERT_TRUE(op) << op.error();
  ASSERT_TRUE(eventually([&] { return (*remote)->peer_present(); }));
  for (uint32_t i = 1; i <= 40; ++i) {
    (*remote)->send(frame(i, 38'000));
    if (i % 2 == 0) (*remote)->send(arm_state(i));
  }
  const auto got = collect(**op, [](const auto& v) { return count_if(v, &msg::Envelope::has_arm_state) >= 20; }, 5s);
  std::vector<uint32_t> frames;
  std::vector<uint64_t> states;
  for (const auto& e : got) {
    if (e.has_frame()) frames.push_back(e.frame().sequence());
    if (e.has_arm_state()) states.push_back(e.arm_state().last_command_sequence());
  }
  ASSERT_EQ(states.size(), 20u) << "every arm state arrives";
  for (size_t i = 0; i < states.size(); ++i) EXPECT_EQ(states[i], 2 * (i + 1));
  ASSERT_FALSE(frames.empty());
  EXPECT_LE(frames.size(), 8u);
  EXPECT_EQ(frames.back(), 40u) << "the newest frame survives";
  EXPECT_TRUE(std::is_sorted(frames.begin(), frames.end()));
  EXPECT_EQ((*remote)->status().counters.dropped_video, 40 - frames.size());
  EXPECT_EQ((*remote)->status().counters.overflow, 0u);
}

TEST(ZmqLink, AFiveSecondOutageIsNoticedAndBothEndsReconnectByThemselves) {
  Pair p;
  auto remote = ZmqLink::open(LinkRole::Remote, p.remote_config(), p.clock);
  ASSERT_TRUE(remote) << remote.error();
  test::TcpProxy proxy(port_of((*remote)->endpoint()));
  auto op = ZmqLink::open(LinkRole::Operator, p.operator_config(fmt::format("tcp://127.0.0.1:{}", proxy.port())),
                          p.clock);
  ASSERT_TRUE(op) << op.error();
  ASSERT_TRUE(eventually([&] { return (*op)->peer_present() && (*remote)->peer_present(); }));
  (void)(*remote)->receive();
  (void)(*op)->receive();

  proxy.cut();
  const auto cut_at = Clock_t::now();
  ASSERT_TRUE(eventually([&] { return !(*op)->peer_present() && !(*remote)->peer_present(); }, 3s));
  EXPECT_LT(Clock_t::now() - cut_at, 2s) << "both ends notice within the peer timeout";
  EXPECT_EQ((*op)->status().state, LinkState::Lost);
  // Commands given meanwhile are not kept for later: played back, they would move the arm on
  // what the operator did without video.
  for (uint64_t i = 1; i <= 10; ++i) (*op)->send(command(i));
  std::this_thread::sleep_until(cut_at + 5s);
  EXPECT_FALSE((*op)->peer_present());

  proxy.restore();
  ASSERT_TRUE(eventually([&] { return (*op)->peer_present() && (*remote)->peer_present(); }, 5s));
  (*op)->send(command(11));
  const auto got = collect(**remote, [](const auto& v) { return count_if(v, &msg::Envelope::has_command) >= 1; });
  ASSERT_EQ(count_if(got, &msg::Envelope::has_command), 1u);
  for (const auto& e : got) {
    if (e.has_command()) {
      EXPECT_EQ(e.command().sequence(), 11u);
    }
  }
  EXPECT_EQ((*op)->status().counters.dropped_stale, 10u);
  EXPECT_EQ(count_if(got, &msg::Envelope::has_hello), 1u) << "the site is told the console is back";
  EXPECT_EQ((*remote)->status().counters.duplicates, 0u);
  (*remote)->send(arm_state(1));
  const auto back = collect(**op, [](const auto& v) { return count_if(v, &msg::Envelope::has_arm_state) >= 1; });
  EXPECT_EQ(count_if(back, &msg::Envelope::has_hello_reply), 1u);
  EXPECT_GE((*op)->status().counters.disconnects, 1u);
}

}  // namespace
}  // namespace pd::link
