// The real Linux transports, as far as this kernel allows without vcan or uhid (the QEMU
// guest tests in tests/kernel/ have those): clear errors for missing and wrong devices.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "drivers/can/socketcan_bus.h"
#include "drivers/hid/hidapi_backend.h"
#include "drivers/v4l2/v4l2_source.h"

namespace pd::drivers {
namespace {

TEST(SocketCanBus, AMissingInterfaceIsNamedWithWhatToDo) {
  auto bus = SocketCanBus::open("pdnocan0");
  ASSERT_FALSE(bus);
  EXPECT_NE(bus.error().find("pdnocan0"), std::string::npos) << bus.error();
  EXPECT_FALSE(SocketCanBus::open(""));
  EXPECT_FALSE(SocketCanBus::open("an-interface-name-far-too-long"));
}

TEST(SocketCanBus, ANameLongerThanIfnamsizIsRefusedByName) {
  // IFNAMSIZ is 16 with the terminating NUL: 15 characters is the longest name.
  auto bus = SocketCanBus::open("wamcan0-far-too-long");
  ASSERT_FALSE(bus);
  EXPECT_NE(bus.error().find("wamcan0-far-too-long"), std::string::npos) << bus.error();
  EXPECT_NE(bus.error().find("not a valid interface name"), std::string::npos) << bus.error();
}

TEST(SocketCanBus, AFilterWhoseIdDoesNotFitIsRefusedBeforeAnySocket) {
  SocketCanOptions options;
  options.filters = {{0x123, 0x7FF}, {0x800, 0x7FF}};
  auto bus = SocketCanBus::open("can0", options);
  ASSERT_FALSE(bus);
  EXPECT_NE(bus.error().find("filter 1"), std::string::npos) << bus.error();
  EXPECT_NE(bus.error().find("0x800"), std::string::npos) << bus.error();
}

TEST(HidapiBackend, EnumeratesWhatThereIsAndNamesAMissingNode) {
  auto backend = HidapiBackend::create();
  ASSERT_TRUE(backend) << backend.error();
  // This machine has no hidraw nodes; the list may be empty but enumerating must not fail.
  auto list = (*backend)->enumerate();
  ASSERT_TRUE(list) << list.error();
  HidDeviceInfo missing;
  missing.path = "/dev/hidraw-does-not-exist";
  auto d = (*backend)->open(missing);
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().find("/dev/hidraw-does-not-exist"), std::string::npos) << d.error();
}

TEST(HidapiBackend, ANodeThatIsNotHidrawIsRefusedByName) {
  const auto fifo = std::filesystem::temp_directory_path() / ("pd_hidraw_fifo_" + std::to_string(::getpid()));
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  struct Remove {
    std::filesystem::path p;
    ~Remove() { std::filesystem::remove(p); }
  } remove_fifo{fifo};
  auto backend = HidapiBackend::create();
  ASSERT_TRUE(backend) << backend.error();
  HidDeviceInfo info;
  info.path = fifo.string();
  auto d = (*backend)->open(info);
  ASSERT_FALSE(d);   // hidapi checks HIDIOCGRDESCSIZE, which a FIFO does not answer
  EXPECT_NE(d.error().find(fifo.string()), std::string::npos) << d.error();
}

TEST(HidapiBackend, TheSysfsDescriptorIsLookedUpOnlyForHidrawNodes) {
  auto a = read_sysfs_report_descriptor("/tmp/not-a-node");
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().find("not a hidraw node"), std::string::npos) << a.error();
  auto b = read_sysfs_report_descriptor("/dev/hidraw97");
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().find("/sys/class/hidraw/hidraw97/device/report_descriptor"), std::string::npos) << b.error();
}

TEST(CameraUdevRule, NamesAUsbCameraByItsIdsAndSerial) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("pd_sysfs_" + std::to_string(::getpid()));
  struct Remove {
    fs::path p;
    ~Remove() { fs::remove_all(p); }
  } remove_root{root};
  // sysfs as the kernel lays it out: the node's device is a USB interface under the USB device.
  const fs::path usb = root / "devices/pci0000:00/0000:00:14.0/usb1/1-2";
  fs::create_directories(usb / "1-2:1.0/video4linux/video0");
  auto put = [](const fs::path& p, const std::string& v) { std::ofstream(p) << v << "\n"; };
  put(usb / "idVendor", "046d");
  put(usb / "idProduct", "0825");
  put(usb / "serial", "A1B2C3");
  put(usb / "product", "C270 HD WEBCAM");
  fs::create_directories(root / "class/video4linux/video0");
  fs::create_directory_symlink(usb / "1-2:1.0", root / "class/video4linux/video0/device");
  auto rule = camera_udev_rule("/dev/video0", root.string());
  ASSERT_TRUE(rule) << rule.error();
  EXPECT_NE(rule->find("SUBSYSTEM==\"video4linux\", ATTRS{idVendor}==\"046d\", ATTRS{idProduct}==\"0825\", "
                       "ATTRS{serial}==\"A1B2C3\", ATTR{index}==\"0\", SYMLINK+=\"pd-camera\", GROUP=\"video\", MODE=\"0660\"\n"),
            std::string::npos) << *rule;
  EXPECT_NE(rule->find("C270 HD WEBCAM (046d:0825, serial A1B2C3)"), std::string::npos) << *rule;
  // Not on USB (vivid, a CSI sensor): refused, saying why.
  fs::create_directories(root / "devices/platform/vivid.0/video4linux/video1");
  fs::create_directories(root / "class/video4linux/video1");
  fs::create_directory_symlink(root / "devices/platform/vivid.0", root / "class/video4linux/video1/device");
  auto no = camera_udev_rule("/dev/video1", root.string());
  ASSERT_FALSE(no);
  EXPECT_NE(no.error().find("not a USB camera"), std::string::npos) << no.error();
  EXPECT_NE(camera_udev_rule("/dev/null", root.string()).error().find("not a /dev/videoN node"), std::string::npos);
}

}  // namespace
}  // namespace pd::drivers
