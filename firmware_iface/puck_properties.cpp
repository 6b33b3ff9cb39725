#include "firmware_iface/puck_properties.h"

#include <array>

namespace pd::fw::puck {
namespace {

struct Entry {
  Property property;
  std::string_view name;
  int id;
};

constexpr std::array kTable = {
#define PUCK_PROPERTY(name, id) Entry{Property::name, #name, id},
#include "firmware_iface/puck_properties.def"
#undef PUCK_PROPERTY
};

}  // namespace

int property_id(Property p) { return kTable[static_cast<size_t>(p)].id; }

std::optional<Property> property_from_id(int id) {
  for (const auto& e : kTable)
    if (e.id == id) return e.property;
  return std::nullopt;
}

std::string_view property_name(Property p) { return kTable[static_cast<size_t>(p)].name; }

std::optional<Property> property_from_name(std::string_view name) {
  for (const auto& e : kTable)
    if (e.name == name) return e.property;
  return std::nullopt;
}

}  // namespace pd::fw::puck
