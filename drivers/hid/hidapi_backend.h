#pragma once
// The real HID backend: hidapi's hidraw flavour (libhidapi-hidraw). hidapi enumerates through
// udev and sysfs and reads and writes /dev/hidrawN; the report descriptor comes from sysfs
// (hidapi 0.13, Debian 12's, has no call for it).
#include "drivers/hid/hid_device.h"

namespace pd::drivers {

class HidapiBackend final : public HidBackend {
 public:
  static std::expected<std::unique_ptr<HidapiBackend>, std::string> create();
  ~HidapiBackend() override;
  std::expected<std::vector<HidDeviceInfo>, std::string> enumerate() override;
  std::expected<std::unique_ptr<HidDevice>, std::string> open(const HidDeviceInfo& info) override;
  std::string name() const override { return "hidapi"; }

 private:
  HidapiBackend() = default;
};

// sysfs holds a hidraw node's descriptor at /sys/class/hidraw/hidrawN/device/report_descriptor.
std::expected<std::vector<uint8_t>, std::string> read_sysfs_report_descriptor(const std::string& hidraw_path);

}  // namespace pd::drivers
