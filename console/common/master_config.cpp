#include "console/common/master_config.h"

#include <array>
#include <climits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/io/bounded_file.h"

namespace pd::console {
namespace {

constexpr std::array<const char*, 6> kMasterAxes = {"vx", "vy", "vz", "wx", "wy", "wz"};
constexpr std::array<std::pair<const char*, uint16_t>, 6> kSources = {
    {{"X", 0x30}, {"Y", 0x31}, {"Z", 0x32}, {"Rx", 0x33}, {"Ry", 0x34}, {"Rz", 0x35}}};

int master_index(const std::string& k) {
  for (size_t i = 0; i < kMasterAxes.size(); ++i)
    if (k == kMasterAxes[i]) return static_cast<int>(i);
  return -1;
}

std::expected<void, std::string> apply_entry(const nlohmann::json& e, const std::string& at, drivers::Hid6DofConfig& c) {
  if (!e.is_object()) return std::unexpected(fmt::format("{}: expected an object", at));
  for (const auto& [key, value] : e.items()) {
    const std::string here = at + "." + key;
    if (key == "axes" || key == "gain") {
      if (!value.is_object()) return std::unexpected(fmt::format("{}: expected an object of vx..wz", here));
      for (const auto& [axis, v] : value.items()) {
        const int m = master_index(axis);
        if (m < 0) return std::unexpected(fmt::format("{}.{}: unknown axis (vx vy vz wx wy wz)", here, axis));
        if (key == "gain") {
          if (!v.is_number()) return std::unexpected(fmt::format("{}.{}: expected a number", here, axis));
          c.axes[static_cast<size_t>(m)].gain = v.get<double>();
          continue;
        }
        if (!v.is_string()) return std::unexpected(fmt::format("{}.{}: expected \"+X\", \"-Rz\", ...", here, axis));
        const std::string s = v.get<std::string>();
        if (s.size() < 2 || (s[0] != '+' && s[0] != '-'))
          return std::unexpected(fmt::format("{}.{}: '{}' must be a sign and an axis, e.g. \"-Z\"", here, axis, s));
        bool found = false;
        for (const auto& [name, usage] : kSources)
          if (s.substr(1) == name) {
            c.axes[static_cast<size_t>(m)].source = usage;
            c.axes[static_cast<size_t>(m)].sign = s[0] == '+' ? 1.0 : -1.0;
            found = true;
          }
        if (!found) return std::unexpected(fmt::format("{}.{}: '{}' names no axis (X Y Z Rx Ry Rz)", here, axis, s));
      }
    } else if (key == "dead_band") {
      if (!value.is_number()) return std::unexpected(fmt::format("{}: expected a number", here));
      c.dead_band = value.get<double>();
    } else if (key == "clutch_button") {
      if (!value.is_number_integer()) return std::unexpected(fmt::format("{}: expected an integer", here));
      // Beyond an int it is no button: refused, not wrapped into one (4294967297 is not button 1).
      if (value.is_number_unsigned() ? value.get<uint64_t>() > INT_MAX
                                     : value.get<int64_t>() < INT_MIN || value.get<int64_t>() > INT_MAX)
        return std::unexpected(fmt::format("{}: {} (0 for none, or 1-32)", here, value.dump()));
      c.clutch_button = value.get<int>();
    } else {
      return std::unexpected(fmt::format("{}: unknown key (axes, gain, dead_band, clutch_button)", here));
    }
  }
  if (auto v = c.validate(); !v) return std::unexpected(fmt::format("{}: {}", at, v.error()));
  return {};
}

}  // namespace

std::expected<drivers::Hid6DofConfig, std::string> master_config_from_json(const std::string& text,
                                                                            const std::string& source,
                                                                            uint16_t vendor_id, uint16_t product_id) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    return std::unexpected(fmt::format("{}: not JSON (byte {}): {}", source, e.byte, e.what()));
  } catch (const nlohmann::json::exception& e) {   // a number beyond a double's range (1e400)
    return std::unexpected(fmt::format("{}: not JSON: {}", source, e.what()));
  }
  if (!j.is_object()) return std::unexpected(fmt::format("{}: expected an object with \"devices\"", source));
  for (const auto& [key, value] : j.items())
    if (key != "devices") return std::unexpected(fmt::format("{}: {}: unknown key (devices)", source, key));
  drivers::Hid6DofConfig c = drivers::Hid6DofConfig::for_3dconnexion();
  if (!j.contains("devices")) return c;
  const auto& d = j["devices"];
  if (!d.is_object()) return std::unexpected(fmt::format("{}: devices: expected an object", source));
  for (const auto& [key, value] : d.items()) {
    auto hex4 = [](const std::string& h) {
      return h.size() == 4 && h.find_first_not_of("0123456789abcdef") == std::string::npos;
    };
    const bool ok = key == "default" ||
                    (key.size() >= 6 && key[4] == ':' && hex4(key.substr(0, 4)) &&
                     (key.substr(5) == "*" || hex4(key.substr(5))));
    if (!ok) return std::unexpected(fmt::format("{}: devices.{}: not \"vvvv:pppp\", \"vvvv:*\" or \"default\" (lowercase hex)", source, key));
  }
  // Every entry is checked, not only the one this device uses: a typo must not wait for the
  // day its device is plugged in.
  for (const auto& [key, value] : d.items()) {
    drivers::Hid6DofConfig scratch = drivers::Hid6DofConfig::for_3dconnexion();
    if (auto r = apply_entry(value, fmt::format("{}: devices.{}", source, key), scratch); !r) return std::unexpected(r.error());
  }
  const std::string exact = fmt::format("{:04x}:{:04x}", vendor_id, product_id);
  const std::string vendor = fmt::format("{:04x}:*", vendor_id);
  for (const std::string& k : {exact, vendor, std::string("default")})
    if (d.contains(k)) {
      if (auto r = apply_entry(d[k], fmt::format("{}: devices.{}", source, k), c); !r) return std::unexpected(r.error());
      return c;
    }
  return c;
}

std::expected<drivers::Hid6DofConfig, std::string> load_master_config(const std::string& path, uint16_t vendor_id,
                                                                       uint16_t product_id) {
  // A mapping for a few devices is a few KiB of JSON.
  auto text = io::read_bounded_file(path, size_t{1} << 20, "a master configuration (JSON)");
  if (!text) return std::unexpected(text.error());
  return master_config_from_json(*text, path, vendor_id, product_id);
}

}  // namespace pd::console
