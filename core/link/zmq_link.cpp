#include "core/link/zmq_link.h"

#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <set>

#include <fmt/format.h>
#include <zmq.hpp>

namespace pd::link {
namespace {

constexpr const char* kZapEndpoint = "inproc://zeromq.zap.01";

int64_t steady_ms(Duration d) { return std::chrono::duration_cast<std::chrono::milliseconds>(d).count(); }

uint64_t random_session() {
  std::random_device rd;
  uint64_t s = 0;
  while (s == 0) s = (static_cast<uint64_t>(rd()) << 32) ^ rd();
  return s;
}

std::string printable(const std::string& s) {
  std::string out;
  for (char c : s.substr(0, 64)) out += (c >= 32 && c < 127) ? c : '?';
  return out;
}

std::string z85(const void* key32) {
  std::array<char, 41> out{};
  zmq_z85_encode(out.data(), static_cast<const uint8_t*>(key32), 32);
  return out.data();
}

}  // namespace

std::string_view link_state_name(LinkState s) {
  switch (s) {
    case LinkState::Connecting: return "connecting";
    case LinkState::Handshaking: return "handshaking";
    case LinkState::Up: return "up";
    case LinkState::Lost: return "lost";
    case LinkState::Refused: return "refused";
  }
  return "?";
}

struct ZmqLink::Sockets {
  zmq::context_t context{1};
  zmq::socket_t zap;       // remote: the ZAP handler, bound before the server socket
  zmq::socket_t main;
  zmq::socket_t monitor;
  std::set<std::string> allowed;
};

ZmqLink::ZmqLink(LinkRole role, NetworkConfig config, const Clock& clock)
    : role_(role),
      config_(std::move(config)),
      clock_(clock),
      session_(random_session()),
      rng_(config_.impairment.seed ^ session_) {}

std::expected<std::unique_ptr<ZmqLink>, std::string> ZmqLink::open(LinkRole role, NetworkConfig config,
                                                                   const Clock& clock) {
  if (!zmq_has("curve"))
    return std::unexpected(std::string("libzmq was built without CURVE, so the link cannot be secured: install a libzmq "
                                       "built with libsodium (Debian's libzmq5 is)"));
  if (!is_z85_key(config.keys.public_key) || !is_z85_key(config.keys.secret_key))
    return std::unexpected(std::string("the link needs this site's CURVE key pair (pd-diag keygen makes one)"));
  if (role == LinkRole::Operator && !is_z85_key(config.server_public_key))
    return std::unexpected(std::string("the operator end needs the remote's public key"));
  if (config.max_queued_video < 1) return std::unexpected(std::string("max_queued_video must be at least 1"));
  if (role == LinkRole::Remote && config.allowed_operators.empty())
    return std::unexpected(std::string("the remote end accepts no operator: list at least one public key"));
  for (const auto& k : config.allowed_operators)
    if (!is_z85_key(k)) return std::unexpected(fmt::format("allowed operator key '{}' is not a Z85 key", k));

  std::unique_ptr<ZmqLink> link(new ZmqLink(role, std::move(config), clock));
  const NetworkConfig& c = link->config_;
  auto s = std::make_unique<Sockets>();
  try {
    if (role == LinkRole::Remote) {
      // Without a handler bound, libzmq lets every CURVE client in.
      s->zap = zmq::socket_t(s->context, zmq::socket_type::rep);
      s->zap.bind(kZapEndpoint);
      s->allowed.insert(c.allowed_operators.begin(), c.allowed_operators.end());
      s->main = zmq::socket_t(s->context, zmq::socket_type::router);
      s->main.set(zmq::sockopt::curve_server, true);
      s->main.set(zmq::sockopt::zap_domain, "pd-link");
      s->main.set(zmq::sockopt::router_mandatory, true);   // an unreachable peer is an error, not silence
      s->main.set(zmq::sockopt::router_handover, true);    // a reconnecting console replaces its old connection
    } else {
      s->main = zmq::socket_t(s->context, zmq::socket_type::dealer);
      s->main.set(zmq::sockopt::curve_serverkey, c.server_public_key);
      s->main.set(zmq::sockopt::immediate, true);   // queue nothing on a connection that is not up
      // The same routing id on every reconnection: the remote keeps it as its operator.
      s->main.set(zmq::sockopt::routing_id, fmt::format("op-{:016x}", link->session_));
      s->main.set(zmq::sockopt::reconnect_ivl, 100);
      s->main.set(zmq::sockopt::reconnect_ivl_max, 1000);
    }
    s->main.set(zmq::sockopt::curve_publickey, c.keys.public_key);
    s->main.set(zmq::sockopt::curve_secretkey, c.keys.secret_key);
    s->main.set(zmq::sockopt::maxmsgsize, c.max_message_bytes);
    s->main.set(zmq::sockopt::linger, 0);
    s->main.set(zmq::sockopt::sndhwm, 64);
    s->main.set(zmq::sockopt::rcvhwm, 256);
    const int hb = static_cast<int>(steady_ms(c.heartbeat));
    s->main.set(zmq::sockopt::heartbeat_ivl, hb);
    s->main.set(zmq::sockopt::heartbeat_timeout, 4 * hb);
    s->main.set(zmq::sockopt::heartbeat_ttl, 4 * hb);
    const std::string monitor_endpoint = fmt::format("inproc://link-monitor-{:016x}", link->session_);
    if (zmq_socket_monitor(s->main.handle(), monitor_endpoint.c_str(),
                           ZMQ_EVENT_HANDSHAKE_SUCCEEDED | ZMQ_EVENT_DISCONNECTED | ZMQ_EVENT_HANDSHAKE_FAILED_AUTH |
                               ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL | ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL) != 0)
      return std::unexpected(fmt::format("link monitor: {}", zmq_strerror(zmq_errno())));
    s->monitor = zmq::socket_t(s->context, zmq::socket_type::pair);
    s->monitor.connect(monitor_endpoint);
    if (role == LinkRole::Remote) {
      s->main.bind(c.endpoint);
      link->endpoint_ = s->main.get(zmq::sockopt::last_endpoint);
    } else {
      s->main.connect(c.endpoint);
      link->endpoint_ = c.endpoint;
    }
  } catch (const zmq::error_t& e) {
    return std::unexpected(fmt::format("{} {}: {}", role == LinkRole::Remote ? "bind" : "connect", c.endpoint, e.what()));
  }
  link->sockets_ = std::move(s);
  link->wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (link->wake_fd_ < 0) return std::unexpected(fmt::format("eventfd: {}", std::strerror(errno)));
  link->status_.last_heard = clock.now();
  link->thread_ = std::thread([l = link.get()] { l->run(); });
  return link;
}

ZmqLink::~ZmqLink() {
  stop_ = true;
  if (wake_fd_ >= 0) {
    const uint64_t one = 1;
    (void)!::write(wake_fd_, &one, sizeof one);
  }
  if (thread_.joinable()) thread_.join();
  if (sockets_) zmq_socket_monitor(sockets_->main.handle(), nullptr, 0);
  sockets_.reset();
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

void ZmqLink::send(msg::Envelope e) {
  // The body is serialized before the lock is taken: a model snapshot takes milliseconds, and
  // the site's other threads (the arm's control cycle reading commands) must not wait for
  // it. The header follows it; parsing merges the two into one envelope.
  const std::string body = encode(e);
  std::lock_guard lock(m_);
  enqueue_locked(std::move(e), {}, &body);
}

void ZmqLink::enqueue_locked(msg::Envelope e, std::string to, const std::string* body) {
  const bool handshake = e.has_hello() || e.has_hello_reply();
  const bool video = e.has_frame();
  // Commands, arm states and clock exchanges mean something only now: stale once the peer is
  // lost. So do model updates: every connection starts again from a snapshot.
  const bool control = e.has_command() || e.has_arm_state() || e.has_time_request() || e.has_time_reply() ||
                       e.has_model_update() || e.has_model_resync() || e.has_remote_status();
  // The header, stamped in one place: appended to a body serialized before (see send()), or
  // merged into the envelope serialized here.
  msg::Envelope header;
  header.set_schema_version(config_.schema_version);
  header.set_session(session_);
  header.set_sequence(++sequence_);
  header.set_send_time_ns(to_ns(clock_.now()));
  e.MergeFrom(header);
  // Nobody to give it to now, and by the time somebody is there it means nothing: a command
  // played back after an outage would move the arm on what the operator did without video.
  if (control && status_.state != LinkState::Up) {
    ++status_.counters.dropped_stale;
    return;
  }
  const auto& imp = config_.impairment;
  if (!handshake && imp.loss > 0 && std::uniform_real_distribution<double>(0, 1)(rng_) < imp.loss) {
    ++status_.counters.dropped_loss;
    return;
  }
  Outgoing o;
  o.bytes = body ? *body + encode(header) : encode(e);
  o.video = video;
  o.control = control;
  o.handshake = handshake;
  o.to = std::move(to);
  const auto now = Clock_t::now();
  Duration extra = imp.delay;
  if (imp.jitter > Duration::zero())
    extra += from_seconds(std::uniform_real_distribution<double>(0, seconds(imp.jitter))(rng_));
  o.release = std::max(last_release_, now + extra);
  last_release_ = o.release;
  // Congestion: make room by dropping the oldest video frames, never anything else. Video is
  // also bounded by count: a frame that waits behind a few newer ones is only latency.
  const size_t size = o.bytes.size();
  // (Frames still inside the added delay are on the simulated wire, not waiting: not counted.)
  size_t waiting_video = 0;
  for (const auto& q : outbox_) waiting_video += q.video && q.release <= now ? 1 : 0;
  for (auto it = outbox_.begin();
       (outbox_bytes_ + size > config_.send_queue_bytes || waiting_video >= config_.max_queued_video) && it != outbox_.end();) {
    if (it->video) {
      if (it->release <= now && waiting_video > 0) --waiting_video;
      outbox_bytes_ -= it->bytes.size();
      it = outbox_.erase(it);
      ++status_.counters.dropped_video;
    } else {
      ++it;
    }
  }
  if (outbox_bytes_ + size > config_.send_queue_bytes && !handshake) {   // the handshake always gets through
    if (video) ++status_.counters.dropped_video;
    else ++status_.counters.overflow;
    return;
  }
  outbox_bytes_ += size;
  if (handshake) {
    outbox_.push_front(std::move(o));   // first on a new connection, ahead of what waited for it
  } else {
    outbox_.push_back(std::move(o));
  }
  const uint64_t one = 1;
  (void)!::write(wake_fd_, &one, sizeof one);
}

std::vector<msg::Envelope> ZmqLink::receive() {
  std::lock_guard lock(m_);
  std::vector<msg::Envelope> out;
  out.reserve(inbox_.size());
  for (auto& [e, bytes] : inbox_) out.push_back(std::move(e));
  inbox_.clear();
  inbox_bytes_ = 0;
  return out;
}

bool ZmqLink::wait(Duration timeout) {
  std::unique_lock lock(m_);
  return arrived_.wait_for(lock, timeout, [&] { return !inbox_.empty(); });
}

bool ZmqLink::peer_present() const {
  std::lock_guard lock(m_);
  return status_.state == LinkState::Up;
}

uint64_t ZmqLink::link_epoch() const {
  std::lock_guard lock(m_);
  return epoch_;
}

std::optional<int64_t> ZmqLink::peer_to_local_ns(int64_t peer_ns) const {
  std::lock_guard lock(m_);
  // A reading near the int64 range is garbage, not a time (and would overflow).
  if (!clock_estimate_ || peer_ns > (int64_t{1} << 61) || peer_ns < -(int64_t{1} << 61)) return std::nullopt;
  return peer_ns - clock_estimate_->offset_ns;
}

LinkStatus ZmqLink::status() const {
  std::lock_guard lock(m_);
  LinkStatus s = status_;
  s.clock = clock_estimate_;
  return s;
}

void ZmqLink::lose_peer(std::string why, bool connection_dropped) {
  if (status_.state != LinkState::Up && status_.state != LinkState::Handshaking) return;
  status_.state = LinkState::Lost;
  lost_connection_ = connection_dropped;
  status_.error = std::move(why);
  ++status_.counters.disconnects;
  // Likewise what arrived and was not read yet: an old arm state must not anchor a console
  // after the reconnection, nor an old command move the arm.
  for (auto it = inbox_.begin(); it != inbox_.end();) {
    const auto& e = it->first;
    if (e.has_command() || e.has_arm_state()) {
      inbox_bytes_ -= it->second;
      ++status_.counters.dropped_stale;
      it = inbox_.erase(it);
    } else {
      ++it;
    }
  }
  // Frames, commands and arm states queued for a peer that is gone are stale by the time it
  // is back: an operator must never find the arm following commands it gave without video.
  for (auto it = outbox_.begin(); it != outbox_.end();) {
    if (it->video || it->control) {
      outbox_bytes_ -= it->bytes.size();
      ++(it->video ? status_.counters.dropped_video : status_.counters.dropped_stale);
      it = outbox_.erase(it);
    } else {
      ++it;
    }
  }
}

void ZmqLink::run() {
  while (!stop_) {
    try {
      turn();
    } catch (const zmq::error_t& e) {
      if (e.num() == ETERM) return;
      {
        std::lock_guard lock(m_);
        ++status_.counters.io_errors;
        status_.last_io_error = e.what();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));   // an error that recurs must not spin
    }
  }
}

void ZmqLink::turn() {
  Sockets& s = *sockets_;
  {
    const auto now = Clock_t::now();
    Duration timeout = std::chrono::milliseconds(50);
    bool blocked = false;
    {
      std::lock_guard lock(m_);
      if (!outbox_.empty() && outbox_.front().release > now)
        timeout = std::min(timeout, outbox_.front().release - now);
      // Due, but the socket's queue was full: wait for room. (Holding messages for an absent
      // peer is not this: the socket would say it has room and the loop would spin.)
      blocked = socket_full_;
    }
    std::array<zmq::pollitem_t, 4> items{{
        {s.main.handle(), 0, static_cast<short>(ZMQ_POLLIN | (blocked ? ZMQ_POLLOUT : 0)), 0},
        {s.monitor.handle(), 0, ZMQ_POLLIN, 0},
        {nullptr, wake_fd_, ZMQ_POLLIN, 0},
        {role_ == LinkRole::Remote ? s.zap.handle() : nullptr, role_ == LinkRole::Remote ? 0 : -1,
         static_cast<short>(role_ == LinkRole::Remote ? ZMQ_POLLIN : 0), 0},
    }};
    // Round up: a timeout of 0 ms would spin until the release time.
    const long ms = std::max<long>(1, (std::chrono::duration_cast<std::chrono::microseconds>(timeout).count() + 999) / 1000);
    try {
      zmq::poll(items.data(), role_ == LinkRole::Remote ? 4 : 3, std::chrono::milliseconds(blocked ? std::min(ms, 5L) : ms));
    } catch (const zmq::error_t& e) {
      if (e.num() != EINTR) throw;
      return;
    }
    if (items[2].revents & ZMQ_POLLIN) {
      uint64_t v;
      (void)!::read(wake_fd_, &v, sizeof v);
    }
    if (role_ == LinkRole::Remote && (items[3].revents & ZMQ_POLLIN)) on_zap_request();
    while (true) {   // monitor events
      zmq::message_t event, address;
      if (!s.monitor.recv(event, zmq::recv_flags::dontwait)) break;
      if (event.more()) (void)s.monitor.recv(address, zmq::recv_flags::dontwait);
      if (event.size() < 6) continue;
      uint16_t id;
      uint32_t value;
      std::memcpy(&id, event.data(), 2);
      std::memcpy(&value, static_cast<const char*>(event.data()) + 2, 4);
      on_monitor_event(id, value);
    }
    // Incoming, bounded per turn so that sending is never starved.
    for (int i = 0; i < 256; ++i) {
      zmq::message_t first;
      if (!s.main.recv(first, zmq::recv_flags::dontwait)) break;
      std::vector<zmq::message_t> parts;
      parts.push_back(std::move(first));
      while (parts.back().more()) {
        zmq::message_t more;
        if (!s.main.recv(more, zmq::recv_flags::dontwait)) break;
        parts.push_back(std::move(more));
      }
      const size_t want = role_ == LinkRole::Remote ? 2 : 1;
      auto& payload = parts.back();
      msg::Envelope e;
      // Parsed before taking the lock: a large message must not hold up the sites.
      const bool parsed = parts.size() == want && e.ParseFromArray(payload.data(), static_cast<int>(payload.size()));
      const TimePoint arrival = clock_.now();
      std::lock_guard lock(m_);
      if (!parsed) {
        ++status_.counters.malformed;
        continue;
      }
      const std::string_view from = role_ == LinkRole::Remote ? parts[0].to_string_view() : std::string_view{};
      int fd = -1;
      try {
        fd = payload.get(ZMQ_SRCFD);
      } catch (const zmq::error_t&) {
      }
      on_message(from, fd, std::move(e), payload.size(), arrival);
    }
    {
      std::lock_guard lock(m_);
      const auto t = clock_.now();
      if (role_ == LinkRole::Operator && status_.state == LinkState::Up && t >= next_time_request_) {
        next_time_request_ = t + config_.time_sync_period;
        msg::Envelope e;
        e.mutable_time_request()->set_id(++time_request_id_);
        e.mutable_time_request()->set_t1_ns(to_ns(t));
        enqueue_locked(std::move(e));
      }
      // Connected but no reply to the Hello (or silent since): say it again.
      if (role_ == LinkRole::Operator && connected_ && status_.state != LinkState::Up &&
          status_.state != LinkState::Refused && t >= next_hello_) {
        next_hello_ = t + config_.peer_timeout;
        send_hello_locked();
      }
      if ((status_.state == LinkState::Up || status_.state == LinkState::Handshaking) &&
          t - status_.last_heard > config_.peer_timeout)
        lose_peer(fmt::format("nothing heard from the {} for {:.1f} s", role_ == LinkRole::Remote ? "operator" : "remote",
                              seconds(t - status_.last_heard)),
                  false);
    }
    flush_outgoing();
  }
}

void ZmqLink::flush_outgoing() {
  Sockets& s = *sockets_;
  std::unique_lock lock(m_);
  socket_full_ = false;
  while (!outbox_.empty() && outbox_.front().release <= Clock_t::now()) {
    Outgoing& o = outbox_.front();
    bool sent = false;
    try {
      if (role_ == LinkRole::Remote) {
        const std::string& to = o.to.empty() ? peer_id_ : o.to;
        if (to.empty() || (o.to.empty() && status_.state != LinkState::Up && status_.state != LinkState::Lost)) {
          // Nobody has said Hello: there is no one to send to yet.
          if (o.video) ++status_.counters.dropped_video;
          else ++status_.counters.dropped_no_peer;
          outbox_bytes_ -= o.bytes.size();
          outbox_.pop_front();
          continue;
        }
        if (o.to.empty() && status_.state == LinkState::Lost) {
          if (o.video || o.control) {   // stale by the time the operator is back
            ++(o.video ? status_.counters.dropped_video : status_.counters.dropped_stale);
            outbox_bytes_ -= o.bytes.size();
            outbox_.pop_front();
            continue;
          }
          break;   // the rest waits for the operator to reconnect
        }
        if (!s.main.send(zmq::buffer(to), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
          socket_full_ = true;
          break;
        }
        sent = s.main.send(zmq::buffer(o.bytes), zmq::send_flags::dontwait).has_value();
      } else {
        if (status_.state == LinkState::Refused) {
          outbox_bytes_ -= o.bytes.size();
          outbox_.pop_front();
          continue;
        }
        sent = s.main.send(zmq::buffer(o.bytes), zmq::send_flags::dontwait).has_value();
      }
    } catch (const zmq::error_t& e) {
      // EHOSTUNREACH: the routing id has no connection (a refused or vanished console).
      if (!o.to.empty() || e.num() != EHOSTUNREACH) {
        outbox_bytes_ -= o.bytes.size();
        outbox_.pop_front();
        continue;
      }
      break;
    }
    if (!sent) {   // the socket's queue is full (or, operator, not connected): later
      socket_full_ = connected_ || role_ == LinkRole::Remote;
      break;
    }
    ++status_.counters.sent;
    status_.counters.bytes_sent += o.bytes.size();
    outbox_bytes_ -= o.bytes.size();
    outbox_.pop_front();
  }
}

void ZmqLink::on_monitor_event(uint16_t event, uint32_t value) {
  std::lock_guard lock(m_);
  switch (event) {
    case ZMQ_EVENT_HANDSHAKE_SUCCEEDED:
      ++status_.counters.connects;
      if (role_ == LinkRole::Operator && status_.state != LinkState::Refused) {
        connected_ = true;
        status_.state = LinkState::Handshaking;
        status_.last_heard = clock_.now();
        next_hello_ = clock_.now() + config_.peer_timeout;
        send_hello_locked();
      }
      break;
    case ZMQ_EVENT_DISCONNECTED:
      if (role_ == LinkRole::Operator) {
        connected_ = false;
        lose_peer("the connection to the remote dropped", true);
      }
      else if (static_cast<int>(value) == peer_fd_) lose_peer("the operator's connection dropped", true);
      break;
    case ZMQ_EVENT_HANDSHAKE_FAILED_AUTH:
      if (role_ == LinkRole::Operator) {
        ++status_.counters.auth_denied;
        status_.state = LinkState::Refused;
        status_.error = fmt::format("the remote refused this console's key (status {}): add its .pub to the remote's "
                                    "allowed operators",
                                    value);
      }
      break;
    case ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL:
    case ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL:
      if (role_ == LinkRole::Operator && status_.state != LinkState::Refused && status_.state != LinkState::Up)
        status_.error = "the CURVE handshake failed: is the remote's public key the right one?";
      break;
    default: break;
  }
}

void ZmqLink::on_zap_request() {
  Sockets& s = *sockets_;
  std::vector<zmq::message_t> parts;
  while (true) {
    zmq::message_t m;
    if (!s.zap.recv(m, zmq::recv_flags::dontwait)) break;
    const bool more = m.more();
    parts.push_back(std::move(m));
    if (!more) break;
  }
  if (parts.size() < 6) return;   // not a ZAP request; REP needs a reply only to a whole one
  // version, request id, domain, address, identity, mechanism, credentials...
  const std::string mechanism = parts[5].to_string();
  std::string key;
  bool ok = false;
  if (mechanism == "CURVE" && parts.size() >= 7 && parts[6].size() == 32) {
    key = z85(parts[6].data());
    ok = sockets_->allowed.count(key) > 0;
  }
  if (ok) {
    std::lock_guard lock(m_);
    last_admitted_key_ = key;   // the Hello that follows comes from it
  }
  if (!ok) {
    std::lock_guard lock(m_);
    ++status_.counters.auth_denied;
    status_.last_refusal = fmt::format("refused a {} peer at {} with key {} (not an allowed operator)", mechanism,
                                parts[3].to_string(), key.empty() ? "(none)" : key);
  }
  const std::array<std::string, 6> reply{"1.0", parts[1].to_string(), ok ? "200" : "400",
                                         ok ? "OK" : "key not allowed", ok ? key : "", ""};
  for (size_t i = 0; i < reply.size(); ++i)
    (void)s.zap.send(zmq::buffer(reply[i]), i + 1 < reply.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
}

void ZmqLink::send_hello_locked() {
  msg::Envelope hello;
  hello.mutable_hello()->set_program(config_.program);
  enqueue_locked(std::move(hello));
}

void ZmqLink::deliver(msg::Envelope e, size_t bytes) {
  // The site stopped reading (a stall): keep the newest video, all of everything else.
  for (auto it = inbox_.begin(); inbox_bytes_ + bytes > config_.receive_queue_bytes && it != inbox_.end();) {
    if (it->first.has_frame()) {
      inbox_bytes_ -= it->second;
      it = inbox_.erase(it);
      ++status_.counters.dropped_video;
    } else {
      ++it;
    }
  }
  if (inbox_bytes_ + bytes > config_.receive_queue_bytes) {
    if (e.has_frame()) ++status_.counters.dropped_video;
    else ++status_.counters.overflow;
    return;
  }
  inbox_bytes_ += bytes;
  inbox_.emplace_back(std::move(e), bytes);
  arrived_.notify_all();
}

// Called with m_ held.
void ZmqLink::on_message(std::string_view from, int fd, msg::Envelope e, size_t bytes, TimePoint t_arrival) {
  ++status_.counters.received;
  status_.counters.bytes_received += bytes;
  // Named in logs: bounded and printable, whatever the peer sent.
  if (e.has_hello()) e.mutable_hello()->set_program(printable(e.hello().program()));
  if (e.has_hello_reply()) e.mutable_hello_reply()->set_program(printable(e.hello_reply().program()));
  const bool compatible = e.schema_version() == config_.schema_version;

  if (role_ == LinkRole::Remote && e.has_hello()) {
    msg::Envelope reply;
    auto* r = reply.mutable_hello_reply();
    r->set_program(config_.program);
    if (!compatible) {
      ++status_.counters.incompatible;
      r->set_accepted(false);
      r->set_reason(fmt::format("the remote speaks link schema version {}, the console ({}) version {}: run "
                                "pd-console and pd-remote from matching releases",
                                config_.schema_version, e.hello().program(), e.schema_version()));
      status_.last_refusal = r->reason();
      enqueue_locked(std::move(reply), std::string(from));
      return;
    }
    if (status_.state == LinkState::Up && e.session() != peer_session_) {
      // One operator at a time: two consoles taking the arm from each other would have it
      // follow each in turn. The other must go (or be lost) first.
      ++status_.counters.refused_second_operator;
      r->set_accepted(false);
      r->set_busy(true);
      r->set_reason(fmt::format("another console ({}, key {}) is in control of this remote: waiting for it to go",
                                status_.peer_program, peer_key_));
      status_.last_refusal = fmt::format("refused a second console ({}) while {} is in control", e.hello().program(),
                                         status_.peer_program);
      enqueue_locked(std::move(reply), std::string(from));
      return;
    }
    if (e.session() != peer_session_) {
      // A new console (or a restarted one): what was queued for the old one is not for it.
      for (auto it = outbox_.begin(); it != outbox_.end();) {
        if (it->to.empty()) {
          outbox_bytes_ -= it->bytes.size();
          ++status_.counters.dropped_stale;
          it = outbox_.erase(it);
        } else {
          ++it;
        }
      }
      peer_session_ = e.session();
      peer_sequence_ = 0;
      seen_window_ = 0;
    }
    peer_id_ = std::string(from);
    peer_fd_ = fd;
    peer_key_ = last_admitted_key_;
    if (status_.state != LinkState::Up) ++epoch_;
    status_.state = LinkState::Up;
    status_.error.clear();
    status_.peer_program = e.hello().program();
    r->set_accepted(true);
    enqueue_locked(std::move(reply), std::string(from));
  } else if (role_ == LinkRole::Operator && e.has_hello_reply()) {
    const auto& r = e.hello_reply();
    if (compatible && r.busy()) {
      // Not refused: asked to wait. The Hello goes again every peer timeout.
      ++status_.counters.refused_second_operator;
      status_.error = r.reason();
      return;
    }
    if (!r.accepted() || !compatible) {
      ++status_.counters.incompatible;
      status_.state = LinkState::Refused;
      status_.error = !r.reason().empty()
                          ? r.reason()
                          : fmt::format("the remote speaks link schema version {}, this console version {}",
                                        e.schema_version(), config_.schema_version);
      return;
    }
    if (e.session() != peer_session_) {
      peer_session_ = e.session();
      peer_sequence_ = 0;
      seen_window_ = 0;
      clock_sync_.reset();   // a restarted remote: another clock
      clock_estimate_.reset();
    }
    if (status_.state != LinkState::Up) ++epoch_;
    status_.state = LinkState::Up;
    status_.error.clear();
    status_.peer_program = r.program();
    next_time_request_ = t_arrival;
  } else if (!compatible) {
    ++status_.counters.incompatible;
    return;
  } else if (role_ == LinkRole::Remote && (from != peer_id_ || e.session() != peer_session_)) {
    ++status_.counters.not_hello;
    return;
  } else if (role_ == LinkRole::Operator && (status_.state != LinkState::Up || e.session() != peer_session_)) {
    ++status_.counters.not_hello;
    return;
  }

  // Order within the session. The handshake is not in it: it goes out ahead of what waited
  // for the connection, so its number is out of turn by design.
  const uint64_t seq = e.sequence();
  if (e.has_hello() || e.has_hello_reply()) {
    // (counted as heard, below)
  } else if (seq > peer_sequence_) {
    if (peer_sequence_ != 0 && seq > peer_sequence_ + 1) status_.counters.gaps += seq - peer_sequence_ - 1;
    const uint64_t shift = seq - peer_sequence_;
    seen_window_ = shift >= 64 ? 1 : (seen_window_ << shift) | 1;
    peer_sequence_ = seq;
  } else {
    const uint64_t back = peer_sequence_ - seq;
    if (back < 64 && (seen_window_ >> back) & 1) {
      ++status_.counters.duplicates;
      return;
    }
    if (back < 64) seen_window_ |= uint64_t{1} << back;
    ++status_.counters.late;
  }
  status_.last_heard = t_arrival;
  // Silent for a while, then heard again on the same connection. (After a disconnection only a
  // new Hello brings it back: what was read before the connection dropped may still come.)
  if (status_.state == LinkState::Lost && !lost_connection_ && (role_ == LinkRole::Remote || connected_)) {
    status_.state = LinkState::Up;
    ++epoch_;
  }

  if (e.has_time_request()) {
    if (role_ != LinkRole::Remote) return;
    msg::Envelope reply;
    auto* r = reply.mutable_time_reply();
    r->set_id(e.time_request().id());
    r->set_t1_ns(e.time_request().t1_ns());
    r->set_t2_ns(to_ns(t_arrival));
    r->set_t3_ns(to_ns(clock_.now()));
    enqueue_locked(std::move(reply));
    return;
  }
  if (e.has_time_reply()) {
    if (role_ != LinkRole::Operator) return;
    const auto& r = e.time_reply();
    if (clock_sync_.add({r.t1_ns(), r.t2_ns(), r.t3_ns(), to_ns(t_arrival)})) {
      ++status_.counters.time_samples;
      clock_estimate_ = clock_sync_.estimate();   // kept: every frame asks for it
    }
    return;
  }
  deliver(std::move(e), bytes);
}

}  // namespace pd::link
