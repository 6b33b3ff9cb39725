#include "firmware_iface/spacemouse_hid.h"

#include <algorithm>
#include <array>

namespace pd::fw::spacemouse {
namespace {

constexpr std::array<KnownDevice, 12> kLogitech = {{
    {0x046D, 0xC603, "SpaceMouse Plus XT"},
    {0x046D, 0xC605, "CadMan"},
    {0x046D, 0xC606, "SpaceMouse Classic"},
    {0x046D, 0xC621, "SpaceBall 5000"},
    {0x046D, 0xC623, "SpaceTraveler"},
    {0x046D, 0xC625, "SpacePilot"},
    {0x046D, 0xC626, "SpaceNavigator"},
    {0x046D, 0xC627, "SpaceExplorer"},
    {0x046D, 0xC628, "SpaceNavigator for Notebooks"},
    {0x046D, 0xC629, "SpacePilot Pro"},
    {0x046D, 0xC62B, "SpaceMouse Pro"},
    {0x046D, 0xC640, "NuLOOQ"},
}};

// Items common to both layouts: buttons in report 3, the LED in report 4.
#define PD_SPACEMOUSE_BUTTONS_AND_LED                                                          \
  0xA1, 0x02,             /*   Collection (Logical) */                                         \
      0x85, 0x03,         /*     Report ID 3 */                                                \
      0x05, 0x09,         /*     Usage Page (Button) */                                        \
      0x19, 0x01,         /*     Usage Minimum (1) */                                          \
      0x29, 0x02,         /*     Usage Maximum (2) */                                          \
      0x15, 0x00,         /*     Logical Minimum (0) */                                        \
      0x25, 0x01,         /*     Logical Maximum (1) */                                        \
      0x35, 0x00,         /*     Physical Minimum (0) */                                       \
      0x45, 0x01,         /*     Physical Maximum (1) */                                       \
      0x75, 0x01,         /*     Report Size (1) */                                            \
      0x95, 0x02,         /*     Report Count (2) */                                           \
      0x81, 0x02,         /*     Input (Data, Var, Abs) */                                     \
      0x95, 0x0E,         /*     Report Count (14) */                                          \
      0x81, 0x03,         /*     Input (Const, Var, Abs): padding */                           \
      0xC0,               /*   End Collection */                                               \
      0xA1, 0x02,         /*   Collection (Logical) */                                         \
      0x85, 0x04,         /*     Report ID 4 */                                                \
      0x05, 0x08,         /*     Usage Page (LED) */                                           \
      0x09, 0x4B,         /*     Usage (Generic Indicator) */                                  \
      0x15, 0x00, 0x25, 0x01, /* Logical 0..1 */                                               \
      0x95, 0x01, 0x75, 0x01, /* Report Count 1, Size 1 */                                     \
      0x91, 0x02,         /*     Output (Data, Var, Abs) */                                    \
      0x95, 0x01, 0x75, 0x07, /* Report Count 1, Size 7 */                                     \
      0x91, 0x03,         /*     Output (Const): padding */                                    \
      0xC0                /*   End Collection */

#define PD_SPACEMOUSE_AXIS_GLOBALS                                                             \
  0x16, 0xA2, 0xFE,       /* Logical Minimum (-350) */                                         \
      0x26, 0x5E, 0x01,   /* Logical Maximum (350) */                                          \
      0x36, 0x88, 0xFA,   /* Physical Minimum (-1400) */                                       \
      0x46, 0x78, 0x05,   /* Physical Maximum (1400) */                                        \
      0x55, 0x0C,         /* Unit Exponent (-4) */                                             \
      0x65, 0x11          /* Unit (SI linear: cm) */

constexpr uint8_t kSplit[] = {
    0x05, 0x01,         // Usage Page (Generic Desktop)
    0x09, 0x08,         // Usage (Multi-axis Controller)
    0xA1, 0x01,         // Collection (Application)
    0xA1, 0x00,         //   Collection (Physical)
    0x85, 0x01,         //     Report ID 1
    PD_SPACEMOUSE_AXIS_GLOBALS,
    0x09, 0x30, 0x09, 0x31, 0x09, 0x32,   // Usage X, Y, Z
    0x75, 0x10,         //     Report Size (16)
    0x95, 0x03,         //     Report Count (3)
    0x81, 0x06,         //     Input (Data, Var, Rel)
    0xC0,               //   End Collection
    0xA1, 0x00,         //   Collection (Physical)
    0x85, 0x02,         //     Report ID 2
    0x09, 0x33, 0x09, 0x34, 0x09, 0x35,   // Usage Rx, Ry, Rz
    0x75, 0x10, 0x95, 0x03,
    0x81, 0x06,         //     Input (Data, Var, Rel)
    0xC0,               //   End Collection
    PD_SPACEMOUSE_BUTTONS_AND_LED,
    0x06, 0x00, 0xFF,   //   Usage Page (Vendor 0xFF00)
    0x09, 0x01,         //   Usage (1)
    0xA1, 0x02,         //   Collection (Logical)
    0x15, 0x80, 0x25, 0x7F, 0x75, 0x08,   // Logical -128..127, Size 8
    0x09, 0x3A,         //     Usage (0x3A)
    0xA1, 0x02,         //     Collection (Logical)
    0x85, 0x05, 0x09, 0x20, 0x95, 0x01, 0xB1, 0x02,   // Report 5: Feature
    0xC0,
    0xA1, 0x02,
    0x85, 0x06, 0x09, 0x21, 0x95, 0x01, 0xB1, 0x02,   // Report 6: Feature
    0xC0,
    0xC0,               //   End Collection
    0xC0,               // End Collection
};

constexpr uint8_t kCombined[] = {
    0x05, 0x01,         // Usage Page (Generic Desktop)
    0x09, 0x08,         // Usage (Multi-axis Controller)
    0xA1, 0x01,         // Collection (Application)
    0xA1, 0x00,         //   Collection (Physical)
    0x85, 0x01,         //     Report ID 1
    PD_SPACEMOUSE_AXIS_GLOBALS,
    0x09, 0x30, 0x09, 0x31, 0x09, 0x32, 0x09, 0x33, 0x09, 0x34, 0x09, 0x35,   // X Y Z Rx Ry Rz
    0x75, 0x10,         //     Report Size (16)
    0x95, 0x06,         //     Report Count (6)
    0x81, 0x02,         //     Input (Data, Var, Abs)
    0xC0,               //   End Collection
    PD_SPACEMOUSE_BUTTONS_AND_LED,
    0xC0,               // End Collection
};

#undef PD_SPACEMOUSE_BUTTONS_AND_LED
#undef PD_SPACEMOUSE_AXIS_GLOBALS

}  // namespace

std::span<const KnownDevice> known_logitech_devices() { return kLogitech; }

bool is_3dconnexion(uint16_t vendor_id, uint16_t product_id) {
  if (vendor_id == k3DconnexionVendorId) return true;
  return std::any_of(kLogitech.begin(), kLogitech.end(),
                     [&](const KnownDevice& d) { return d.vendor_id == vendor_id && d.product_id == product_id; });
}

std::span<const uint8_t> split_report_descriptor() { return kSplit; }
std::span<const uint8_t> combined_report_descriptor() { return kCombined; }

}  // namespace pd::fw::spacemouse
