#pragma once
// The link between the two sites over a real network: ZeroMQ over TCP, CURVE-encrypted and
// authenticated on every socket.
//   - The remote site binds a ROUTER and accepts only the operator keys listed in its
//     configuration (a ZAP handler); anyone else never completes the handshake, so nothing
//     they send reaches the site. The operator site connects a DEALER and reconnects by itself.
//   - Set-up: on every (re)connection the operator says Hello in its schema version; the
//     remote accepts, or refuses naming both versions. The Hello and its reply are also handed
//     to the sites (a reconnected console needs a fresh model).
//   - Clocks: the operator end exchanges time stamps with the remote end and keeps the
//     minimum-delay estimate of the offset (ClockSync), so a frame's age is known.
//   - Congestion: bounded queues both ways; old video frames are dropped first, never
//     commands or model updates. Every drop is counted.
//   - Order: each envelope carries (session, sequence); duplicates are dropped, and late and
//     missing ones counted.
//   - Experiments: added delay, jitter and loss on the sending side, in the application.
// One I/O thread per end owns the sockets; send() and receive() only touch queues, so a
// site never waits on the network.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <expected>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "core/link/clock_sync.h"
#include "core/link/codec.h"
#include "core/link/curve_keys.h"
#include "core/link/transport.h"
#include "drivers/clock.h"

namespace pd::link {

enum class LinkRole { Remote, Operator };

enum class LinkState {
  Connecting,    // no connection yet (operator), or no operator yet (remote)
  Handshaking,   // connected, Hello sent, no reply yet (operator)
  Up,
  Lost,          // was up; the connection dropped or went silent. Reconnection is automatic.
  Refused,       // the other side refused us (schema version, key): it will not get better
};
std::string_view link_state_name(LinkState s);

struct Impairment {
  Duration delay{};
  Duration jitter{};    // extra delay drawn uniformly from [0, jitter]; order is kept (TCP)
  double loss = 0.0;    // probability that a message is lost (never the handshake)
  uint64_t seed = 1;
};

struct NetworkConfig {
  std::string endpoint;                        // remote: where to bind; operator: where to connect
  CurveKeyPair keys;                           // this site's
  std::string server_public_key;               // operator: the remote's public key
  std::vector<std::string> allowed_operators;  // remote: the operator public keys it accepts
  std::string program = "pd";                  // named in the Hello and its reply
  uint32_t schema_version = kSchemaVersion;    // what this end speaks (tests speak another)
  Impairment impairment;
  int64_t max_message_bytes = 8 << 20;         // the socket drops a connection that sends more
  size_t send_queue_bytes = 32 << 20;          // beyond this, old video frames are dropped
  size_t max_queued_video = 4;                 // frames waiting to go; older ones are dropped
  size_t receive_queue_bytes = 64 << 20;
  Duration peer_timeout = std::chrono::milliseconds(1500);   // nothing heard for this long: lost
  Duration time_sync_period = std::chrono::milliseconds(200);
  Duration heartbeat = std::chrono::milliseconds(250);       // ZMTP pings; 4 unanswered drop the connection
};

struct LinkCounters {
  uint64_t sent = 0, received = 0;                  // envelopes
  uint64_t bytes_sent = 0, bytes_received = 0;
  uint64_t dropped_video = 0;    // old frames dropped: congestion, or nobody to send them to
  uint64_t dropped_no_peer = 0;  // remote: other messages sent while no operator was there
  uint64_t dropped_loss = 0;     // the impairment's
  uint64_t overflow = 0;         // a command or model update refused: the queue was full of them
  uint64_t dropped_stale = 0;    // commands, arm states queued when the peer was lost (or a new console came)
  uint64_t refused_second_operator = 0;   // remote: a console said Hello while another was in control;
                                          // operator: times we were told to wait for another console
  uint64_t io_errors = 0;        // unexpected ZeroMQ errors in the I/O thread (see last_io_error)
  uint64_t malformed = 0;        // did not parse as an envelope, or bad framing
  uint64_t incompatible = 0;     // another schema version (not a Hello)
  uint64_t duplicates = 0;       // a (session, sequence) already received
  uint64_t late = 0;             // older than one already received, not seen before
  uint64_t gaps = 0;             // sequence numbers skipped: lost on the way
  uint64_t auth_denied = 0;      // remote: keys the ZAP handler refused; operator: times we were refused
  uint64_t not_hello = 0;        // remote: messages from a connection that has not said Hello
  uint64_t connects = 0, disconnects = 0;
  uint64_t time_samples = 0;
};

struct LinkStatus {
  LinkState state = LinkState::Connecting;
  std::string error;                    // why it is Lost or Refused
  std::optional<ClockEstimate> clock;   // operator end: the remote's clock against ours
  LinkCounters counters;
  TimePoint last_heard{};               // this site's clock
  std::string peer_program;
  std::string last_refusal;             // remote: the last peer refused, and why
  std::string last_io_error;
};

class ZmqLink final : public Transport {
 public:
  // Binds or connects at once (a bind that fails is an error here, not later).
  static std::expected<std::unique_ptr<ZmqLink>, std::string> open(LinkRole role, NetworkConfig config,
                                                                    const Clock& clock);
  ~ZmqLink() override;
  ZmqLink(const ZmqLink&) = delete;
  ZmqLink& operator=(const ZmqLink&) = delete;

  // Thread-safe. Stamps the envelope (schema, session, sequence, send time).
  void send(msg::Envelope envelope) override;
  std::vector<msg::Envelope> receive() override;
  // Blocks until there is something to receive, or the timeout.
  bool wait(Duration timeout);
  bool peer_present() const override;
  std::optional<int64_t> peer_to_local_ns(int64_t peer_ns) const override;
  uint64_t link_epoch() const override;
  LinkStatus status() const;
  // The endpoint bound (with the port the system chose for "tcp://127.0.0.1:*").
  const std::string& endpoint() const { return endpoint_; }

 private:
  struct Sockets;
  struct Outgoing {
    TimePoint release;      // steady clock: when the impairment lets it go
    std::string bytes;
    bool video = false;
    bool control = false;     // commands, arm states, clock exchanges: stale once the peer is lost
    bool handshake = false;
    std::string to;         // remote: a routing id, when not the operator's (a refusal)
  };
  ZmqLink(LinkRole role, NetworkConfig config, const Clock& clock);
  // With m_ held.
  // `body`: the envelope already serialized without its header (see send()).
  void enqueue_locked(msg::Envelope e, std::string to = {}, const std::string* body = nullptr);
  void send_hello_locked();
  void run();
  void turn();
  void flush_outgoing();
  void on_message(std::string_view from, int fd, msg::Envelope e, size_t bytes, TimePoint arrival);
  void on_monitor_event(uint16_t event, uint32_t value);
  void on_zap_request();
  void deliver(msg::Envelope e, size_t bytes);
  void lose_peer(std::string why, bool connection_dropped);

  const LinkRole role_;
  const NetworkConfig config_;
  const Clock& clock_;
  const uint64_t session_;
  std::string endpoint_;
  std::unique_ptr<Sockets> sockets_;
  int wake_fd_ = -1;
  std::atomic<bool> stop_{false};
  std::thread thread_;

  mutable std::mutex m_;
  std::condition_variable arrived_;
  std::deque<Outgoing> outbox_;
  size_t outbox_bytes_ = 0;
  TimePoint last_release_{};
  std::deque<std::pair<msg::Envelope, size_t>> inbox_;
  size_t inbox_bytes_ = 0;
  uint64_t sequence_ = 0;
  std::mt19937_64 rng_;
  LinkStatus status_;
  ClockSync clock_sync_;
  std::optional<ClockEstimate> clock_estimate_;
  bool socket_full_ = false;
  uint64_t epoch_ = 0;                  // times the state became Up            // the last flush stopped because the socket would not take more
  // The peer: its session and the order of what it sent.
  uint64_t peer_session_ = 0;
  uint64_t peer_sequence_ = 0;
  uint64_t seen_window_ = 0;            // bit i: peer_sequence_ - i was received
  std::string peer_id_;                 // remote: the operator's routing id
  std::string peer_key_, last_admitted_key_;   // remote: its public key (for messages)
  int peer_fd_ = -1;
  bool connected_ = false;               // operator: a connection is up (the monitor says)
  bool lost_connection_ = false;         // lost because the connection dropped, not by silence
  TimePoint next_hello_{};
  TimePoint next_time_request_{};
  uint64_t time_request_id_ = 0;
};

}  // namespace pd::link
