// pd-diag: small diagnostic tools for the rig's wires, one thing each, in formats other
// tools read (candump -L lines, one JSON object a line). The same commands work on the real
// bus (--bus socketcan:can0) and on the simulated WAM (--bus sim); the HID tools on the real
// devices (hidapi) and on a simulated bench (--backend sim).
#include <string>
#include <vector>

#include <fmt/format.h>

#include "console/diag/diag_bus.h"
#include "console/diag/diag_hid.h"
#include "console/diag/diag_tools.h"

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  const std::string usage = fmt::format("usage: pd-diag TOOL COMMAND [flags] [args]\n{}{}{}{}{}\nflags:\n  {}  {}",
                                        pd::diag::kCanUsage, pd::diag::kWamUsage, pd::diag::kHidUsage, pd::diag::kCameraUsage,
                                        pd::diag::kKeygenUsage,
                                        pd::diag::kBusHelp, pd::diag::kHidBackendHelp);
  if (args.empty() || args[0] == "--help" || args[0] == "help") {
    fmt::print(args.empty() ? stderr : stdout, "{}", usage);
    return args.empty() ? 2 : 0;
  }
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  if (args[0] == "can") return pd::diag::can_tool(rest);
  if (args[0] == "wam") return pd::diag::wam_tool(rest);
  if (args[0] == "hid") return pd::diag::hid_tool(rest);
  if (args[0] == "camera") return pd::diag::camera_tool(rest);
  if (args[0] == "keygen") return pd::diag::keygen_tool(rest);
  fmt::print(stderr, "pd-diag: '{}': unknown tool (can, wam, hid, camera or keygen; see pd-diag --help)\n", args[0]);
  return 2;
}
