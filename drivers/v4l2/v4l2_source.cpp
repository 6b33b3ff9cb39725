#include "drivers/v4l2/v4l2_source.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

namespace pd::drivers {
namespace {

int xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do r = ::ioctl(fd, request, arg);
  while (r < 0 && errno == EINTR);
  return r;
}

std::string ioctl_error(const std::string& path, const char* name) {
  return fmt::format("{}: {}: {}{}", path, name, std::strerror(errno), errno == ENODEV ? " (the device is gone)" : "");
}

std::string text(const uint8_t* s, size_t n) { return std::string(reinterpret_cast<const char*>(s), strnlen(reinterpret_cast<const char*>(s), n)); }

std::vector<V4l2Interval> enum_intervals(int fd, uint32_t fourcc, int width, int height) {
  std::vector<V4l2Interval> out;
  for (uint32_t k = 0;; ++k) {
    v4l2_frmivalenum e{};
    e.index = k;
    e.pixel_format = fourcc;
    e.width = static_cast<uint32_t>(width);
    e.height = static_cast<uint32_t>(height);
    if (xioctl(fd, VIDIOC_ENUM_FRAMEINTERVALS, &e) < 0) break;
    V4l2Interval i;
    if (e.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
      i.numerator = e.discrete.numerator;
      i.denominator = e.discrete.denominator;
      out.push_back(i);
      continue;
    }
    // A range is the only entry (index 0).
    i.kind = e.type == V4L2_FRMIVAL_TYPE_STEPWISE ? V4l2Interval::Kind::stepwise : V4l2Interval::Kind::continuous;
    i.numerator = e.stepwise.min.numerator, i.denominator = e.stepwise.min.denominator;
    i.max_numerator = e.stepwise.max.numerator, i.max_denominator = e.stepwise.max.denominator;
    i.step_numerator = e.stepwise.step.numerator, i.step_denominator = e.stepwise.step.denominator;
    out.push_back(i);
    break;
  }
  return out;
}

std::vector<V4l2Format> enum_formats(int fd) {
  std::vector<V4l2Format> out;
  for (uint32_t i = 0;; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd, VIDIOC_ENUM_FMT, &d) < 0) break;
    V4l2Format f;
    f.fourcc = d.pixelformat;
    f.description = text(d.description, sizeof(d.description));
    f.flags = d.flags;
    for (uint32_t k = 0;; ++k) {
      v4l2_frmsizeenum s{};
      s.index = k;
      s.pixel_format = d.pixelformat;
      if (xioctl(fd, VIDIOC_ENUM_FRAMESIZES, &s) < 0) break;
      V4l2FrameSize size;
      if (s.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
        size.width = static_cast<int>(s.discrete.width);
        size.height = static_cast<int>(s.discrete.height);
        f.sizes.emplace_back(size.width, size.height);
      } else {
        size.kind = s.type == V4L2_FRMSIZE_TYPE_STEPWISE ? V4l2FrameSize::Kind::stepwise : V4l2FrameSize::Kind::continuous;
        size.width = static_cast<int>(s.stepwise.min_width), size.height = static_cast<int>(s.stepwise.min_height);
        size.max_width = static_cast<int>(s.stepwise.max_width), size.max_height = static_cast<int>(s.stepwise.max_height);
        size.step_width = static_cast<int>(s.stepwise.step_width), size.step_height = static_cast<int>(s.stepwise.step_height);
      }
      size.intervals = enum_intervals(fd, d.pixelformat, size.width, size.height);
      f.frame_sizes.push_back(std::move(size));
      if (s.type != V4L2_FRMSIZE_TYPE_DISCRETE) break;   // a range is the only entry
    }
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace

std::string fourcc_text(uint32_t f) {
  // v4l2-ctl's fcc2s: each byte's low 7 bits, then -BE for V4L2_PIX_FMT_FLAG_BE... (bit 31).
  // A 0 byte ends the text there, as printf's %s ends v4l2-ctl's.
  std::string s;
  for (int i = 0; i < 4; ++i) s += static_cast<char>((f >> (8 * i)) & 0x7F);
  if (f & (1u << 31)) s += "-BE";
  return s.substr(0, s.find('\0'));
}

std::string interval_text(uint32_t numerator, uint32_t denominator) {
  if (denominator == 0) return fmt::format("{}/0 (not an interval)", numerator);
  const double s = static_cast<double>(numerator) / denominator;
  return numerator ? fmt::format("{:.3f}s ({:.3f} fps)", s, 1.0 / s) : fmt::format("{:.3f}s", s);
}

std::string interval_range_text(const V4l2Interval& i) {
  auto secs = [](uint32_t n, uint32_t d) { return d ? fmt::format("{:.3f}s", static_cast<double>(n) / d) : std::string("?s"); };
  auto fps = [](uint32_t n, uint32_t d) { return n ? fmt::format("{:.3f}", static_cast<double>(d) / n) : std::string("?"); };
  switch (i.kind) {
    case V4l2Interval::Kind::discrete: return "Discrete " + interval_text(i.numerator, i.denominator);
    case V4l2Interval::Kind::stepwise:
      return fmt::format("Stepwise {} - {} with step {} ({}-{} fps)", secs(i.numerator, i.denominator),
                         secs(i.max_numerator, i.max_denominator), secs(i.step_numerator, i.step_denominator),
                         fps(i.max_numerator, i.max_denominator), fps(i.numerator, i.denominator));
    case V4l2Interval::Kind::continuous:
      return fmt::format("Continuous {} - {} ({}-{} fps)", secs(i.numerator, i.denominator),
                         secs(i.max_numerator, i.max_denominator), fps(i.max_numerator, i.max_denominator),
                         fps(i.numerator, i.denominator));
  }
  return "?";
}

std::string format_flags_text(uint32_t fourcc, uint32_t flags) {
  const bool hsv = fourcc == V4L2_PIX_FMT_HSV24 || fourcc == V4L2_PIX_FMT_HSV32;
  // v4l2-ctl's order (v4l2-info.cpp's table), which is not the bits' order.
  const std::pair<uint32_t, const char*> names[] = {
      {V4L2_FMT_FLAG_COMPRESSED, "compressed"},
      {V4L2_FMT_FLAG_EMULATED, "emulated"},
      {V4L2_FMT_FLAG_CONTINUOUS_BYTESTREAM, "continuous-bytestream"},
      {V4L2_FMT_FLAG_DYN_RESOLUTION, "dyn-resolution"},
      {V4L2_FMT_FLAG_ENC_CAP_FRAME_INTERVAL, "enc-cap-frame-interval"},
      {V4L2_FMT_FLAG_CSC_COLORSPACE, "csc-colorspace"},
      {V4L2_FMT_FLAG_CSC_YCBCR_ENC, hsv ? "csc-hsv" : "csc-ycbcr"},
      {V4L2_FMT_FLAG_CSC_QUANTIZATION, "csc-quantization"},
      {V4L2_FMT_FLAG_CSC_XFER_FUNC, "csc-xfer-func"},
  };
  std::string out;
  for (const auto& [bit, name] : names)
    if (flags & bit) {
      out += (out.empty() ? "" : ", ") + std::string(name);
      flags &= ~bit;
    }
  if (flags) out += (out.empty() ? "" : ", ") + fmt::format("0x{:08x}", flags);
  return out;
}

YcbcrFormat ycbcr_format_of(uint32_t colorspace, uint32_t ycbcr_enc, uint32_t quantization) {
  // V4L2_MAP_YCBCR_ENC_DEFAULT (videodev2.h): Rec. 709 and DCI-P3 sources use the 709 matrix,
  // BT.2020 its own, SMPTE 240M its own, everything else (JPEG, sRGB, 170M, ...) 601.
  if (ycbcr_enc == V4L2_YCBCR_ENC_DEFAULT)
    ycbcr_enc = (colorspace == V4L2_COLORSPACE_REC709 || colorspace == V4L2_COLORSPACE_DCI_P3) ? V4L2_YCBCR_ENC_709
                : colorspace == V4L2_COLORSPACE_BT2020                                        ? V4L2_YCBCR_ENC_BT2020
                : colorspace == V4L2_COLORSPACE_SMPTE240M                                     ? V4L2_YCBCR_ENC_SMPTE240M
                                                                                              : V4L2_YCBCR_ENC_601;
  YcbcrFormat out;
  switch (ycbcr_enc) {
    case V4L2_YCBCR_ENC_709:
    case V4L2_YCBCR_ENC_XV709: out.encoding = YcbcrEncoding::Bt709; break;
    case V4L2_YCBCR_ENC_BT2020:
    case V4L2_YCBCR_ENC_BT2020_CONST_LUM: out.encoding = YcbcrEncoding::Bt2020; break;
    case V4L2_YCBCR_ENC_SMPTE240M: out.encoding = YcbcrEncoding::Smpte240m; break;
    default: out.encoding = YcbcrEncoding::Bt601; break;
  }
  // V4L2_MAP_QUANTIZATION_DEFAULT for Y'CbCr: full range for the JPEG colorspace, else limited.
  if (quantization == V4L2_QUANTIZATION_DEFAULT)
    quantization = colorspace == V4L2_COLORSPACE_JPEG ? V4L2_QUANTIZATION_FULL_RANGE : V4L2_QUANTIZATION_LIM_RANGE;
  // xvYCC is limited range by definition (its extended gamut lives in the codes outside
  // 16-235), whatever the quantization field says; vivid encodes it so.
  out.full_range = quantization == V4L2_QUANTIZATION_FULL_RANGE && ycbcr_enc != V4L2_YCBCR_ENC_XV601 &&
                   ycbcr_enc != V4L2_YCBCR_ENC_XV709;
  return out;
}

std::optional<PixelFormat> pixel_format_of(uint32_t fourcc) {
  switch (fourcc) {
    case V4L2_PIX_FMT_YUYV: return PixelFormat::Yuyv;
    case V4L2_PIX_FMT_MJPEG:
    case V4L2_PIX_FMT_JPEG: return PixelFormat::Mjpeg;
    case V4L2_PIX_FMT_RGB24: return PixelFormat::Rgb24;
    case V4L2_PIX_FMT_GREY: return PixelFormat::Grey;
  }
  return std::nullopt;
}

std::expected<std::string, std::string> camera_udev_rule(const std::string& node, const std::string& sysfs_root) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path real = fs::exists(node, ec) ? fs::canonical(node, ec) : fs::path(node);
  const std::string name = real.filename().string();
  if (!name.starts_with("video")) return std::unexpected(fmt::format("{}: not a /dev/videoN node", node));
  fs::path dir = fs::canonical(fs::path(sysfs_root) / "class/video4linux" / name / "device", ec);
  if (ec) return std::unexpected(fmt::format("{}: no {} in sysfs", node, (fs::path(sysfs_root) / "class/video4linux" / name).string()));
  auto read = [](const fs::path& p) {
    std::ifstream in(p);
    std::string v;
    std::getline(in, v);
    while (!v.empty() && (v.back() == '\n' || v.back() == ' ')) v.pop_back();
    return v;
  };
  // The USB device is the first ancestor with idVendor (the node hangs off an interface).
  for (int up = 0; up < 6 && !dir.empty() && dir != dir.root_path(); ++up, dir = dir.parent_path()) {
    if (!fs::exists(dir / "idVendor") || !fs::exists(dir / "idProduct")) continue;
    const std::string vid = read(dir / "idVendor"), pid = read(dir / "idProduct");
    const std::string serial = fs::exists(dir / "serial") ? read(dir / "serial") : "";
    const std::string product = fs::exists(dir / "product") ? read(dir / "product") : "camera";
    auto hex4 = [](const std::string& h) { return h.size() == 4 && h.find_first_not_of("0123456789abcdef") == std::string::npos; };
    if (!hex4(vid) || !hex4(pid)) return std::unexpected(fmt::format("{}: unreadable USB ids '{}:{}'", node, vid, pid));
    const bool safe_serial = !serial.empty() && serial.find_first_of("\"*?[]\\") == std::string::npos;
    return fmt::format(
        "# The elbow camera, {} ({}:{}{}), as /dev/pd-camera for group video.\n"
        "# Written by pd-diag camera udev-rule {}. Install:\n"
        "#   pd-diag camera udev-rule {} | sudo tee /etc/udev/rules.d/71-pd-camera.rules\n"
        "#   sudo udevadm control --reload && sudo udevadm trigger\n"
        "SUBSYSTEM==\"video4linux\", ATTRS{{idVendor}}==\"{}\", ATTRS{{idProduct}}==\"{}\", {}ATTR{{index}}==\"0\", "
        "SYMLINK+=\"pd-camera\", GROUP=\"video\", MODE=\"0660\"\n",
        product, vid, pid, safe_serial ? ", serial " + serial : "", node, node, vid, pid,
        safe_serial ? fmt::format("ATTRS{{serial}}==\"{}\", ", serial) : "");
  }
  return std::unexpected(fmt::format("{}: not a USB camera (no USB device above {} in sysfs); name it by its "
                                     "driver instead", node, fs::canonical(fs::path(sysfs_root) / "class/video4linux" / name / "device", ec).string()));
}

std::string resolve_v4l2_name(const std::string& name) {
  if (name.find('/') != std::string::npos) return name;
  return "/dev/v4l/by-id/" + name;   // a udev symlink to the current /dev/videoN
}

std::expected<V4l2Info, std::string> query_v4l2(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0)
    return std::unexpected(fmt::format("{}: open: {}{}", path, std::strerror(errno),
                                       errno == EACCES ? " (join group video, or install udev/71-pd-camera.rules)" : ""));
  struct Close {
    int fd;
    ~Close() { ::close(fd); }
  } close_fd{fd};
  v4l2_capability cap{};
  if (xioctl(fd, VIDIOC_QUERYCAP, &cap) < 0) return std::unexpected(ioctl_error(path, "VIDIOC_QUERYCAP"));
  V4l2Info info;
  info.path = path;
  info.driver = text(cap.driver, sizeof(cap.driver));
  info.card = text(cap.card, sizeof(cap.card));
  info.bus = text(cap.bus_info, sizeof(cap.bus_info));
  // device_caps describe this node; capabilities the whole physical device.
  info.capabilities = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  info.capture = info.capabilities & V4L2_CAP_VIDEO_CAPTURE;
  info.streaming = info.capabilities & V4L2_CAP_STREAMING;
  if (info.capture) info.formats = enum_formats(fd);
  return info;
}

std::expected<std::unique_ptr<V4l2Source>, std::string> V4l2Source::open(const std::string& path,
                                                                       const V4l2Request& request) {
  auto info = query_v4l2(path);
  if (!info) return std::unexpected(info.error());
  if (!info->capture) return std::unexpected(fmt::format("{}: not a video capture device ({}, {})", path, info->driver, info->card));
  if (!info->streaming) return std::unexpected(fmt::format("{}: cannot stream (no V4L2_CAP_STREAMING)", path));
  uint32_t chosen = 0;
  for (PixelFormat want : request.formats) {
    for (const auto& f : info->formats)
      if (pixel_format_of(f.fourcc) == want) {
        chosen = f.fourcc;
        break;
      }
    if (chosen) break;
  }
  if (!chosen) {
    std::string offered;
    for (const auto& f : info->formats) offered += (offered.empty() ? "" : ", ") + fourcc_text(f.fourcc);
    return std::unexpected(fmt::format("{}: offers no format this build decodes (it offers {}; we decode YUYV, MJPG, RGB3, GREY)",
                                       path, offered.empty() ? "none" : offered));
  }
  const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return std::unexpected(fmt::format("{}: open: {}", path, std::strerror(errno)));
  std::unique_ptr<V4l2Source> s(new V4l2Source(fd, path));

  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = static_cast<uint32_t>(request.width);
  fmt.fmt.pix.height = static_cast<uint32_t>(request.height);
  fmt.fmt.pix.pixelformat = chosen;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (xioctl(fd, VIDIOC_S_FMT, &fmt) < 0) return std::unexpected(ioctl_error(path, "VIDIOC_S_FMT"));
  // The driver may adjust any of it: take what it says, not what was asked.
  auto format = pixel_format_of(fmt.fmt.pix.pixelformat);
  if (!format)
    return std::unexpected(fmt::format("{}: VIDIOC_S_FMT: the driver chose {}, which this build does not decode", path,
                                       fourcc_text(fmt.fmt.pix.pixelformat)));
  if (fmt.fmt.pix.field != V4L2_FIELD_NONE && fmt.fmt.pix.field != V4L2_FIELD_ANY)
    return std::unexpected(fmt::format("{}: VIDIOC_S_FMT: interlaced field order {} (progressive needed)", path, fmt.fmt.pix.field));
  s->width_ = static_cast<int>(fmt.fmt.pix.width);
  s->height_ = static_cast<int>(fmt.fmt.pix.height);
  s->stride_ = static_cast<int>(fmt.fmt.pix.bytesperline);
  s->fourcc_ = fmt.fmt.pix.pixelformat;
  s->format_ = *format;
  // Which matrix and range the Y'CbCr values are in: the driver says (a Rec. 709 HDMI source is
  // not a UVC webcam); ycbcr_enc and quantization are in the single-planar format since 3.19.
  s->colorspace_ = fmt.fmt.pix.colorspace;
  s->ycbcr_ = ycbcr_format_of(fmt.fmt.pix.colorspace, fmt.fmt.pix.ycbcr_enc, fmt.fmt.pix.quantization);

  v4l2_requestbuffers req{};
  req.count = static_cast<uint32_t>(request.buffers);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd, VIDIOC_REQBUFS, &req) < 0) return std::unexpected(ioctl_error(path, "VIDIOC_REQBUFS"));
  if (req.count < 2) return std::unexpected(fmt::format("{}: VIDIOC_REQBUFS: only {} buffer(s) granted", path, req.count));
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(fd, VIDIOC_QUERYBUF, &b) < 0) return std::unexpected(ioctl_error(path, "VIDIOC_QUERYBUF"));
    void* p = ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, b.m.offset);
    if (p == MAP_FAILED) return std::unexpected(fmt::format("{}: mmap buffer {}: {}", path, i, std::strerror(errno)));
    s->buffers_.push_back({p, b.length});
    if (xioctl(fd, VIDIOC_QBUF, &b) < 0) return std::unexpected(ioctl_error(path, "VIDIOC_QBUF"));
  }
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd, VIDIOC_STREAMON, &type) < 0) return std::unexpected(ioctl_error(path, "VIDIOC_STREAMON"));
  s->streaming_ = true;
  return s;
}

V4l2Source::~V4l2Source() {
  if (streaming_) {
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd_, VIDIOC_STREAMOFF, &type);
  }
  for (const Mapped& m : buffers_) ::munmap(m.start, m.length);
  ::close(fd_);
}

std::expected<std::optional<FrameBuffer>, std::string> V4l2Source::dequeue(std::chrono::milliseconds timeout) {
  pollfd p{fd_, POLLIN, 0};
  const int r = ::poll(&p, 1, static_cast<int>(timeout.count()));
  if (r < 0) return std::unexpected(fmt::format("{}: poll: {}", path_, std::strerror(errno)));
  if (r == 0) return std::optional<FrameBuffer>{};
  if (p.revents & (POLLERR | POLLHUP | POLLNVAL))
    return std::unexpected(fmt::format("{}: disconnected (poll revents 0x{:x})", path_, p.revents));
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_, VIDIOC_DQBUF, &b) < 0) {
    if (errno == EAGAIN) return std::optional<FrameBuffer>{};
    return std::unexpected(ioctl_error(path_, "VIDIOC_DQBUF"));
  }
  // Whatever happens to this buffer, it goes back to the driver.
  struct Requeue {
    int fd;
    v4l2_buffer* b;
    ~Requeue() { xioctl(fd, VIDIOC_QBUF, b); }
  } requeue{fd_, &b};
  if (b.index >= buffers_.size()) return std::unexpected(fmt::format("{}: VIDIOC_DQBUF: buffer index {} of {}", path_, b.index, buffers_.size()));
  if (b.flags & V4L2_BUF_FLAG_ERROR) {
    ++counters_.error_buffers;
    return std::optional<FrameBuffer>{};
  }
  if ((b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
    ++counters_.bad_timestamps;
    return std::unexpected(fmt::format("{}: frame {}: timestamp not from the monotonic clock (flags 0x{:x}); "
                                       "capture times would not match the arm's", path_, b.sequence, b.flags));
  }
  FrameBuffer f;
  f.width = width_;
  f.height = height_;
  f.stride = stride_;
  f.format = format_;
  f.sequence = b.sequence;
  // CLOCK_MONOTONIC is steady_clock's clock on Linux.
  f.capture_time = TimePoint(std::chrono::seconds(b.timestamp.tv_sec) + std::chrono::microseconds(b.timestamp.tv_usec));
  f.timestamp_at_end_of_frame = (b.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_EOF;
  f.ycbcr = ycbcr_;
  const size_t used = std::min<size_t>(b.bytesused, buffers_[b.index].length);
  const auto* data = static_cast<const uint8_t*>(buffers_[b.index].start);
  f.bytes.assign(data, data + used);
  ++counters_.frames;
  return std::optional<FrameBuffer>{std::move(f)};
}

}  // namespace pd::drivers
