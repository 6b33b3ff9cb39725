// pd-diag keygen: CURVE key pairs for the link. The remote site lists its operators' .pub
// files; each console gets the remote's .pub.
#include <fmt/format.h>

#include "console/common/cli.h"
#include "console/diag/diag_tools.h"
#include "core/link/curve_keys.h"

namespace pd::diag {

int keygen_tool(const std::vector<std::string>& args) {
  bool force = false, print = false;
  const std::vector<cli::Flag> flags = {
      {"force", false, "replace an existing key pair",
       [&](const std::string&) -> std::expected<void, std::string> {
         force = true;
         return {};
       }},
      {"print", false, "also print the public key",
       [&](const std::string&) -> std::expected<void, std::string> {
         print = true;
         return {};
       }},
  };
  auto pos = cli::parse_mixed(args, flags);
  if (!pos) {
    fmt::print(stderr, "pd-diag keygen: {}\n", pos.error());
    return 2;
  }
  if (pos->size() != 1) {
    fmt::print(stderr, "pd-diag keygen: expected one BASE (writes BASE.key and BASE.pub), got {}\n", pos->size());
    return 2;
  }
  const auto keys = link::generate_keypair();
  if (!keys) {
    fmt::print(stderr, "pd-diag keygen: {}\n", keys.error());
    return 1;
  }
  if (auto w = link::write_keypair(pos->front(), *keys, force); !w) {
    fmt::print(stderr, "pd-diag keygen: {}\n", w.error());
    return 1;
  }
  fmt::print(stderr, "pd-diag keygen: wrote {0}.key (secret, mode 0600) and {0}.pub\n", pos->front());
  if (print) fmt::print("{}\n", keys->public_key);
  return 0;
}

}  // namespace pd::diag
