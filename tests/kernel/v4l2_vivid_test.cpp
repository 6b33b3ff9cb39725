// The V4L2 backend against a real kernel: vivid, the kernel's virtual video test driver, in
// the QEMU guest (the host kernel has no vivid). The backend must find a capture device,
// negotiate a format and read back what the driver chose, stream mmap buffers with monotonic
// timestamps and contiguous sequence numbers, and decode every format it takes.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>

#include <filesystem>

#include "drivers/camera/camera_connection.h"
#include "drivers/camera/camera_driver.h"
#include "drivers/v4l2/v4l2_source.h"
#include "tests/kernel/vivid_node.h"

namespace pd::drivers {
namespace {

using namespace std::chrono_literals;

using test::vivid_capture_node;

TEST(V4l2OnVivid, QueriesTheDeviceAndItsFormats) {
  const std::string node = vivid_capture_node();
  ASSERT_FALSE(node.empty()) << "no vivid capture node";
  auto info = query_v4l2(node);
  ASSERT_TRUE(info) << info.error();
  EXPECT_FALSE(info->card.empty());
  bool yuyv = false;
  for (const auto& f : info->formats) yuyv |= fourcc_text(f.fourcc) == "YUYV";
  EXPECT_TRUE(yuyv);
}

TEST(V4l2OnVivid, StreamsYuyvWithMonotonicTimestampsAndContiguousSequences) {
  const std::string node = vivid_capture_node();
  ASSERT_FALSE(node.empty());
  V4l2Request req;
  req.formats = {PixelFormat::Yuyv};
  auto src = V4l2Source::open(node, req);
  ASSERT_TRUE(src) << src.error();
  EXPECT_EQ((*src)->format(), PixelFormat::Yuyv);
  EXPECT_EQ((*src)->width(), 640);
  EXPECT_EQ((*src)->height(), 480);
  EXPECT_GE((*src)->stride(), 640 * 2);
  EXPECT_GE((*src)->buffer_count(), 2u);
  CameraDriver cam(**src, 0);
  std::vector<Frame> frames;
  for (int i = 0; i < 200 && frames.size() < 12; ++i) {
    auto f = cam.next(200ms);
    ASSERT_TRUE(f) << f.error();
    if (*f) frames.push_back(std::move(**f));
  }
  ASSERT_EQ(frames.size(), 12u);
  const TimePoint now = Clock_t::now();
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].image.width, 640);
    EXPECT_EQ(frames[i].image.pixels.size(), 640u * 480u * 3u);
    // Capture times are on the steady clock: near now, increasing. (vivid stamps frames on its
    // ideal timeline, which under the emulated CPU can run ahead of the clock by a few frames.)
    EXPECT_LT(now - frames[i].capture_time, 5s) << i;
    EXPECT_GT(now - frames[i].capture_time, -1s) << i;
    if (i) {
      EXPECT_GT(frames[i].capture_time, frames[i - 1].capture_time) << i;
      EXPECT_EQ(frames[i].sequence, frames[i - 1].sequence + 1) << i;
    }
  }
  EXPECT_EQ(cam.counters().dropped, 0u);
  EXPECT_EQ((*src)->counters().bad_timestamps, 0u);
  // vivid's test pattern is not one flat colour.
  const auto& px = frames.back().image.pixels;
  EXPECT_NE(std::count(px.begin(), px.end(), px[0]), static_cast<long>(px.size()));
}

TEST(V4l2OnVivid, TakesTheSizeTheDriverChooses) {
  const std::string node = vivid_capture_node();
  ASSERT_FALSE(node.empty());
  V4l2Request req;
  req.width = 641;   // the webcam input offers discrete sizes only: the driver picks one
  req.height = 479;
  auto src = V4l2Source::open(node, req);
  ASSERT_TRUE(src) << src.error();
  EXPECT_TRUE((*src)->width() != 641 || (*src)->height() != 479);
  CameraDriver cam(**src, 0);
  std::optional<Frame> f;
  for (int i = 0; i < 50 && !f; ++i) {
    auto r = cam.next(200ms);
    ASSERT_TRUE(r) << r.error();
    if (*r) f = std::move(**r);
  }
  ASSERT_TRUE(f);
  EXPECT_EQ(f->image.width, (*src)->width());
  EXPECT_EQ(f->image.height, (*src)->height());
}

TEST(V4l2OnVivid, DecodesEveryFormatItOffersThatWeTake) {
  const std::string node = vivid_capture_node();
  ASSERT_FALSE(node.empty());
  auto info = query_v4l2(node);
  ASSERT_TRUE(info);
  int tried = 0;
  for (const auto& fmt : info->formats) {
    auto pf = pixel_format_of(fmt.fourcc);
    if (!pf) continue;
    V4l2Request req;
    req.formats = {*pf};
    auto src = V4l2Source::open(node, req);
    ASSERT_TRUE(src) << fourcc_text(fmt.fourcc) << ": " << src.error();
    CameraDriver cam(**src, 0);
    std::optional<Frame> f;
    for (int i = 0; i < 50 && !f; ++i) {
      auto r = cam.next(200ms);
      ASSERT_TRUE(r) << fourcc_text(fmt.fourcc) << ": " << r.error();
      if (*r) f = std::move(**r);
    }
    EXPECT_TRUE(f) << fourcc_text(fmt.fourcc);
    ++tried;
  }
  EXPECT_GE(tried, 2);   // vivid offers YUYV, RGB3 and GREY among others
}

// Presses one of vivid's test controls, found by name (their ids are vivid-private).
bool press_vivid_control(const std::string& node, const std::string& name) {
  const int fd = ::open(node.c_str(), O_RDWR | O_NONBLOCK);
  if (fd < 0) return false;
  bool done = false;
  v4l2_query_ext_ctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND;
  while (::ioctl(fd, VIDIOC_QUERY_EXT_CTRL, &q) == 0) {
    if (name == q.name) {
      v4l2_control c{q.id, 1};
      done = ::ioctl(fd, VIDIOC_S_CTRL, &c) == 0;
      break;
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND;
  }
  ::close(fd);
  return done;
}

TEST(V4l2OnVivid, ErrorBuffersAreSkippedAndADisconnectIsReportedAndReopened) {
  const std::string node = vivid_capture_node();
  ASSERT_FALSE(node.empty());
  SteadyClock clock;
  V4l2Source* current = nullptr;
  CameraConnection connection(
      [&]() -> std::expected<std::unique_ptr<FrameSource>, std::string> {
        auto s = V4l2Source::open(node, {});
        if (!s) return std::unexpected(s.error());
        current = s->get();
        return std::unique_ptr<FrameSource>(std::move(*s));
      },
      node, clock, 100ms);
  CameraDriver cam(connection, 0);
  auto frames_for = [&](int n, std::vector<std::string>* errors) {
    int got = 0;
    for (int i = 0; i < 100 && got < n; ++i) {
      auto f = cam.next(100ms);
      if (!f) {
        if (errors) errors->push_back(f.error());
        continue;
      }
      got += f->has_value();
    }
    return got;
  };
  ASSERT_EQ(frames_for(3, nullptr), 3);
  ASSERT_TRUE(press_vivid_control(node, "Inject V4L2_BUF_FLAG_ERROR"));
  ASSERT_EQ(frames_for(4, nullptr), 4);
  EXPECT_GE(current->counters().error_buffers, 1u);
  // vivid's Disconnect acts as an unplugged USB device until every handle is closed.
  ASSERT_TRUE(press_vivid_control(node, "Disconnect"));
  std::vector<std::string> errors;
  EXPECT_GE(frames_for(3, &errors), 3) << (errors.empty() ? "" : errors.front());
  ASSERT_GE(errors.size(), 1u);
  EXPECT_NE(errors.front().find("disconnected"), std::string::npos) << errors.front();
  EXPECT_EQ(connection.counters().disconnects, 1u);
  EXPECT_EQ(connection.counters().connects, 2u);
}

TEST(V4l2OnVivid, PdDiagCameraListsInfoAndGrabs) {
  const std::string node = vivid_capture_node();
  ASSERT_FALSE(node.empty());
  ASSERT_EQ(::access("/tools/pd-diag", X_OK), 0);
  const std::string script =
      "/tools/pd-diag camera list > /tmp/list.txt 2>/dev/null || exit 11; grep -q '^" + node + " *vivid' /tmp/list.txt || exit 12; "
      "/tools/pd-diag camera info " + node + " > /tmp/info.txt || exit 13; grep -q 'YUYV' /tmp/info.txt || exit 14; "
      "/tools/pd-diag camera grab " + node + " -n 2 --out /tmp/grab > /tmp/grab.txt 2>&1 || exit 15; "
      "[ -s /tmp/grab/frame_00000.png ] && [ -s /tmp/grab/frame_00001.png ] || exit 16";
  const int rc = std::system(script.c_str());
  ASSERT_TRUE(WIFEXITED(rc)) << rc;
  EXPECT_EQ(WEXITSTATUS(rc), 0) << "pd-diag camera failed at step " << WEXITSTATUS(rc);
}

TEST(V4l2OnVivid, ANodeThatIsNotACaptureDeviceIsRefusedByName) {
  auto a = V4l2Source::open("/dev/null", {});
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().find("/dev/null: VIDIOC_QUERYCAP"), std::string::npos) << a.error();
}

}  // namespace
}  // namespace pd::drivers
