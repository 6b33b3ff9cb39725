// The real Linux transports, as far as this kernel allows without vcan or uhid (the QEMU
// guest tests in tests/kernel/ have those): clear errors for missing and wrong devices.
#include <gtest/gtest.h>

#include <linux/videodev2.h>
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


// v4l2-ctl's fcc2s is the oracle: 7 bits a character, and -BE for the big-endian variants.
TEST(V4l2Text, FourccsAndIntervalsReadAsV4l2CtlPrintsThem) {
  EXPECT_EQ(fourcc_text(V4L2_PIX_FMT_YUYV), "YUYV");
  EXPECT_EQ(fourcc_text(V4L2_PIX_FMT_Y16_BE), "Y16 -BE");
  EXPECT_EQ(fourcc_text(V4L2_PIX_FMT_ARGB555X), "AR15-BE");
  EXPECT_EQ(fourcc_text(V4L2_PIX_FMT_GREY), "GREY");
  EXPECT_EQ(fourcc_text(V4L2_PIX_FMT_Y10), "Y10 ");
  EXPECT_EQ(fourcc_text(0x00434241), "ABC");   // a 0 byte ends it, as printf's %s ends v4l2-ctl's
  EXPECT_EQ(format_flags_text(V4L2_PIX_FMT_YUYV, 0x1e0), "csc-colorspace, csc-ycbcr, csc-quantization, csc-xfer-func");
  EXPECT_EQ(format_flags_text(V4L2_PIX_FMT_HSV24, 0xe0), "csc-colorspace, csc-hsv, csc-xfer-func");
  EXPECT_EQ(format_flags_text(V4L2_PIX_FMT_MJPEG, 0x1 | 0x10000), "compressed, 0x00010000");
  V4l2Interval step{V4l2Interval::Kind::stepwise, 1, 60, 1, 1, 1, 100};
  EXPECT_EQ(interval_range_text(step), "Stepwise 0.017s - 1.000s with step 0.010s (1.000-60.000 fps)");
  V4l2Interval cont{V4l2Interval::Kind::continuous, 1, 60, 1, 1, 1, 1};
  EXPECT_EQ(interval_range_text(cont), "Continuous 0.017s - 1.000s (1.000-60.000 fps)");
  EXPECT_EQ(interval_range_text({V4l2Interval::Kind::discrete, 2, 25}), "Discrete 0.080s (12.500 fps)");
  EXPECT_EQ(interval_text(1, 30), "0.033s (30.000 fps)");
  EXPECT_EQ(interval_text(1001, 30000), "0.033s (29.970 fps)");
  EXPECT_EQ(interval_text(1, 0), "1/0 (not an interval)");
}

// The matrix and range a YUYV frame is decoded with follow what the driver reports, with the
// defaults resolved as videodev2.h's V4L2_MAP_YCBCR_ENC_DEFAULT / V4L2_MAP_QUANTIZATION_DEFAULT.
TEST(V4l2Text, TheYcbcrMatrixAndRangeFollowTheReportedColorspace) {
  using E = YcbcrEncoding;
  EXPECT_EQ(ycbcr_format_of(V4L2_COLORSPACE_SRGB, V4L2_YCBCR_ENC_DEFAULT, V4L2_QUANTIZATION_DEFAULT),
            (YcbcrFormat{E::Bt601, false}));
  EXPECT_EQ(ycbcr_format_of(V4L2_COLORSPACE_SMPTE170M, V4L2_YCBCR_ENC_DEFAULT, V4L2_QUANTIZATION_DEFAULT),
            (YcbcrFormat{E::Bt601, false}));
  EXPECT_EQ(ycbcr_format_of(V4L2_COLORSPACE_REC709, V4L2_YCBCR_ENC_DEFAULT, V4L2_QUANTIZATION_DEFAULT),
            (YcbcrFormat{E::Bt709, false}));
  EXPECT_EQ(ycbcr_format_of(V4L2_COLORSPACE_DCI_P3, V4L2_YCBCR_ENC_DEFAULT, V4L2_QUANTIZATION_DEFAULT),
            (YcbcrFormat{E::Bt709, false}));
  EXPECT_EQ(ycbcr_format_of(V4L2_COLORSPACE_BT2020, V4L2_YCBCR_ENC_DEFAULT, V4L2_QUANTIZATION_DEFAULT),
            (YcbcrFormat{E::Bt2020, false}));
  EXPECT_EQ(ycbcr_format_of(V4L2_COLORSPACE_SMPTE240M, V4L2_YCBCR_ENC_DEFAULT, V4L2_QUANTIZATION_DEFAULT),
            (YcbcrFormat{E::Smpte240m, false}));
  EXPECT_EQ(ycbcr_format_of(V4L2_COLORSPACE_JPEG, V4L2_YCBCR_ENC_DEFAULT, V4L2_QUANTIZATION_DEFAULT),
            (YcbcrFormat{E::Bt601, true}));
  // What the driver says overrides the defaults.
  EXPECT_EQ(ycbcr_format_of(V4L2_COLORSPACE_SRGB, V4L2_YCBCR_ENC_709, V4L2_QUANTIZATION_FULL_RANGE),
            (YcbcrFormat{E::Bt709, true}));
  EXPECT_EQ(ycbcr_format_of(V4L2_COLORSPACE_REC709, V4L2_YCBCR_ENC_601, V4L2_QUANTIZATION_LIM_RANGE),
            (YcbcrFormat{E::Bt601, false}));
  // xvYCC is limited range whatever the field says (vivid, told full range, still encodes it so).
  EXPECT_EQ(ycbcr_format_of(V4L2_COLORSPACE_SRGB, V4L2_YCBCR_ENC_XV709, V4L2_QUANTIZATION_FULL_RANGE),
            (YcbcrFormat{E::Bt709, false}));
  EXPECT_EQ(ycbcr_format_of(V4L2_COLORSPACE_SRGB, V4L2_YCBCR_ENC_XV601, V4L2_QUANTIZATION_FULL_RANGE),
            (YcbcrFormat{E::Bt601, false}));
}

}  // namespace
}  // namespace pd::drivers
