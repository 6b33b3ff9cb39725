// pd-diag camera: list the V4L2 capture devices, show one's formats and sizes, grab frames to
// PNG files, calibrate the lens from chessboard images and the camera's mount from pose pairs; on /dev/videoN or on the simulated elbow camera ("sim": the work-bench scene
// rendered from the arm's home pose, as the mock rig's camera sees it).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "console/common/cli.h"
#include "console/diag/diag_tools.h"
#include "core/geometry/camera_model.h"
#include "core/io/bounded_file.h"
#include "console/sim/rig_config.h"
#include "core/calib/camera_calibration.h"
#include "core/geometry/pose.h"
#include "core/render/egl_context.h"
#include "drivers/camera/camera_driver.h"
#include "drivers/v4l2/v4l2_source.h"
#include "mocks/camera/sim_camera_source.h"
#include "mocks/scene/scene_renderer.h"
#include "mocks/scene/synthetic_scene.h"

namespace pd::diag {
namespace {

int usage_error(const std::string& what) {
  fmt::print(stderr, "pd-diag: camera {}\n", what);
  return 2;
}
int failure(const std::string& what) {
  fmt::print(stderr, "pd-diag: camera {}\n", what);
  return 1;
}

std::string formats_text(const drivers::V4l2Info& i) {
  std::string s;
  for (const auto& f : i.formats) s += (s.empty() ? "" : " ") + drivers::fourcc_text(f.fourcc);
  return s.empty() ? "-" : s;
}

std::string json_text(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += static_cast<unsigned char>(c) < 0x20 ? '?' : c;
  }
  return out + "\"";
}

int list(bool json) {
  namespace fs = std::filesystem;
  std::vector<std::string> nodes;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/dev", ec))
    if (e.path().filename().string().starts_with("video")) nodes.push_back(e.path().string());
  std::sort(nodes.begin(), nodes.end());
  int shown = 0;
  for (const auto& n : nodes) {
    auto i = drivers::query_v4l2(n);
    if (!i) {
      fmt::print(stderr, "pd-diag: camera list: {}\n", i.error());
      continue;
    }
    if (!i->capture) continue;   // output, metadata and m2m nodes are not cameras
    ++shown;
    if (json)
      fmt::print("{{\"device\":{},\"driver\":{},\"card\":{},\"bus\":{},\"streaming\":{},\"formats\":[{}]}}\n",
                 json_text(n), json_text(i->driver), json_text(i->card), json_text(i->bus), i->streaming,
                 [&] {
                   std::string f;
                   for (const auto& x : i->formats) f += (f.empty() ? "" : ",") + json_text(drivers::fourcc_text(x.fourcc));
                   return f;
                 }());
    else
      fmt::print("{:<14} {:<10} {:<28} {:<24} {}\n", n, i->driver, i->card, i->bus, formats_text(*i));
  }
  fmt::print("{:<14} {:<10} {:<28} {:<24} {}\n", "sim", "pd-mock", "simulated elbow camera", "-", "RGB3");
  if (!shown && !json) fmt::print(stderr, "pd-diag: camera list: no V4L2 capture devices (only the simulated one)\n");
  return 0;
}

int info(const std::string& device) {
  if (device == "sim") {
    const auto k = geo::CameraIntrinsics::elbow_camera(640, 480);
    fmt::print("sim: simulated elbow camera, RGB3 640x480 at 30 Hz, fx {:.1f} fy {:.1f} cx {:.1f} cy {:.1f} "
               "k1 {:.3f} k2 {:.3f}\n", k.fx, k.fy, k.cx, k.cy, k.k1, k.k2);
    return 0;
  }
  auto i = drivers::query_v4l2(device);
  if (!i) return failure("info: " + i.error());
  fmt::print("{}: driver {}, card \"{}\", bus {}\n", device, i->driver, i->card, i->bus);
  fmt::print("  capabilities 0x{:08x}: capture {}, streaming {}\n", i->capabilities, i->capture ? "yes" : "no",
             i->streaming ? "yes" : "no");
  // The formats, sizes and frame intervals exactly as v4l2-ctl --list-formats-ext writes them
  // (after its header), so that the two read alike and a test compares them line for line.
  int index = 0;
  for (const auto& f : i->formats) {
    const std::string flags = drivers::format_flags_text(f.fourcc, f.flags);
    fmt::print("\t[{}]: '{}' ({}{}){}\n", index++, drivers::fourcc_text(f.fourcc), f.description,
               flags.empty() ? "" : ", " + flags, drivers::pixel_format_of(f.fourcc) ? "" : " [not decoded by this build]");
    for (const auto& s : f.frame_sizes) {
      using K = drivers::V4l2FrameSize::Kind;
      if (s.kind == K::discrete) {
        fmt::print("\t\tSize: Discrete {}x{}\n", s.width, s.height);
      } else {
        fmt::print("\t\tSize: {} {}x{} - {}x{}{}\n", s.kind == K::stepwise ? "Stepwise" : "Continuous", s.width,
                   s.height, s.max_width, s.max_height,
                   s.kind == K::stepwise ? fmt::format(" with step {}/{}", s.step_width, s.step_height) : "");
        continue;   // v4l2-ctl lists intervals for discrete sizes only
      }
      for (const auto& iv : s.intervals) fmt::print("\t\t\tInterval: {}\n", drivers::interval_range_text(iv));
    }
  }
  return 0;
}

int grab(const std::string& device, int64_t n, const std::string& out_dir, int width, int height) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return failure(fmt::format("grab: {}: cannot create: {}", out_dir, ec.message()));
  std::unique_ptr<drivers::FrameSource> source;
  // The simulated camera: the scene from the mock rig's home view, on a clock that steps a
  // frame period at a time.
  SimClock sim_clock;
  std::unique_ptr<render::EglContext> gl;
  std::unique_ptr<mocks::SceneRenderer> renderer;
  const auto scene = mocks::SyntheticScene::workbench();
  if (device == "sim") {
    auto context = render::EglContext::create_headless();
    if (!context) return failure("grab: sim: " + context.error());
    gl = std::move(*context);
    auto r = mocks::SceneRenderer::create(scene, geo::CameraIntrinsics::elbow_camera(width, height));
    if (!r) return failure("grab: sim: " + r.error());
    renderer = std::move(*r);
    const geo::Pose home = sim::RigConfig{}.home();   // the mock rig's home view
    source = std::make_unique<mocks::SimCameraSource>(sim_clock, *renderer, [home] { return home; },
                                                      mocks::SimCameraConfig{});
  } else {
    drivers::V4l2Request req;
    req.width = width;
    req.height = height;
    auto s = drivers::V4l2Source::open(device, req);
    if (!s) return failure("grab: " + s.error());
    fmt::print(stderr, "pd-diag: camera grab: {} {}x{} {}{}\n", device, (*s)->width(), (*s)->height(),
               drivers::fourcc_text((*s)->fourcc()),
               (*s)->format() == drivers::PixelFormat::Yuyv
                   ? fmt::format(", Y'CbCr {} {} range", drivers::ycbcr_encoding_name((*s)->ycbcr().encoding),
                                 (*s)->ycbcr().full_range ? "full" : "limited")
                   : std::string());
    source = std::move(*s);
  }
  drivers::CameraDriver cam(*source, 0);
  int64_t got = 0, tries = 0;
  while (got < n && tries++ < n * 50 + 100) {
    auto f = cam.next(std::chrono::milliseconds(1000));
    if (!f) {
      fmt::print(stderr, "pd-diag: camera grab: {}\n", f.error());
      if (f.error().find("disconnected") != std::string::npos || f.error().find("gone") != std::string::npos) return 1;
      continue;
    }
    if (!*f) {
      if (device == "sim") sim_clock.advance_to(sim_clock.now() + std::chrono::milliseconds(34));
      continue;
    }
    const auto& img = (*f)->image;
    cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<uint8_t*>(img.pixels.data())), bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    const std::string path = (fs::path(out_dir) / fmt::format("frame_{:05d}.png", got)).string();
    if (!cv::imwrite(path, bgr)) return failure(fmt::format("grab: {}: could not write the PNG", path));
    fmt::print("{} seq {} {}x{}\n", path, (*f)->sequence, img.width, img.height);
    ++got;
  }
  if (got < n) return failure(fmt::format("grab: {}: {} of {} frames", device, got, n));
  const auto c = cam.counters();
  if (c.dropped || c.bad_buffers)
    fmt::print(stderr, "pd-diag: camera grab: {} dropped, {} bad buffers\n", c.dropped, c.bad_buffers);
  return 0;
}

int calibrate(const std::vector<std::string>& files, const std::string& pattern, double square, const std::string& out) {
  auto board = calib::parse_pattern(pattern, square);
  if (!board) return usage_error("calibrate: --pattern/--square: " + board.error());
  std::vector<calib::NamedImage> images;
  for (const auto& f : files) {
    cv::Mat m = cv::imread(f, cv::IMREAD_GRAYSCALE);
    if (m.empty()) return failure(fmt::format("calibrate: {}: not an image OpenCV can read", f));
    images.push_back({f, m});
  }
  auto r = calib::calibrate_camera(images, *board);
  if (!r) return failure("calibrate: " + r.error());
  for (const auto& v : r->views)
    if (v.found) fmt::print("  {}: board found, {:.3f} px\n", v.name, v.rms_px);
    else fmt::print("  {}: rejected (no {}x{} board found)\n", v.name, board->cols, board->rows);
  const auto& k = r->intrinsics;
  fmt::print("{} of {} views, RMS reprojection error {:.3f} px\n", r->used_views(), r->views.size(), r->rms_px);
  fmt::print("fx {:.2f} fy {:.2f} cx {:.2f} cy {:.2f}  k1 {:.5f} k2 {:.5f} p1 {:.5f} p2 {:.5f} k3 {:.5f}\n", k.fx, k.fy,
             k.cx, k.cy, k.k1, k.k2, k.p1, k.p2, k.k3);
  if (auto w = calib::write_opencv_yaml(*r, out); !w) return failure("calibrate: " + w.error());
  fmt::print("wrote {}\n", out);
  return 0;
}

// One pair a line: the arm's T_base_elbow and the board's T_camera_board, each as
// x y z (m) rx ry rz (rotation vector, rad); '#' starts a comment.
// At most 1 MiB: some ten thousand pairs, far more than a hand-eye calibration takes; a
// folder, an endless device (/dev/zero) or a huge file is refused by name.
constexpr size_t kMaxPoseFile = 1 << 20;
std::expected<std::pair<std::vector<geo::Pose>, std::vector<geo::Pose>>, std::string> read_pose_pairs(const std::string& path) {
  auto text = io::read_bounded_file(path, kMaxPoseFile, "a file of pose pairs");
  if (!text) return std::unexpected(text.error());
  std::istringstream in(*text);
  std::vector<geo::Pose> arm, board;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (const auto h = line.find('#'); h != std::string::npos) line.erase(h);
    std::istringstream ss(line);
    std::vector<double> v;
    double x;
    while (ss >> x) v.push_back(x);
    if (v.empty() && ss.eof()) continue;
    if (!ss.eof() || v.size() != 12 || !std::all_of(v.begin(), v.end(), [](double d) { return std::isfinite(d); }))
      return std::unexpected(fmt::format("{}: line {}: expected 12 numbers (arm x y z rx ry rz, board x y z rx ry rz)", path, n));
    auto pose = [&](size_t o) {
      return geo::make_pose(geo::exp_rotation({v[o + 3], v[o + 4], v[o + 5]}), {v[o], v[o + 1], v[o + 2]});
    };
    arm.push_back(pose(0));
    board.push_back(pose(6));
  }
  return std::pair{arm, board};
}

int handeye(const std::string& path) {
  auto pairs = read_pose_pairs(path);
  if (!pairs) return failure("handeye: " + pairs.error());
  auto r = calib::calibrate_hand_eye(pairs->first, pairs->second);
  if (!r) return failure(fmt::format("handeye: {}: {}", path, r.error()));
  const geo::Vec3 t = r->T_elbow_camera.translation();
  const geo::Vec3 w = geo::log_rotation(r->T_elbow_camera.linear());
  fmt::print("T_elbow_camera: t {:.5f} {:.5f} {:.5f} m  rotation vector {:.6f} {:.6f} {:.6f} rad ({:.3f} deg)\n", t.x(),
             t.y(), t.z(), w.x(), w.y(), w.z(), w.norm() * 180.0 / 3.14159265358979323846);
  fmt::print("residual: {:.3f} mm, {:.4f} deg over {} pairs (the board's world pose as each pair sees it)\n",
             r->residual_mm, r->residual_deg, pairs->first.size());
  return 0;
}

}  // namespace

int camera_tool(const std::vector<std::string>& args) {
  if (args.empty()) return usage_error("needs a command: list, info, grab, calibrate, handeye or udev-rule");
  const std::string cmd = args[0];
  if (cmd != "list" && cmd != "info" && cmd != "grab" && cmd != "calibrate" && cmd != "handeye" && cmd != "udev-rule")
    return usage_error(fmt::format("'{}': unknown command (list, info, grab, calibrate, handeye or udev-rule)", cmd));
  bool json = false;
  int64_t n = 1;
  std::string out;
  std::pair<int, int> size{640, 480};
  std::string pattern;
  double square = 0;
  std::vector<cli::Flag> flags;
  if (cmd == "calibrate") {
    flags.push_back({"pattern", true, "", [&](const std::string& v) -> std::expected<void, std::string> {
                       pattern = v;
                       return {};
                     }});
    flags.push_back({"square", true, "", [&](const std::string& v) -> std::expected<void, std::string> {
                       auto d = cli::parse_double(v, 1e-4, 1.0);
                       if (!d) return std::unexpected(d.error());
                       square = *d;
                       return {};
                     }});
    flags.push_back({"out", true, "", [&](const std::string& v) -> std::expected<void, std::string> {
                       if (v.empty()) return std::unexpected(std::string("needs a file"));
                       out = v;
                       return {};
                     }});
  }
  if (cmd == "list")
    flags.push_back({"json", false, "", [&](const std::string&) -> std::expected<void, std::string> {
                       json = true;
                       return {};
                     }});
  if (cmd == "grab") {
    flags.push_back({"n", true, "", [&](const std::string& v) -> std::expected<void, std::string> {
                       auto k = cli::parse_int(v, 1, 100000);
                       if (!k) return std::unexpected(k.error());
                       n = *k;
                       return {};
                     }});
    flags.push_back({"out", true, "", [&](const std::string& v) -> std::expected<void, std::string> {
                       if (v.empty()) return std::unexpected(std::string("needs a folder"));
                       out = v;
                       return {};
                     }});
    flags.push_back({"size", true, "", [&](const std::string& v) -> std::expected<void, std::string> {
                       auto s = cli::parse_size(v, 16, 8192);
                       if (!s) return std::unexpected(s.error());
                       size = *s;
                       return {};
                     }});
  }
  // `-n N` is the documented spelling (v4l2-ctl's); the parser takes long flags.
  std::vector<std::string> rest(args.begin() + 1, args.end());
  for (auto& a : rest)
    if (a == "-n") a = "--n";
  auto positional = cli::parse_mixed(rest, flags);
  if (!positional) {
    std::string e = positional.error();
    if (e.starts_with("--n:")) e.erase(0, 1);   // spelt -n
    return usage_error(fmt::format("{}: {}", cmd, e));
  }
  if (cmd == "calibrate") {
    if (pattern.empty()) return usage_error("calibrate: --pattern: needs chessboard:COLSxROWS");
    if (square == 0) return usage_error("calibrate: --square: needs the square size in metres");
    if (out.empty()) return usage_error("calibrate: --out: needs the YAML file to write");
    if (positional->empty()) return usage_error("calibrate: expected IMAGES...");
    return calibrate(*positional, pattern, square, out);
  }
  if (cmd == "udev-rule") {
    if (positional->size() != 1) return usage_error("udev-rule: expected DEVICE (/dev/videoN)");
    auto rule = drivers::camera_udev_rule((*positional)[0]);
    if (!rule) return failure("udev-rule: " + rule.error());
    fmt::print("{}", *rule);
    return 0;
  }
  if (cmd == "handeye") {
    if (positional->size() != 1) return usage_error("handeye: expected POSES_FILE");
    return handeye((*positional)[0]);
  }
  const size_t want = cmd == "list" ? 0 : 1;
  if (positional->size() != want) return usage_error(fmt::format("{}: expected {}", cmd, want ? "DEVICE (/dev/videoN or sim)" : "no arguments"));
  if (cmd == "list") return list(json);
  if (cmd == "info") return info((*positional)[0]);
  if (out.empty()) return usage_error("grab: --out: needs a folder for the PNG files");
  return grab((*positional)[0], n, out, size.first, size.second);
}

}  // namespace pd::diag
