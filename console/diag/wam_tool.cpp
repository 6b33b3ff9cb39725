// pd-diag wam: probe the nodes on a WAM bus, read and write one property, without waking
// or moving anything.
#include <fmt/format.h>

#include "console/common/cli.h"
#include "console/diag/diag_bus.h"
#include "console/diag/diag_tools.h"
#include "firmware_iface/can_error.h"
#include "firmware_iface/puck_properties.h"
#include "firmware_iface/puck_protocol.h"

namespace pd::diag {
namespace {

namespace puck = fw::puck;
using puck::Firmware;
using puck::Property;

int usage_error(const std::string& what) {
  fmt::print(stderr, "pd-diag: wam {}\n", what);
  return 2;
}

// --timeout: how long to wait for each answer, for slow or loaded buses (0: the defaults,
// 5 ms for the probing STAT, 20 ms otherwise). One value for the one command this run does.
std::chrono::microseconds g_reply_timeout{0};

// One request, one answer from `node`, or an error saying what came instead.
std::expected<int32_t, std::string> get(drivers::CanBus& bus, Clock& clock, int node, int id,
                                        std::chrono::microseconds timeout = std::chrono::milliseconds(20)) {
  if (g_reply_timeout.count() > 0) timeout = g_reply_timeout;
  if (auto s = bus.send(puck::encode_get({puck::kHostId, node, false}, id)); !s) return std::unexpected(s.error());
  const TimePoint end = clock.now() + timeout;
  while (clock.now() < end) {
    auto rx = bus.receive(std::chrono::duration_cast<std::chrono::microseconds>(end - clock.now()));
    if (!rx) return std::unexpected(rx.error());
    if (!*rx) break;
    if ((*rx)->error) {
      auto e = fw::decode_error_frame(**rx);
      if (e && e->bus_off) return std::unexpected("the bus is off (" + fw::to_text(*e) + ")");
      continue;
    }
    auto a = puck::decode_id(**rx);
    auto v = puck::decode_set(**rx);
    if (a && v && puck::is_property_reply(*a, node) && v->property_id == id) return v->value;
  }
  return std::unexpected(fmt::format("node {}: no answer", node));
}

std::string role_name(int32_t role) {
  switch (static_cast<puck::RoleCode>(role & puck::kRoleMask)) {
    case puck::RoleCode::Tater: return "motor";
    case puck::RoleCode::Gimbals: return "gimbals";
    case puck::RoleCode::Safety: return "safety";
    case puck::RoleCode::Wraptor: return "wraptor";
    case puck::RoleCode::Trigger: return "trigger";
    case puck::RoleCode::BHand: return "bhand";
    case puck::RoleCode::Force: return "force-torque";
  }
  return fmt::format("role-{}", role & puck::kRoleMask);
}

std::string stat_name(int32_t stat) {
  return stat == 0 ? "RESET" : stat == 1 ? "ERR" : stat == 2 ? "READY" : fmt::format("{}", stat);
}

struct Node {
  int id = 0;
  int32_t stat = 0, vers = 0, role = 0;
  Firmware table = Firmware::Monitor;
};

// STAT, VERS and ROLE have the same ids in every firmware, the monitor's included.
std::expected<Node, std::string> identify(DiagBus& b, int id) {
  Node n{.id = id};
  auto stat = get(b.bus(), *b.clock, id, 5, std::chrono::milliseconds(5));
  if (!stat) return std::unexpected(stat.error());
  auto vers = get(b.bus(), *b.clock, id, 0);
  auto role = get(b.bus(), *b.clock, id, 1);
  if (!vers || !role) return std::unexpected(!vers ? vers.error() : role.error());
  n.stat = *stat;
  n.vers = *vers;
  n.role = *role;
  if (n.stat == static_cast<int32_t>(puck::PuckStatus::Reset)) return n;
  const auto code = static_cast<puck::RoleCode>(n.role & puck::kRoleMask);
  const auto kind = code == puck::RoleCode::Safety ? puck::PuckRole::Safety : puck::PuckRole::Motor;
  if (code != puck::RoleCode::Safety && code != puck::RoleCode::Tater && code != puck::RoleCode::BHand &&
      code != puck::RoleCode::Wraptor)
    return std::unexpected(fmt::format("node {}: a {} node, whose properties pd-diag has no table for", id, role_name(n.role)));
  auto table = puck::firmware_for(kind, n.vers);
  if (!table) return std::unexpected(fmt::format("node {}: {}", id, table.error()));
  n.table = *table;
  return n;
}

int probe(DiagBus& b, bool json) {
  int found = 0;
  if (!json) fmt::print("{:>3} {:<13} {:>5} {}\n", "ID", "ROLE", "VERS", "STAT");
  for (int id : {1, 2, 3, 4, 5, 6, 7, puck::kForceTorqueId, puck::kSafetyPuckId}) {
    auto stat = get(b.bus(), *b.clock, id, 5, std::chrono::milliseconds(5));
    if (!stat) {
      if (stat.error().starts_with("the bus is off")) {
        fmt::print(stderr, "pd-diag: wam probe: {}\n", stat.error());
        return 1;
      }
      continue;
    }
    ++found;
    auto vers = get(b.bus(), *b.clock, id, 0);
    auto role = get(b.bus(), *b.clock, id, 1);
    const std::string r = role ? role_name(*role) : "?";
    // A puck in RESET answers from its monitor firmware: that VERS is the monitor's.
    const std::string v = vers ? fmt::format("{}", *vers) : "?";
    if (json)
      fmt::print(R"({{"id":{},"role":"{}","vers":{},"stat":"{}","firmware":"{}"}})"
                 "\n",
                 id, r, vers ? fmt::format("{}", *vers) : "null", stat_name(*stat),
                 *stat == 0 ? "monitor" : r == "safety" ? "safety" : "motor");
    else
      fmt::print("{:>3} {:<13} {:>5} {}{}\n", id, r, v, stat_name(*stat), *stat == 0 ? " (monitor firmware)" : "");
  }
  if (!found) {
    fmt::print(stderr, "pd-diag: wam probe: no node answered on {} (is the arm powered, the bus terminated, the "
               "bitrate 1 Mbit/s?)\n", b.interface);
    return 1;
  }
  return 0;
}

int get_set(DiagBus& b, int id, const std::string& prop_name, std::optional<int32_t> value) {
  const auto prop = puck::property_from_name(prop_name);
  if (!prop) return usage_error(fmt::format("'{}': no such property (see firmware_iface/puck_properties.def)", prop_name));
  if (value) {
    // A bench tool must not move the arm or weaken its safety: only these, in these ranges.
    const bool safety = id == puck::kSafetyPuckId;
    const bool allowed =
        (*prop == Property::STAT && (*value == 0 || *value == 2)) ||               // reset or wake
        (*prop == Property::MODE && !safety && *value == 0) ||                     // idle a puck
        (*prop == Property::MODE && safety && (*value == 0 || *value == 1)) ||     // E-stop or idle
        (safety && (*prop == Property::VL1 || *prop == Property::VL2 || *prop == Property::TL1 ||
                    *prop == Property::TL2) && *value > 0) ||                       // 0 would mean no limit
        (safety && *prop == Property::IFAULT && *value >= 0 && *value <= 5);
    if (!allowed)
      return usage_error(fmt::format("set: {} {} on node {}: refused: pd-diag sets only what cannot move the arm or "
                                     "weaken its safety (STAT 0/2, MODE idle, the safety limits above 0, IFAULT 0-5)",
                                     prop_name, *value, id));
  }
  auto node = identify(b, id);
  if (!node) {
    fmt::print(stderr, "pd-diag: wam: {}\n", node.error());
    return 1;
  }
  const auto wire = puck::property_id(*prop, node->table);
  if (!wire) {
    fmt::print(stderr, "pd-diag: wam: node {} ({} firmware, VERS {}{}) has no property {}\n", id,
               puck::firmware_name(node->table), node->vers, node->stat == 0 ? ", in RESET" : "", prop_name);
    return 1;
  }
  if (value) {
    if (auto s = b.bus().send(puck::encode_set({puck::kHostId, id, false}, *wire, *value)); !s) {
      fmt::print(stderr, "pd-diag: wam set: {}\n", s.error());
      return 1;
    }
  }
  auto v = get(b.bus(), *b.clock, id, *wire);
  if (!v) {
    fmt::print(stderr, "pd-diag: wam: {}\n", v.error());
    return 1;
  }
  fmt::print("{} {} = {}\n", id, prop_name, *v);
  if (value && *v != *value) {
    fmt::print(stderr, "pd-diag: wam set: node {} kept {} = {} (read-only, or the value was refused)\n", id, prop_name, *v);
    return 1;
  }
  return 0;
}

}  // namespace

int wam_tool(const std::vector<std::string>& args) {
  if (args.empty()) return usage_error("needs a command: probe, get or set");
  const std::string cmd = args[0];
  if (cmd != "probe" && cmd != "get" && cmd != "set")
    return usage_error(fmt::format("'{}': unknown command (probe, get or set)", cmd));
  std::string bus_spec;
  bool json = false;
  std::vector<cli::Flag> flags{{"bus", true, "", [&](const std::string& v) -> std::expected<void, std::string> {
                                  bus_spec = v;
                                  return {};
                                }},
                               {"timeout", true, "", [&](const std::string& v) -> std::expected<void, std::string> {
                                  auto ms = cli::parse_int(v, 1, 10000);
                                  if (!ms) return std::unexpected(ms.error() + " (milliseconds)");
                                  g_reply_timeout = std::chrono::milliseconds(*ms);
                                  return {};
                                }}};
  if (cmd == "probe")
    flags.push_back({"json", false, "", [&](const std::string&) -> std::expected<void, std::string> {
                       json = true;
                       return {};
                     }});
  auto positional = cli::parse_mixed({args.begin() + 1, args.end()}, flags);
  if (!positional) return usage_error(fmt::format("{}: {}", cmd, positional.error()));
  const size_t want = cmd == "probe" ? 0 : cmd == "get" ? 2 : 3;
  if (positional->size() != want)
    return usage_error(fmt::format("{}: expected {}", cmd, cmd == "probe" ? "no arguments" : cmd == "get" ? "ID PROP" : "ID PROP VALUE"));
  std::optional<int> id;
  std::optional<int32_t> value;
  if (want >= 2) {
    auto i = cli::parse_int((*positional)[0], 1, 31);
    if (!i) return usage_error(fmt::format("{}: ID: {}", cmd, i.error()));
    id = static_cast<int>(*i);
  }
  if (want == 3) {
    auto v = cli::parse_int((*positional)[2], INT32_MIN, INT32_MAX);
    if (!v) return usage_error(fmt::format("set: VALUE: {}", v.error()));
    value = static_cast<int32_t>(*v);
  }
  auto bus = open_bus("wam " + cmd, bus_spec);
  if (!bus) return bus.error();
  if (cmd == "probe") return probe(*bus, json);
  return get_set(*bus, *id, (*positional)[1], value);
}

}  // namespace pd::diag
