#pragma once
// The network link's flags, the same in pd-remote and pd-console: keys, the endpoint, and
// the delay, jitter and loss added for experiments.
#include <expected>
#include <string>
#include <vector>

#include "console/common/cli.h"
#include "core/link/zmq_link.h"

namespace pd::console {

struct LinkFlags {
  std::string endpoint;
  std::string key_file;                 // this site's .key
  std::string server_key_file;          // operator: the remote's .pub
  std::vector<std::string> allow_files; // remote: operator .pub files or lists
  double add_delay_s = 0, jitter_s = 0, loss = 0;
};

// A --listen (`listen`) or --connect endpoint: tcp://HOST:PORT with PORT in 1-65535 (--listen
// also takes tcp://HOST:* for any free port) or ipc://PATH. The error says what is wrong.
std::expected<void, std::string> check_endpoint(const std::string& endpoint, bool listen);
// `role` decides which key flags there are.
std::vector<cli::Flag> link_flags(LinkFlags& f, link::LinkRole role);
// Reads the key files; errors name the flag and the file.
std::expected<link::NetworkConfig, std::string> network_config(const LinkFlags& f, link::LinkRole role,
                                                               const std::string& program, uint64_t seed);

}  // namespace pd::console
