// The network link on loopback, CURVE on: one-way latency per message (p50, p99) for a
// command, a 640x480 frame as JPEG (the standard run's size) and the same frame raw, from the
// sender's send() to the receiver's receive() (so the link's own queues and I/O thread
// are in it); and the bandwidth the standard run's traffic
// needs (frames at 30 Hz, commands at 100 Hz, arm state at 10 Hz) through the link.
//   link_bench [--messages N]
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include <opencv2/core.hpp>

#include "console/sim/rig_config.h"
#include "core/link/frame_codec.h"
#include "core/link/zmq_link.h"
#include "core/render/egl_context.h"
#include "mocks/scene/scene_renderer.h"

namespace {

using namespace pd;
using namespace std::chrono_literals;

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * (v.size() - 1) + 0.5)];
}

// What the mock camera sends at home, sensor noise included: JPEG sizes as in the standard run.
std::expected<std::vector<uint8_t>, std::string> camera_image(int w, int h) {
  auto gl = render::EglContext::create_headless();
  if (!gl) return std::unexpected(gl.error());
  const auto scene = mocks::SyntheticScene::workbench();
  const sim::RigConfig rig;
  auto renderer = mocks::SceneRenderer::create(scene, geo::CameraIntrinsics::elbow_camera(w, h));
  if (!renderer) return std::unexpected(renderer.error());
  (*renderer)->set_blur(rig.camera_blur_sigma_px);
  cv::Mat rgb;
  if (auto r = (*renderer)->render(rig.home(), rgb); !r) return std::unexpected(r.error());
  cv::Mat noise(rgb.size(), CV_16SC3), wide;
  cv::RNG(1).fill(noise, cv::RNG::NORMAL, 0, rig.camera_noise_sigma);
  rgb.convertTo(wide, CV_16SC3);
  wide += noise;
  wide.convertTo(rgb, CV_8UC3);
  return std::vector<uint8_t>(rgb.data, rgb.data + rgb.total() * 3);
}

}  // namespace

int main(int argc, char** argv) {
  int n = 2000;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "--messages") n = std::max(10, std::atoi(argv[i + 1]));
  SteadyClock clock;
  const auto remote_keys = *link::generate_keypair(), operator_keys = *link::generate_keypair();
  link::NetworkConfig rc;
  rc.endpoint = "tcp://127.0.0.1:*";
  rc.keys = remote_keys;
  rc.allowed_operators = {operator_keys.public_key};
  auto remote = link::ZmqLink::open(link::LinkRole::Remote, rc, clock);
  if (!remote) return fmt::print(stderr, "link_bench: {}\n", remote.error()), 1;
  link::NetworkConfig oc;
  oc.endpoint = (*remote)->endpoint();
  oc.keys = operator_keys;
  oc.server_public_key = remote_keys.public_key;
  auto op = link::ZmqLink::open(link::LinkRole::Operator, oc, clock);
  if (!op) return fmt::print(stderr, "link_bench: {}\n", op.error()), 1;
  for (int i = 0; i < 500 && !((*op)->peer_present() && (*remote)->peer_present()); ++i) std::this_thread::sleep_for(10ms);
  if (!(*op)->peer_present()) return fmt::print(stderr, "link_bench: the two ends did not connect\n"), 1;
  (void)(*remote)->receive();
  (void)(*op)->receive();

  const auto image = camera_image(640, 480);
  if (!image) return fmt::print(stderr, "link_bench: the camera image: {}\n", image.error()), 1;
  link::msg::CameraFrame jpeg_frame, raw_frame;
  for (auto* f : {&jpeg_frame, &raw_frame}) {
    f->mutable_intrinsics()->set_width(640);
    f->mutable_intrinsics()->set_height(480);
  }
  if (!link::set_frame_pixels(jpeg_frame, *image, 640, 480, 80) || !link::set_frame_pixels(raw_frame, *image, 640, 480, 0))
    return fmt::print(stderr, "link_bench: cannot encode the test frame\n"), 1;

  // One message at a time, each timed from send() to its arrival at the other end.
  auto one_way = [&](link::ZmqLink& from, link::ZmqLink& to, const link::msg::Envelope& m, int count) {
    std::vector<double> us;
    for (int i = 0; i < count; ++i) {
      const auto t0 = Clock_t::now();
      from.send(m);
      bool got = false;
      while (!got && Clock_t::now() - t0 < 2s) {
        to.wait(100ms);
        got = !to.receive().empty();
      }
      if (got) us.push_back(std::chrono::duration<double, std::micro>(Clock_t::now() - t0).count());
    }
    return us;
  };
  link::msg::Envelope command;
  command.mutable_command()->set_sequence(1);
  command.mutable_command()->mutable_desired_camera()->set_qw(1);
  link::msg::Envelope jpeg, raw;
  *jpeg.mutable_frame() = jpeg_frame;
  *raw.mutable_frame() = raw_frame;
  const auto cmd = one_way(**op, **remote, command, n);
  const auto jpg = one_way(**remote, **op, jpeg, n / 4);
  const auto rawf = one_way(**remote, **op, raw, n / 10);
  fmt::print("link_bench: loopback, CURVE, one message in flight at a time\n");
  fmt::print("  {:28} {:>8} {:>10} {:>10}\n", "message", "bytes", "p50 us", "p99 us");
  fmt::print("  {:28} {:>8} {:>10.0f} {:>10.0f}\n", "command (operator->remote)", command.ByteSizeLong(), percentile(cmd, 0.5),
             percentile(cmd, 0.99));
  fmt::print("  {:28} {:>8} {:>10.0f} {:>10.0f}\n", "640x480 JPEG q80 frame", jpeg.ByteSizeLong(), percentile(jpg, 0.5),
             percentile(jpg, 0.99));
  fmt::print("  {:28} {:>8} {:>10.0f} {:>10.0f}\n", "640x480 raw RGB frame", raw.ByteSizeLong(), percentile(rawf, 0.5),
             percentile(rawf, 0.99));

  // The standard run's traffic for 5 s, in real time: what the link carries a second.
  const auto before_down = (*remote)->status().counters.bytes_sent, before_up = (*op)->status().counters.bytes_sent;
  link::msg::Envelope state;
  for (int i = 0; i < 6; ++i) state.mutable_arm_state()->add_q(0.1 * i), state.mutable_arm_state()->add_qd(0);
  const auto start = Clock_t::now();
  for (int ms = 0; ms < 5000; ++ms) {
    std::this_thread::sleep_until(start + std::chrono::milliseconds(ms));
    if (ms % 10 == 0) (*op)->send(command);
    if (ms % 33 == 0) (*remote)->send(jpeg);
    if (ms % 100 == 0) (*remote)->send(state);
    (void)(*remote)->receive();
    (void)(*op)->receive();
  }
  std::this_thread::sleep_for(100ms);
  const double s = std::chrono::duration<double>(Clock_t::now() - start).count();
  const double down = ((*remote)->status().counters.bytes_sent - before_down) * 8 / s / 1e6;
  const double up = ((*op)->status().counters.bytes_sent - before_up) * 8 / s / 1e6;
  fmt::print("  standard traffic at 30 Hz: down {:.1f} Mbit/s (target < 15), up {:.2f} Mbit/s\n", down, up);
  return 0;
}
