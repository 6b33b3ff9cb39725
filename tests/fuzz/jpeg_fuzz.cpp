// libFuzzer target: arbitrary bytes as a JPEG camera frame from the link (link::frame_pixels,
// drivers::decode_jpeg). Input: mode byte, width and height (2 bytes each, little-endian: the
// size the frame's intrinsics state), then the JPEG. Mode bit 0 set: the size is the one the
// JPEG's own header says instead, so that every input reaches the decoder proper. Properties:
//  - the decode fails with a message naming the frame, or gives exactly width * height * 3
//    bytes, and only when the JPEG's header says that size;
//  - every pixel is written: two decodes into buffers filled differently come out the same;
//  - bounded memory: the output buffer is never larger than the size stated, which the link
//    bounds (8192 a side), and a JPEG whose header says another size (a small file claiming a
//    huge image) is refused before any of it is allocated;
//  - what decodes re-encodes (encode_jpeg) to a JPEG of the same size that decodes again.
// Seeds (PD_FUZZ_SEEDS=DIR): JPEGs made by encode_jpeg and by libturbojpeg with other
// subsamplings, progressive and greyscale.
#include <turbojpeg.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <tuple>
#include <vector>

#include "core/link/frame_codec.h"
#include "drivers/camera/jpeg_codec.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

std::vector<uint8_t> test_image(int w, int h) {
  std::vector<uint8_t> rgb(static_cast<size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t* p = &rgb[(static_cast<size_t>(y) * w + x) * 3];
      p[0] = static_cast<uint8_t>(x * 16), p[1] = static_cast<uint8_t>(y * 16), p[2] = static_cast<uint8_t>((x ^ y) * 8);
    }
  return rgb;
}

void seed(int n, int w, int h, const std::vector<uint8_t>& jpeg, uint8_t mode) {
  std::vector<uint8_t> s{mode, static_cast<uint8_t>(w), static_cast<uint8_t>(w >> 8), static_cast<uint8_t>(h),
                         static_cast<uint8_t>(h >> 8)};
  s.insert(s.end(), jpeg.begin(), jpeg.end());
  pd::fuzz::write_seed("seed" + std::to_string(n), s);
}

void write_seeds() {
  int n = 0;
  for (auto [w, h, q] : {std::tuple{16, 8, 90}, std::tuple{1, 1, 50}, std::tuple{17, 9, 20}}) {
    auto j = pd::drivers::encode_jpeg(test_image(w, h), w, h, q);
    if (!j) std::exit(1);
    seed(++n, w, h, *j, 0);
  }
  tjhandle c = tjInitCompress();
  const auto rgb = test_image(24, 16);
  for (auto [samp, flags] : {std::pair{TJSAMP_444, 0}, std::pair{TJSAMP_422, TJFLAG_PROGRESSIVE}, std::pair{TJSAMP_GRAY, 0},
                             std::pair{TJSAMP_411, 0}, std::pair{TJSAMP_420, TJFLAG_PROGRESSIVE | TJFLAG_ACCURATEDCT}}) {
    unsigned char* out = nullptr;
    unsigned long size = 0;
    if (tjCompress2(c, rgb.data(), 24, 0, 16, TJPF_RGB, &out, &size, samp, 75, flags) != 0) std::exit(1);
    seed(++n, 24, 16, std::vector<uint8_t>(out, out + size), 1);
    tjFree(out);
  }
  tjDestroy(c);
}

// After every input, a good frame still decodes: a damaged frame never spoils the next
// (libturbojpeg 2.1's handle stays broken after some header errors: every later frame fails).
void check_next_frame_decodes() {
  static const std::vector<uint8_t> rgb = test_image(16, 8);
  static const std::vector<uint8_t> good = *pd::drivers::encode_jpeg(rgb, 16, 8, 90);
  std::vector<uint8_t> out;
  auto r = pd::drivers::decode_jpeg(good, 16, 8, out, "the next frame");
  if (!r) std::fprintf(stderr, "%s\n", r.error().c_str());
  PD_FUZZ_CHECK(r.has_value() && out.size() == rgb.size(), "a damaged frame does not spoil the next");
}

void fuzz_one(const uint8_t* data, size_t size) {
  int w = data[1] | (data[2] << 8), h = data[3] | (data[4] << 8);
  const std::span<const uint8_t> jpeg(data + 5, size - 5);
  // What the header says, for the property (and, in mode 1, as the stated size); a handle
  // of its own each time (one that failed can stay broken).
  tjhandle th = tjInitDecompress();
  int hw = 0, hh = 0, subsamp = 0, colorspace = 0;
  const bool header = tjDecompressHeader3(th, jpeg.data(), jpeg.size(), &hw, &hh, &subsamp, &colorspace) == 0;
  tjDestroy(th);
  if (data[0] & 1) {
    if (!header) return;
    w = hw, h = hh;
  }
  pd::link::msg::CameraFrame f;
  f.set_sequence(12);
  f.mutable_intrinsics()->set_width(static_cast<uint32_t>(w));
  f.mutable_intrinsics()->set_height(static_cast<uint32_t>(h));
  f.set_encoding(pd::link::msg::CameraFrame::JPEG);
  f.set_data(jpeg.data(), jpeg.size());
  std::vector<uint8_t> a, b;
  auto r = pd::link::frame_pixels(f, a);
  if (!r) {
    PD_FUZZ_CHECK(r.error().find("frame 12") != std::string::npos, "a refusal names the frame");
    PD_FUZZ_CHECK(a.size() <= static_cast<size_t>(w) * h * 3, "no more memory than the stated size");
    // A header of another size than stated (a small file claiming a huge image) is refused
    // before the pixels are allocated.
    if (!header || hw != w || hh != h) PD_FUZZ_CHECK(a.empty(), "a JPEG of another size is refused before allocating");
    return;
  }
  PD_FUZZ_CHECK(w > 0 && h > 0 && w <= 8192 && h <= 8192, "only a camera image size decodes");
  PD_FUZZ_CHECK(header && hw == w && hh == h, "only a JPEG of the stated size decodes");
  PD_FUZZ_CHECK(a.size() == static_cast<size_t>(w) * h * 3, "the stated size's pixels");
  // Every pixel written: a buffer of another content gives the same picture.
  b.assign(a.size(), 0);
  std::fill(a.begin(), a.end(), 0xFF);
  auto r1 = pd::drivers::decode_jpeg(jpeg, w, h, a, "frame 12");
  auto r2 = pd::drivers::decode_jpeg(jpeg, w, h, b, "frame 12");
  PD_FUZZ_CHECK(r1 && r2, "a JPEG that decoded decodes again");
  PD_FUZZ_CHECK(a == b, "every pixel is written by the decode");
  // It encodes again, and that decodes to the same size.
  if (static_cast<uint64_t>(w) * h <= 1u << 20) {
    auto again = pd::drivers::encode_jpeg(a, w, h, 80);
    PD_FUZZ_CHECK(again.has_value(), "a decoded frame encodes");
    std::vector<uint8_t> c;
    PD_FUZZ_CHECK(pd::drivers::decode_jpeg(*again, w, h, c, "again").has_value() && c.size() == a.size(),
                  "the re-encoded frame decodes to the same size");
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (pd::fuzz::seed_dir()) {
    write_seeds();
    std::exit(0);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 5) return 0;
  fuzz_one(data, size);
  check_next_frame_decodes();
  return 0;
}
