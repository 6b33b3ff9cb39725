// pd-diag base: the Segway RMP under the WAM, from its CAN traffic. `decode` reads candump -L
// lines of the base's bus (candump can1, or pd-diag can dump) and prints each frame in SI
// units, as `can decode` does the pucks'. probe, status and dump need the RMP driver, which is
// not built yet (issue 26).
#include <iostream>

#include <fmt/format.h>

#include "console/common/cli.h"
#include "console/diag/candump_decode.h"
#include "console/diag/diag_tools.h"
#include "firmware_iface/rmp_traffic.h"

namespace pd::diag {
namespace {

int usage_error(const std::string& what) {
  fmt::print(stderr, "pd-diag: base {}\n", what);
  return 2;
}

}  // namespace

int base_tool(const std::vector<std::string>& args) {
  if (args.empty()) return usage_error("needs a command: decode");
  const std::string cmd = args[0];
  if (cmd != "decode") return usage_error(fmt::format("'{}': unknown command (decode)", cmd));
  bool json = false;
  fw::rmp::RmpModel model = fw::rmp::RmpModel::Rmp200;
  std::vector<cli::Flag> flags;
  flags.push_back({"json", false, "", [&](const std::string&) -> std::expected<void, std::string> {
                     json = true;
                     return {};
                   }});
  flags.push_back({"model", true, "", [&](const std::string& v) -> std::expected<void, std::string> {
                     auto m = fw::rmp::model_from_name(v);
                     if (!m) return std::unexpected(fmt::format("'{}': expected rmp50, rmp100, rmp200 or rmp400", v));
                     model = *m;
                     return {};
                   }});
  auto positional = cli::parse_mixed(std::vector<std::string>(args.begin() + 1, args.end()), flags);
  if (!positional) return usage_error(fmt::format("{}: {}", cmd, positional.error()));
  if (!positional->empty()) return usage_error(fmt::format("{}: '{}': unexpected argument", cmd, positional->front()));
  return decode_candump_log(
      std::cin, json,
      [model](const fw::CanFrame& f) -> std::expected<DecodedFrame, std::string> {
        auto m = fw::rmp::describe(f, model);
        if (!m) return std::unexpected(m.error());
        return DecodedFrame{fw::rmp::to_text(*m), fw::rmp::to_json(*m)};
      },
      "RMP traffic", "the RMP speaks classic CAN");
}

}  // namespace pd::diag
