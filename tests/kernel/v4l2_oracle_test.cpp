// v4l-utils and vivid as the oracles, in the QEMU guest: `pd-diag camera info` must list the
// formats, sizes and frame intervals exactly as `v4l2-ctl --list-formats-ext` does, on each of
// vivid's inputs; and our YUYV decode of vivid's 100% colour bars must give the bars' colours
// in every colorspace, Y'CbCr encoding and quantization vivid offers.
// The 75% bars, not the 100% ones: full-range bars read as limited range clip back to 255/0 at
// 100%, and would hide the very error the test is for.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "drivers/camera/camera_driver.h"
#include "drivers/v4l2/v4l2_source.h"
#include "tests/kernel/vivid_node.h"

namespace pd::drivers {
namespace {

using namespace std::chrono_literals;

// vivid's private controls (drivers/media/test-drivers/vivid/vivid-ctrls.c, 6.1).
constexpr uint32_t kVividBase = 0x00f0f000;
constexpr uint32_t kTestPattern = kVividBase + 0, kOsdTextMode = kVividBase + 1;
constexpr uint32_t kColorspace = kVividBase + 25, kYcbcrEncoding = kVividBase + 27, kQuantization = kVividBase + 28;
constexpr int kPattern75Colorbar = 0, kOsdNone = 2;

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

int run(const std::string& script) {
  const int rc = std::system(script.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

// Sets a control through its own file descriptor (vivid keeps it for the next opener).
void set_control(const std::string& node, uint32_t id, int value) {
  const int fd = ::open(node.c_str(), O_RDWR);
  ASSERT_GE(fd, 0) << node;
  v4l2_control c{id, value};
  EXPECT_EQ(::ioctl(fd, VIDIOC_S_CTRL, &c), 0) << "control 0x" << std::hex << id << " = " << std::dec << value;
  ::close(fd);
}

TEST(V4l2CtlOracle, PdDiagCameraInfoListsFormatsSizesAndIntervalsAsV4l2CtlDoes) {
  const std::string node = test::vivid_capture_node();
  ASSERT_FALSE(node.empty()) << "no vivid capture node";
  ASSERT_EQ(::access("/tools/v4l2-ctl", X_OK), 0) << "v4l-utils not in the guest";
  // vivid's inputs: 0 webcam (discrete sizes, discrete intervals), 1 TV, 2 S-Video, 3 HDMI
  // (a stepwise size).
  for (int input = 0; input < 4; ++input) {
    SCOPED_TRACE("input " + std::to_string(input));
    ASSERT_EQ(run("/tools/v4l2-ctl -d " + node + " -i " + std::to_string(input) + " > /dev/null && "
                  "/tools/v4l2-ctl -d " + node + " --list-formats-ext > /tmp/v.txt && "
                  "/tools/pd-diag camera info " + node + " > /tmp/p.txt"),
              0);
    // v4l2-ctl's header: "ioctl: VIDIOC_ENUM_FMT", "\tType: Video Capture", "".
    std::vector<std::string> theirs = lines_of("/tmp/v.txt"), ours;
    ASSERT_GE(theirs.size(), 4u);
    EXPECT_EQ(theirs[0], "ioctl: VIDIOC_ENUM_FMT");
    theirs.erase(theirs.begin(), theirs.begin() + 3);
    // Ours: the device's lines, then the formats; formats we do not decode say so at the end.
    const std::string tag = " [not decoded by this build]";
    for (auto l : lines_of("/tmp/p.txt")) {
      if (l.rfind("\t", 0) != 0) continue;
      if (l.size() > tag.size() && l.compare(l.size() - tag.size(), tag.size(), tag) == 0) l.resize(l.size() - tag.size());
      ours.push_back(l);
    }
    ASSERT_EQ(ours.size(), theirs.size());
    size_t differ = 0;
    for (size_t i = 0; i < ours.size(); ++i)
      if (ours[i] != theirs[i] && differ++ < 5) ADD_FAILURE() << "line " << i << ": v4l2-ctl '" << theirs[i] << "', pd-diag '" << ours[i] << "'";
    EXPECT_EQ(differ, 0u);
    if (input == 0) {   // the webcam lists intervals; the others a stepwise size without them
      EXPECT_NE(std::find(theirs.begin(), theirs.end(), "\t\t\tInterval: Discrete 0.040s (25.000 fps)"), theirs.end());
    }
  }
  ASSERT_EQ(run("/tools/v4l2-ctl -d " + node + " -i 0 > /dev/null"), 0);
}

// vivid's 75% colour bars: white, yellow, cyan, green, magenta, red, blue, black, each a
// width/8 wide, at R'G'B' 191/0 (75% of the gamma-encoded signal; tpg applies no transfer
// function to them; black is full black), in Y'CbCr by the matrix and range it reports.
constexpr std::array<std::array<int, 3>, 8> kBars = {{{191, 191, 191}, {191, 191, 0}, {0, 191, 191}, {0, 191, 0},
                                                      {191, 0, 191}, {191, 0, 0}, {0, 0, 191}, {0, 0, 0}}};

struct Grab {
  YcbcrFormat reported;
  uint32_t colorspace = 0;
  FrameBuffer frame;
};

// A YUYV frame at 320x180 (the second one of the stream: the first may predate the controls).
std::optional<Grab> grab(const std::string& node) {
  V4l2Request req;
  req.width = 320;
  req.height = 180;
  req.formats = {PixelFormat::Yuyv};
  auto src = V4l2Source::open(node, req);
  if (!src) {
    ADD_FAILURE() << src.error();
    return std::nullopt;
  }
  Grab g;
  g.reported = (*src)->ycbcr();
  g.colorspace = (*src)->colorspace();
  for (int got = 0, tries = 0; got < 2 && tries < 100; ++tries) {
    auto b = (*src)->dequeue(1000ms);
    if (!b) {
      ADD_FAILURE() << b.error();
      return std::nullopt;
    }
    if (!*b) continue;
    g.frame = std::move(**b);
    ++got;
  }
  if (g.frame.bytes.empty()) ADD_FAILURE() << "no frame";
  return g;
}

// The largest channel error over the bars' middles, decoding `frame` as `as`.
int worst_bar_error(FrameBuffer frame, YcbcrFormat as) {
  frame.ycbcr = as;
  auto img = to_rgb(frame);
  if (!img) {
    ADD_FAILURE() << img.error();
    return 999;
  }
  int worst = 0;
  const int y = img->height / 2;
  for (int k = 0; k < 8; ++k) {
    const int x = ((2 * k + 1) * img->width / 16) & ~1;
    const uint8_t* p = img->pixels.data() + (static_cast<size_t>(y) * img->width + x) * 3;
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(int(p[c]) - kBars[k][c]));
  }
  return worst;
}

TEST(VividOracle, YuyvDecodesTheColourBarsInEveryColorspaceEncodingAndRangeVividOffers) {
  const std::string node = test::vivid_capture_node();
  ASSERT_FALSE(node.empty());
  ASSERT_EQ(run("/tools/v4l2-ctl -d " + node + " -i 0 > /dev/null"), 0);
  set_control(node, kTestPattern, kPattern75Colorbar);
  set_control(node, kOsdTextMode, kOsdNone);
  // Every colorspace on vivid's menu, with the encoding and range left to their defaults (the
  // kernel's V4L2_MAP_*_DEFAULT rules decide them): SMPTE 170M, Rec. 709, sRGB, opRGB,
  // BT.2020, DCI-P3, SMPTE 240M, 470 System M, 470 System BG.
  set_control(node, kYcbcrEncoding, V4L2_YCBCR_ENC_DEFAULT);
  set_control(node, kQuantization, V4L2_QUANTIZATION_DEFAULT);
  for (int cs = 0; cs <= 8; ++cs) {
    SCOPED_TRACE("colorspace menu item " + std::to_string(cs));
    set_control(node, kColorspace, cs);
    auto g = grab(node);
    ASSERT_TRUE(g);
    EXPECT_LE(worst_bar_error(g->frame, g->reported), 6)
        << "decoded as " << ycbcr_encoding_name(g->reported.encoding) << (g->reported.full_range ? " full" : " limited");
  }
  // Every Y'CbCr encoding and both ranges, set explicitly (sRGB colorspace). BT.2020's constant
  // luminance form is left out: it is no matrix, no camera here sends it, and this build
  // decodes it as BT.2020 (docs/kernel-tests.md).
  set_control(node, kColorspace, 2);
  const uint32_t encodings[] = {V4L2_YCBCR_ENC_601, V4L2_YCBCR_ENC_709, V4L2_YCBCR_ENC_XV601, V4L2_YCBCR_ENC_XV709,
                                V4L2_YCBCR_ENC_BT2020, V4L2_YCBCR_ENC_SMPTE240M};
  for (uint32_t enc : encodings)
    for (uint32_t q : {V4L2_QUANTIZATION_LIM_RANGE, V4L2_QUANTIZATION_FULL_RANGE}) {
      SCOPED_TRACE("ycbcr_enc " + std::to_string(enc) + ", quantization " + std::to_string(q));
      set_control(node, kYcbcrEncoding, static_cast<int>(enc));
      set_control(node, kQuantization, static_cast<int>(q));
      auto g = grab(node);
      ASSERT_TRUE(g);
      EXPECT_EQ(g->reported, ycbcr_format_of(V4L2_COLORSPACE_SRGB, enc, q)) << "the driver reported other fields";
      EXPECT_LE(worst_bar_error(g->frame, g->reported), 6);
      // The bug this replaces: every frame read as BT.601 limited. Off by far more for any
      // other matrix or range, so the check above can tell them apart.
      if (!(g->reported == YcbcrFormat{})) {
        EXPECT_GT(worst_bar_error(g->frame, YcbcrFormat{}), 10) << "601 limited would pass too: the case tells nothing";
      }
    }
  set_control(node, kYcbcrEncoding, V4L2_YCBCR_ENC_DEFAULT);
  set_control(node, kQuantization, V4L2_QUANTIZATION_DEFAULT);
}

}  // namespace
}  // namespace pd::drivers
