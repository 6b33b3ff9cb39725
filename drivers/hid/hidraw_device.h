#pragma once
// Linux hidraw node (/dev/hidrawN). Thin for now: open, read with a timeout, write.
// Enumeration and replug via hidapi come with the master issue.
#include <memory>

#include "drivers/hid/hid_device.h"

namespace pd::drivers {

class HidrawDevice final : public HidDevice {
 public:
  static std::expected<std::unique_ptr<HidrawDevice>, std::string> open(const std::string& path);
  ~HidrawDevice() override;
  std::expected<std::optional<std::vector<uint8_t>>, std::string> read(std::chrono::milliseconds timeout) override;
  std::expected<void, std::string> write(std::span<const uint8_t> report) override;
  std::string name() const override { return path_; }

 private:
  HidrawDevice(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  int fd_;
  std::string path_;
};

}  // namespace pd::drivers
