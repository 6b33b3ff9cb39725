#pragma once
// The real camera backend: a V4L2 capture device, streamed through mmap buffers in the
// kernel's documented sequence (QUERYCAP, ENUM_FMT, S_FMT and read back, REQBUFS, QUERYBUF +
// mmap, QBUF, STREAMON, then poll + DQBUF/QBUF). Only monotonic timestamps are accepted (the
// steady clock's); buffers the driver flags as errors are skipped and counted; ENODEV or
// POLLERR/POLLHUP is an unplugged device. Errors name the ioctl and the errno text.
#include <memory>
#include <string>
#include <vector>

#include "drivers/camera/frame_source.h"

namespace pd::drivers {

struct V4l2Request {
  int width = 640, height = 480;
  // Preferred formats, first first; the first one the device lists is used.
  std::vector<PixelFormat> formats = {PixelFormat::Yuyv, PixelFormat::Mjpeg, PixelFormat::Rgb24, PixelFormat::Grey};
  int buffers = 4;
};

struct V4l2Format {
  uint32_t fourcc = 0;
  std::string description;
  std::vector<std::pair<int, int>> sizes;   // discrete sizes; empty for stepwise/continuous
};

struct V4l2Info {
  std::string path, driver, card, bus;
  uint32_t capabilities = 0;
  bool capture = false, streaming = false;
  std::vector<V4l2Format> formats;
};

struct V4l2Counters {
  uint64_t frames = 0;
  uint64_t error_buffers = 0;   // flagged V4L2_BUF_FLAG_ERROR: skipped
  uint64_t bad_timestamps = 0;  // not monotonic: refused
};

std::string fourcc_text(uint32_t fourcc);
std::optional<PixelFormat> pixel_format_of(uint32_t fourcc);

// What a device is and offers, without streaming.
std::expected<V4l2Info, std::string> query_v4l2(const std::string& path);

// A udev rule that names this USB camera /dev/pd-camera (by vendor, product and serial when it
// has one) and gives group video access; fails for devices that are not on USB, naming why.
std::expected<std::string, std::string> camera_udev_rule(const std::string& node, const std::string& sysfs_root = "/sys");

// A device named by its /dev/v4l/by-id name (stable across replugging; resolved at each open),
// or a /dev/videoN path as it is.
std::string resolve_v4l2_name(const std::string& name);

class V4l2Source final : public FrameSource {
 public:
  static std::expected<std::unique_ptr<V4l2Source>, std::string> open(const std::string& path, const V4l2Request& request);
  ~V4l2Source() override;
  std::expected<std::optional<FrameBuffer>, std::string> dequeue(std::chrono::milliseconds timeout) override;
  std::string name() const override { return path_; }
  // What the driver chose (it may adjust the request).
  int width() const { return width_; }
  int height() const { return height_; }
  PixelFormat format() const { return format_; }
  uint32_t fourcc() const { return fourcc_; }
  int stride() const { return stride_; }
  size_t buffer_count() const { return buffers_.size(); }
  const V4l2Counters& counters() const { return counters_; }

 private:
  struct Mapped {
    void* start = nullptr;
    size_t length = 0;
  };
  V4l2Source(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  int fd_;
  std::string path_;
  int width_ = 0, height_ = 0, stride_ = 0;
  uint32_t fourcc_ = 0;
  PixelFormat format_ = PixelFormat::Yuyv;
  std::vector<Mapped> buffers_;
  bool streaming_ = false;
  V4l2Counters counters_;
};

}  // namespace pd::drivers
