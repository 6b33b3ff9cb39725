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

// A frame interval (seconds = numerator / denominator) or a range of them, as
// VIDIOC_ENUM_FRAMEINTERVALS gives them.
struct V4l2Interval {
  enum class Kind : uint8_t { discrete, stepwise, continuous } kind = Kind::discrete;
  uint32_t numerator = 0, denominator = 0;             // discrete; the minimum of a range
  uint32_t max_numerator = 0, max_denominator = 0;     // ranges
  uint32_t step_numerator = 0, step_denominator = 0;   // ranges
};

// A frame size or a range of them (VIDIOC_ENUM_FRAMESIZES), with the intervals it offers.
struct V4l2FrameSize {
  enum class Kind : uint8_t { discrete, stepwise, continuous } kind = Kind::discrete;
  int width = 0, height = 0;                   // discrete; the minimum of a range
  int max_width = 0, max_height = 0, step_width = 0, step_height = 0;   // ranges
  std::vector<V4l2Interval> intervals;         // for a range: those at its minimum size
};

struct V4l2Format {
  uint32_t fourcc = 0;
  std::string description;
  uint32_t flags = 0;                       // V4L2_FMT_FLAG_* (compressed, emulated, ...)
  std::vector<std::pair<int, int>> sizes;   // discrete sizes; empty for stepwise/continuous
  std::vector<V4l2FrameSize> frame_sizes;   // every size the driver lists, with its intervals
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

// A fourcc as v4l2-ctl prints it: four characters (7 bits each), then "-BE" for the
// big-endian variants (bit 31), e.g. "YUYV", "Y16 -BE".
std::string fourcc_text(uint32_t fourcc);
// A frame interval as v4l2-ctl prints it, "0.033s (30.000 fps)".
std::string interval_text(uint32_t numerator, uint32_t denominator);
// An interval or a range of them as v4l2-ctl's print_frmival: "Discrete 0.033s (30.000 fps)",
// "Stepwise 0.017s - 1.000s with step 0.010s (1.000-60.000 fps)", "Continuous ...".
std::string interval_range_text(const V4l2Interval& interval);
// VIDIOC_ENUM_FMT's flags as v4l2-ctl names them ("compressed", "csc-colorspace", ...), joined
// by ", "; HSV formats' encoding flag is "csc-hsv"; unknown bits as 0x%08x.
std::string format_flags_text(uint32_t fourcc, uint32_t flags);
// The Y'CbCr matrix and range of a V4L2 format's colorspace, ycbcr_enc and quantization, the
// defaults resolved as the kernel's V4L2_MAP_YCBCR_ENC_DEFAULT and V4L2_MAP_QUANTIZATION_DEFAULT
// do. xvYCC 601/709 is its matrix at limited range, whatever the quantization field says (V4L2
// defines it so); BT.2020 constant luminance is decoded as BT.2020 (no camera here sends it).
YcbcrFormat ycbcr_format_of(uint32_t colorspace, uint32_t ycbcr_enc, uint32_t quantization);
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
  // The colorspace fields the driver reported for the chosen format, and how YUYV is decoded.
  uint32_t colorspace() const { return colorspace_; }
  YcbcrFormat ycbcr() const { return ycbcr_; }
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
  uint32_t colorspace_ = 0;
  YcbcrFormat ycbcr_{};
  PixelFormat format_ = PixelFormat::Yuyv;
  std::vector<Mapped> buffers_;
  bool streaming_ = false;
  V4l2Counters counters_;
};

}  // namespace pd::drivers
