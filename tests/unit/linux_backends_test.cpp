// The real Linux transports, as far as this kernel allows without vcan or uhid (the QEMU
// guest tests in tests/kernel/ have those): clear errors for missing and wrong devices.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>

#include "drivers/can/socketcan_bus.h"
#include "drivers/hid/hidapi_backend.h"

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

}  // namespace
}  // namespace pd::drivers
