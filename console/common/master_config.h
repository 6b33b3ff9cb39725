#pragma once
// The operator's 6-DOF controllers' axis mapping, per device, from a strict JSON file:
//   {"devices": {
//      "256f:c635": {"axes": {"vx": "+X", "vy": "-Z", "vz": "+Y", "wx": "+Rx", "wy": "-Rz", "wz": "+Ry"},
//                    "gain": {"vx": 1.0}, "dead_band": 0.08, "clutch_button": 1},
//      "046d:*":    {...},
//      "default":   {...}}}
// The entry for vendor:product wins, then vendor:*, then "default", then the 3Dconnexion
// convention. Keys missing from an entry keep the convention's values. Errors name the file
// and the key's path.
#include <cstdint>
#include <expected>
#include <string>

#include "drivers/hid6dof/hid6dof_driver.h"

namespace pd::console {

std::expected<drivers::Hid6DofConfig, std::string> master_config_from_json(const std::string& text,
                                                                            const std::string& source,
                                                                            uint16_t vendor_id, uint16_t product_id);
std::expected<drivers::Hid6DofConfig, std::string> load_master_config(const std::string& path, uint16_t vendor_id,
                                                                       uint16_t product_id);

}  // namespace pd::console
