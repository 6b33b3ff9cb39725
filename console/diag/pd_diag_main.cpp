// pd-diag: small diagnostic tools for the rig's wires, one thing each, in formats other
// tools read. So far:
//   pd-diag can decode [--json]   candump log lines on stdin -> decoded puck traffic
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "firmware_iface/candump.h"
#include "firmware_iface/puck_traffic.h"

namespace {

constexpr const char* kUsage =
    "usage: pd-diag can decode [--json]\n"
    "  can decode   reads candump log lines ('(SEC.USEC) IFACE ID#DATA', as candump -L and\n"
    "               pd-sim --can-log write them) on stdin and prints each as Barrett puck traffic:\n"
    "               time, interface, from, to, kind (get/set/reply/position/torque), property, value.\n"
    "               --json: one JSON object a line. Lines that are not puck traffic are reported\n"
    "               on stderr with their line number; the exit status is then 1.\n";

int can_decode(bool json) {
  std::string line;
  uint64_t number = 0, bad = 0;
  while (std::getline(std::cin, line)) {
    ++number;
    if (line.empty()) continue;
    auto l = pd::fw::parse_candump(line);
    if (!l) {
      ++bad;
      fmt::print(stderr, "pd-diag: line {}: {}\n", number, l.error());
      continue;
    }
    auto m = pd::fw::puck::describe(l->frame);
    if (!m) {
      ++bad;
      fmt::print(stderr, "pd-diag: line {}: {}\n", number, m.error());
      continue;
    }
    const double t = static_cast<double>(l->timestamp_us) * 1e-6;
    if (json) {
      std::string obj = pd::fw::puck::to_json(*m);
      obj.insert(1, fmt::format(R"("time":{:.6f},"interface":"{}","id":"{:03X}",)", t, l->interface, l->frame.id));
      fmt::print("{}\n", obj);
    } else {
      fmt::print("{:.6f} {} {:03X}  {}\n", t, l->interface, l->frame.id, pd::fw::puck::to_text(*m));
    }
  }
  if (bad) fmt::print(stderr, "pd-diag: {} of {} lines were not puck traffic\n", bad, number);
  return bad ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "help") {
    fmt::print(args.empty() ? stderr : stdout, "{}", kUsage);
    return args.empty() ? 2 : 0;
  }
  if (args[0] != "can") {
    fmt::print(stderr, "pd-diag: '{}': unknown tool (see pd-diag --help)\n", args[0]);
    return 2;
  }
  if (args.size() < 2 || args[1] != "decode") {
    fmt::print(stderr, "pd-diag: can: expected 'decode'{}\n", args.size() < 2 ? "" : ", got '" + args[1] + "'");
    return 2;
  }
  bool json = false;
  for (size_t i = 2; i < args.size(); ++i) {
    if (args[i] == "--json") {
      json = true;
    } else {
      fmt::print(stderr, "pd-diag: can decode: {}: unknown flag (only --json)\n", args[i]);
      return 2;
    }
  }
  return can_decode(json);
}
