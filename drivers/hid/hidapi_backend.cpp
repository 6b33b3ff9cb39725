#include "drivers/hid/hidapi_backend.h"

#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <cwchar>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <fmt/format.h>
#include <hidapi/hidapi.h>

#include "firmware_iface/hid_descriptor.h"

namespace pd::drivers {
namespace {

// wchar_t is UTF-32 on Linux.
std::string utf8(const wchar_t* w) {
  std::string out;
  if (!w) return out;
  for (; *w; ++w) {
    const auto c = static_cast<uint32_t>(*w);
    if (c < 0x80) {
      out += static_cast<char>(c);
    } else if (c < 0x800) {
      out += static_cast<char>(0xC0 | (c >> 6));
      out += static_cast<char>(0x80 | (c & 0x3F));
    } else if (c < 0x10000) {
      out += static_cast<char>(0xE0 | (c >> 12));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (c & 0x3F));
    } else if (c < 0x110000) {
      out += static_cast<char>(0xF0 | (c >> 18));
      out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (c & 0x3F));
    }
  }
  return out;
}

std::string device_error(hid_device* d) {
  const wchar_t* e = hid_error(d);
  std::string s = utf8(e);
  return s.empty() ? std::string("unknown hidapi error") : s;
}

class HidapiDevice final : public HidDevice {
 public:
  HidapiDevice(hid_device* d, std::string path, bool numbered_outputs)
      : d_(d), path_(std::move(path)), numbered_outputs_(numbered_outputs) {}
  ~HidapiDevice() override { hid_close(d_); }

  std::expected<std::optional<std::vector<uint8_t>>, std::string> read(std::chrono::milliseconds timeout) override {
    // The largest report a HID device may send (HID_MAX_BUFFER_SIZE in Linux).
    std::vector<uint8_t> buf(16384);
    const int n = hid_read_timeout(d_, buf.data(), buf.size(), static_cast<int>(timeout.count()));
    if (n < 0) {
      // hidapi reports a hangup on the node (the device went away) with no errno: "Success".
      const std::string e = device_error(d_);
      return std::unexpected(e == "Success" ? std::string("read: the device went away (hangup on the hidraw node)")
                                            : fmt::format("read: {}", e));
    }
    if (n == 0) return std::optional<std::vector<uint8_t>>{};
    buf.resize(static_cast<size_t>(n));
    return std::optional<std::vector<uint8_t>>{std::move(buf)};
  }

  std::expected<void, std::string> write(std::span<const uint8_t> report) override {
    // hidraw takes the report number first; 0 for devices whose output reports are not
    // numbered (Linux numbers each kind apart: a device may number its inputs only).
    std::vector<uint8_t> buf;
    if (!numbered_outputs_) buf.push_back(0);
    buf.insert(buf.end(), report.begin(), report.end());
    const int n = hid_write(d_, buf.data(), buf.size());
    if (n < 0) return std::unexpected(fmt::format("write: {}", device_error(d_)));
    return {};
  }

  std::expected<std::vector<uint8_t>, std::string> report_descriptor() override {
    return read_sysfs_report_descriptor(path_);
  }
  std::string name() const override { return path_; }

 private:
  hid_device* d_;
  std::string path_;
  bool numbered_outputs_;
};

std::atomic<int> g_backends{0};

std::expected<void, std::string> check_hidraw_node(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::unexpected(fmt::format("{}: open: {}", path, std::strerror(errno)));
  if (!S_ISCHR(st.st_mode)) return std::unexpected(fmt::format("{}: not a hidraw device (not a character device)", path));
  std::error_code ec;
  const auto subsystem = std::filesystem::canonical(
      fmt::format("/sys/dev/char/{}:{}/subsystem", major(st.st_rdev), minor(st.st_rdev)), ec);
  if (ec || subsystem.filename() != "hidraw")
    return std::unexpected(fmt::format("{}: not a hidraw device (character device {}:{} of subsystem '{}')", path,
                                       major(st.st_rdev), minor(st.st_rdev),
                                       ec ? std::string("unknown") : subsystem.filename().string()));
  return {};
}

}  // namespace

std::expected<std::vector<uint8_t>, std::string> read_sysfs_report_descriptor(const std::string& hidraw_path) {
  namespace fs = std::filesystem;
  const std::string node = fs::path(hidraw_path).filename().string();
  if (!node.starts_with("hidraw"))
    return std::unexpected(fmt::format("{}: not a hidraw node, so no sysfs report descriptor", hidraw_path));
  const fs::path sys = fs::path("/sys/class/hidraw") / node / "device" / "report_descriptor";
  std::ifstream in(sys, std::ios::binary);
  if (!in) return std::unexpected(fmt::format("{}: cannot read {}", hidraw_path, sys.string()));
  std::vector<uint8_t> d((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (d.empty()) return std::unexpected(fmt::format("{}: {} is empty", hidraw_path, sys.string()));
  return d;
}

std::expected<std::unique_ptr<HidapiBackend>, std::string> HidapiBackend::create() {
  if (g_backends++ == 0 && hid_init() != 0) {
    --g_backends;
    return std::unexpected(fmt::format("hidapi: hid_init failed: {}", device_error(nullptr)));
  }
  return std::unique_ptr<HidapiBackend>(new HidapiBackend());
}

HidapiBackend::~HidapiBackend() {
  if (--g_backends == 0) hid_exit();
}

std::expected<std::vector<HidDeviceInfo>, std::string> HidapiBackend::enumerate() {
  std::vector<HidDeviceInfo> out;
  hid_device_info* list = hid_enumerate(0, 0);
  for (const hid_device_info* d = list; d; d = d->next) {
    HidDeviceInfo i;
    i.path = d->path ? d->path : "";
    i.vendor_id = d->vendor_id;
    i.product_id = d->product_id;
    i.serial = utf8(d->serial_number);
    i.manufacturer = utf8(d->manufacturer_string);
    i.product = utf8(d->product_string);
    i.usage_page = d->usage_page;
    i.usage = d->usage;
    i.interface_number = d->interface_number;
    out.push_back(std::move(i));
  }
  hid_free_enumeration(list);
  return out;   // an empty list is not an error: no HID devices, or no /sys/class/hidraw
}

std::expected<std::unique_ptr<HidDevice>, std::string> HidapiBackend::open(const HidDeviceInfo& info) {
  if (::access(info.path.c_str(), F_OK) != 0)
    return std::unexpected(fmt::format("{}: open: {}", info.path, std::strerror(errno)));
  if (::access(info.path.c_str(), R_OK | W_OK) != 0)
    return std::unexpected(fmt::format("{}: open: {} (install udev/70-pd-hid.rules, then replug or "
                                       "'udevadm trigger'; or join group plugdev)",
                                       info.path, std::strerror(errno)));
  // hidapi 0.13.1 frees garbage when the node answers open() but not HIDIOCGRDESCSIZE (it
  // crashes on a FIFO): only hand it character devices of the hidraw subsystem.
  if (auto r = check_hidraw_node(info.path); !r) return std::unexpected(r.error());
  hid_device* d = hid_open_path(info.path.c_str());
  if (!d) return std::unexpected(fmt::format("{}: open: {}", info.path, device_error(nullptr)));
  bool numbered_outputs = false;
  if (auto desc = read_sysfs_report_descriptor(info.path))
    if (auto parsed = fw::hid::parse_descriptor(*desc)) numbered_outputs = parsed->numbered(fw::hid::ReportKind::output);
  return std::unique_ptr<HidDevice>(new HidapiDevice(d, info.path, numbered_outputs));
}

}  // namespace pd::drivers
