#pragma once
// Barrett puck property ids, generated from puck_properties.def.
// Only motor-puck firmware VERS >= 175 is tabled so far; older firmware numbers its
// properties differently and is refused until its table is added to the .def file.
#include <cstdint>
#include <optional>
#include <string_view>

namespace pd::fw::puck {

enum class Property : uint8_t {
#define PUCK_PROPERTY(name, id) name,
#include "firmware_iface/puck_properties.def"
#undef PUCK_PROPERTY
};

constexpr int kMinSupportedFirmware = 175;

// The wire id of a property on a motor puck (VERS >= 175).
int property_id(Property p);
// The property a wire id stands for, if the table has one.
std::optional<Property> property_from_id(int id);
std::string_view property_name(Property p);
std::optional<Property> property_from_name(std::string_view name);

// STAT values.
enum class PuckStatus : int32_t { Reset = 0, Error = 1, Ready = 2 };
// Motor puck MODE values.
enum class PuckMode : int32_t { Idle = 0, Torque = 2, Pid = 3, Velocity = 4, Trapezoidal = 5 };

}  // namespace pd::fw::puck
