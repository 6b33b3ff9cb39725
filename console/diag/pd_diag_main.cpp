// pd-diag: small diagnostic tools for the rig's wires, one thing each, in formats other
// tools read (candump -L lines, one JSON object a line). The same commands work on the real
// bus (--bus socketcan:can0) and on the simulated WAM (--bus sim); the HID tools on the real
// devices (hidapi) and on a simulated bench (--backend sim).
#include <algorithm>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "console/common/program.h"
#include "console/diag/diag_bus.h"
#include "console/diag/diag_hid.h"
#include "console/diag/diag_tools.h"

namespace {

struct Tool {
  const char* name;
  const char* usage;          // its entries in pd-diag's usage
  const char* flags_help;     // the shared flag its commands take, or nullptr
  const char* without_flag;   // the one command that does not take it, or nullptr
  int (*run)(const std::vector<std::string>&);
};

const Tool kTools[] = {
    {"can", pd::diag::kCanUsage, pd::diag::kBusHelp, "decode", pd::diag::can_tool},
    {"wam", pd::diag::kWamUsage, pd::diag::kBusHelp, nullptr, pd::diag::wam_tool},
    {"hid", pd::diag::kHidUsage, pd::diag::kHidBackendHelp, "replay", pd::diag::hid_tool},
    {"camera", pd::diag::kCameraUsage, nullptr, nullptr, pd::diag::camera_tool},
    {"keygen", pd::diag::kKeygenUsage, nullptr, nullptr, pd::diag::keygen_tool},
    {"base", pd::diag::kBaseUsage, nullptr, nullptr, pd::diag::base_tool},
};

// The part of a tool's usage for `command` (all of it when empty), or nothing when the tool
// has no such command. The usage strings are entries, a line "  TOOL COMMAND ..." and the
// lines indented under it, then notes: "  (wam: --timeout ...)" for all the tool's commands,
// "  DEVICE: ..." for those whose entries name a DEVICE.
std::optional<std::string> usage_of(const Tool& tool, const std::string& command) {
  const std::string tool_entry = fmt::format("  {}", tool.name);
  const std::string wanted = command.empty() ? tool_entry : fmt::format("{} {}", tool_entry, command);
  std::istringstream in(tool.usage);
  std::string line, entries, notes;
  bool keep = false, is_note = false;
  while (std::getline(in, line)) {
    if (!line.starts_with("   ")) {   // not a continuation: an entry or a note begins
      const bool entry = line.starts_with(tool_entry + " ") || line == tool_entry;
      is_note = !entry;
      keep = entry && (line == wanted || line.starts_with(wanted + " "));
      if (is_note) {
        const auto colon = line.find(':');
        const std::string term = line.substr(2, colon == std::string::npos ? 0 : colon - 2);
        keep = line.starts_with("  (") || (!term.empty() && entries.find(term) != std::string::npos);
      }
    }
    if (keep) (is_note ? notes : entries) += line + "\n";
  }
  if (entries.empty()) return std::nullopt;
  return entries + notes;
}

// --help anywhere after the tool (and its command) asks for that part of the usage, on stdout.
bool asks_for_help(const std::vector<std::string>& args) {
  return std::find(args.begin(), args.end(), "--help") != args.end();
}

int run(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  std::string usage = "usage: pd-diag TOOL COMMAND [flags] [args]\n";
  for (const auto& t : kTools) usage += t.usage;
  usage += fmt::format("\nflags:\n  {}  {}", pd::diag::kBusHelp, pd::diag::kHidBackendHelp);
  if (args.empty() || args[0] == "--help" || args[0] == "help") {
    fmt::print(args.empty() ? stderr : stdout, "{}", usage);
    return args.empty() ? 2 : 0;
  }
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  for (const auto& t : kTools) {
    if (args[0] != t.name) continue;
    if (asks_for_help(rest)) {
      // "pd-diag can --help" or "pd-diag can decode --help"; keygen has no commands, and a
      // command the tool does not have is left to the tool to refuse.
      const bool has_commands = std::string(t.name) != "keygen";
      const std::string command = has_commands && !rest.empty() && !rest[0].starts_with("--") ? rest[0] : "";
      if (auto u = usage_of(t, command)) {
        const bool shared_flag = t.flags_help && !(t.without_flag && command == t.without_flag);
        fmt::print("usage: pd-diag {}{} ...\n{}{}", t.name, command.empty() ? "" : " " + command, *u,
                   shared_flag ? fmt::format("\nflags:\n  {}", t.flags_help) : "");
        return 0;
      }
    }
    return t.run(rest);
  }
  fmt::print(stderr, "pd-diag: '{}': unknown tool (can, wam, hid, camera, keygen or base; see pd-diag --help)\n", args[0]);
  return 2;
}

}  // namespace

int main(int argc, char** argv) { return pd::console::run_main("pd-diag", run, argc, argv); }
