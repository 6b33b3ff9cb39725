#include "console/common/link_flags.h"

#include <fmt/format.h>

namespace pd::console {

std::expected<void, std::string> check_endpoint(const std::string& endpoint, bool listen) {
  if (endpoint.starts_with("ipc://")) {
    if (endpoint.size() == 6) return std::unexpected(std::string("ipc:// needs a path, e.g. ipc:///run/pd/link"));
    return {};
  }
  const std::string example = listen ? "tcp://*:5570" : "tcp://robot.local:5570";
  if (!endpoint.starts_with("tcp://"))
    return std::unexpected(fmt::format("'{}' is not an endpoint: expected tcp://HOST:PORT, e.g. {}", endpoint, example));
  const std::string address = endpoint.substr(6);
  // The port follows the last ':' (after the ']' of an IPv6 address in brackets).
  const auto bracket = address.rfind(']');
  const auto colon = address.rfind(':');
  if (colon == std::string::npos || (bracket != std::string::npos && colon < bracket))
    return std::unexpected(fmt::format("'{}': no port: expected tcp://HOST:PORT, e.g. {}", endpoint, example));
  const std::string host = address.substr(0, colon), port = address.substr(colon + 1);
  if (host.empty() || host.find_first_of(" \t/") != std::string::npos)
    return std::unexpected(fmt::format("'{}': expected a host name or address before the port, e.g. {}", endpoint,
                                       example));
  if (!listen && host == "*")
    return std::unexpected(fmt::format("'{}': * listens on every interface; connect to the remote's host, e.g. {}",
                                       endpoint, example));
  // ZeroMQ takes the port modulo 65536 (99999 listens on 34463): refuse what is not a port.
  if (listen && port == "*") return {};   // any free port: pd-remote says which it got
  auto n = cli::parse_int(port, 1, 65535);
  if (!n)
    return std::unexpected(fmt::format("'{}': the port '{}' is not one of 1-65535{}", endpoint, port,
                                       listen ? " (or * for any free port)" : ""));
  return {};
}

std::vector<cli::Flag> link_flags(LinkFlags& f, link::LinkRole role) {
  std::vector<cli::Flag> flags;
  if (role == link::LinkRole::Remote) {
    flags.push_back({"listen", true, "where to accept the console, e.g. tcp://*:5570 (default)",
                     [&f](const std::string& v) -> std::expected<void, std::string> {
                       if (auto r = check_endpoint(v, true); !r) return r;
                       f.endpoint = v;
                       return {};
                     }});
    flags.push_back(cli::text_flag("key", "this site's key pair, FILE.key (pd-diag keygen)", f.key_file));
    flags.push_back({"allow", true, "an operator's .pub, or a file of operator keys (repeatable)",
                     [&f](const std::string& v) -> std::expected<void, std::string> {
                       if (v.empty()) return std::unexpected(std::string("needs a file"));
                       f.allow_files.push_back(v);
                       return {};
                     }});
  } else {
    flags.push_back({"connect", true, "the remote site, e.g. tcp://robot.local:5570 (default tcp://127.0.0.1:5570)",
                     [&f](const std::string& v) -> std::expected<void, std::string> {
                       if (auto r = check_endpoint(v, false); !r) return r;
                       f.endpoint = v;
                       return {};
                     }});
    flags.push_back(cli::text_flag("key", "this console's key pair, FILE.key (pd-diag keygen)", f.key_file));
    flags.push_back(cli::text_flag("server-key", "the remote site's public key, FILE.pub", f.server_key_file));
  }
  flags.push_back(cli::number_flag("add-delay", "seconds added to every message this site sends (experiments)", f.add_delay_s, 0, 10));
  flags.push_back(cli::number_flag("jitter", "extra delay, uniform in [0, J] seconds, order kept", f.jitter_s, 0, 5));
  flags.push_back(cli::number_flag("loss", "probability that a message this site sends is lost", f.loss, 0, 0.9));
  return flags;
}

std::expected<link::NetworkConfig, std::string> network_config(const LinkFlags& f, link::LinkRole role,
                                                               const std::string& program, uint64_t seed) {
  link::NetworkConfig c;
  const bool remote = role == link::LinkRole::Remote;
  c.endpoint = !f.endpoint.empty() ? f.endpoint : remote ? "tcp://*:5570" : "tcp://127.0.0.1:5570";
  c.program = program;
  if (f.key_file.empty()) return std::unexpected(std::string("--key: needed (make one with pd-diag keygen BASE)"));
  auto keys = link::read_keypair(f.key_file);
  if (!keys) return std::unexpected("--key: " + keys.error());
  c.keys = *keys;
  if (remote) {
    if (f.allow_files.empty())
      return std::unexpected(std::string("--allow: needed: the operator public keys this remote accepts"));
    for (const auto& file : f.allow_files) {
      auto k = link::read_public_keys(file);
      if (!k) return std::unexpected("--allow: " + k.error());
      c.allowed_operators.insert(c.allowed_operators.end(), k->begin(), k->end());
    }
  } else {
    if (f.server_key_file.empty()) return std::unexpected(std::string("--server-key: needed: the remote's .pub"));
    auto k = link::read_public_keys(f.server_key_file);
    if (!k) return std::unexpected("--server-key: " + k.error());
    if (k->size() != 1) return std::unexpected(fmt::format("--server-key: {} holds {} keys, expected one", f.server_key_file, k->size()));
    c.server_public_key = k->front();
  }
  c.impairment.delay = from_seconds(f.add_delay_s);
  c.impairment.jitter = from_seconds(f.jitter_s);
  c.impairment.loss = f.loss;
  c.impairment.seed = seed;
  return c;
}

}  // namespace pd::console
