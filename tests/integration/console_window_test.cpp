// pd-console's window under Xvfb, against pd-remote on the mock rig: the screen (ImageMagick's
// `import -window root`) shows the predicted view the console rendered offscreen, with the HUD
// around it naming the mode and the delay; forcing the raw delayed video (key 5, sent with
// xdotool as a person's key press) changes what the screen shows. Also: headless, --video
// writes an MP4 a reader can play back, and a console of another size than the camera says so.
#include <gtest/gtest.h>

#include <cstdio>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "console/display/timewarp.h"
#include "console/display/window_display.h"
#include "tests/support/child_process.h"
#include "tests/support/sanitizer_pace.h"

namespace {

using pd::test::Child;
using pd::test::read_file;
using pd::test::wait_for_text;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

// A command's stdout (and whether it exited 0).
std::pair<bool, std::string> run(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return {false, ""};
  char buf[256];
  while (size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  return {::pclose(p) == 0, out};
}

double psnr(const cv::Mat& a, const cv::Mat& b) { return cv::PSNR(a, b); }

cv::Rect to_rect(const nlohmann::json& r) {
  return cv::Rect(int(std::lround(r[0].get<double>())), int(std::lround(r[1].get<double>())),
                  int(std::lround(r[2].get<double>())), int(std::lround(r[3].get<double>())));
}

class ConsoleWindow : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() /
          fmt::format("pd-console-window-{}-{}", ::getpid(), ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (const char* who : {"remote", "console"}) {
      Child k({PD_DIAG, "keygen", (dir / who).string()}, dir / fmt::format("keygen-{}.log", who));
      ASSERT_EQ(k.wait(10s), 0) << read_file(dir / fmt::format("keygen-{}.log", who));
    }
    port = 20000 + (::getpid() * 13 + ::testing::UnitTest::GetInstance()->random_seed()) % 20000;
  }
  void TearDown() override {
    if (xvfb) {   // asked to go, it removes its socket and lock (killed, it would leave them)
      xvfb->signal(SIGTERM);
      xvfb->wait(10s);
    }
    if (!HasFailure() && !std::getenv("PD_KEEP_TEST_DIR")) fs::remove_all(dir);
  }
  std::vector<std::string> remote_args() const {
    return {PD_REMOTE, "--key", (dir / "remote.key").string(), "--allow", (dir / "console.pub").string(),
            "--listen", fmt::format("tcp://127.0.0.1:{}", port), "--duration", "120", "--status-every", "0",
            "--add-delay", "0.15"};
  }
  std::vector<std::string> console_args(const fs::path& out) const {
    return {PD_CONSOLE, "--key", (dir / "console.key").string(), "--server-key", (dir / "remote.pub").string(),
            "--connect", fmt::format("tcp://127.0.0.1:{}", port), "--add-delay", "0.15", "--out", out.string()};
  }
  // A display of our own, empty on failure: a number no server holds (none of its lock files),
  // ready once a client can talk to it (a socket file alone may be a killed server's).
  std::string start_xvfb() {
    const bool tools = run("command -v Xvfb && command -v xdotool && command -v import").first;
    EXPECT_TRUE(tools) << "Xvfb, xdotool and ImageMagick's import are needed (scripts/setup.sh deps installs them)";
    if (!tools) return "";
    int number = 100 + ::getpid() % 400;
    while (fs::exists(fmt::format("/tmp/.X{}-lock", number)) || fs::exists(fmt::format("/tmp/.X11-unix/X{}", number)))
      ++number;
    const std::string display = fmt::format(":{}", number);
    xvfb = std::make_unique<Child>(
        std::vector<std::string>{"/usr/bin/Xvfb", display, "-screen", "0", "1024x768x24", "-nolisten", "tcp"},
        dir / "xvfb.log");
    for (int i = 0; i < 100; ++i) {
      if (run(fmt::format("DISPLAY={} xdotool getdisplaygeometry >/dev/null 2>&1", display)).first) return display;
      std::this_thread::sleep_for(100ms);
    }
    ADD_FAILURE() << "Xvfb did not come up on " << display << ": " << read_file(dir / "xvfb.log");
    return "";
  }
  // The first window whose name has `name`, on `display`.
  std::string find_window(const std::string& display, const std::string& name) {
    const auto [found, text] = run(fmt::format("DISPLAY={} xdotool search --sync --name {} | head -1", display, name));
    return found ? text.substr(0, text.find('\n')) : "";
  }
  bool press(const std::string& display, const std::string& window, const std::string& key) {
    return run(fmt::format("DISPLAY={} xdotool windowfocus --sync {} key {}", display, window, key)).first;
  }
  fs::path dir;
  int port = 0;
  std::unique_ptr<Child> xvfb;
};

TEST_F(ConsoleWindow, TheScreenShowsThePredictedViewAndTheHud) {
  const std::string display = start_xvfb();
  ASSERT_FALSE(display.empty());
  const std::string env_display = "DISPLAY=" + display;

  Child remote(remote_args(), dir / "remote.log");
  ASSERT_TRUE(wait_for_text(dir / "remote.log", "listening on", 30s)) << read_file(dir / "remote.log");
  // The hand at rest: the view holds still, so the screen, grabbed a moment after the
  // console's own screenshot, shows the same view.
  auto ca = console_args(dir / "console");
  ca.insert(ca.end(), {"--window", "--at-rest", "--window-hz", "30", "--display-hz", "10"});
  Child console(ca, dir / "console.log", {env_display});
  ASSERT_TRUE(wait_for_text(dir / "console.log", "showing plane", 60s)) << read_file(dir / "console.log");
  std::this_thread::sleep_for(3s);   // a few views, the model's first updates

  const std::string xdo = fmt::format("DISPLAY={} xdotool", display);
  const std::string wid = find_window(display, "pd-console");
  ASSERT_FALSE(wid.empty()) << "no pd-console window on " << display;
  const auto [geo_ok, geometry] = run(fmt::format("{} getwindowgeometry --shell {}", xdo, wid));
  ASSERT_TRUE(geo_ok) << geometry;
  int wx = 0, wy = 0;
  ASSERT_NE(geometry.find("X="), std::string::npos) << geometry;
  ASSERT_NE(geometry.find("Y="), std::string::npos) << geometry;
  std::sscanf(geometry.substr(geometry.find("X=")).c_str(), "X=%d", &wx);
  std::sscanf(geometry.substr(geometry.find("Y=")).c_str(), "Y=%d", &wy);

  // A key press as a person makes it (the focused window gets it), then the screen.
  auto press = [&](const char* key) { ASSERT_TRUE(this->press(display, wid, key)) << key; };
  auto grab = [&](const char* name) {
    const fs::path p = dir / name;
    EXPECT_TRUE(run(fmt::format("DISPLAY={} import -window root {}", display, p.string())).first);
    cv::Mat screen = cv::imread(p.string());
    EXPECT_FALSE(screen.empty()) << p;
    return screen;
  };
  auto shot = [&](int n) {
    EXPECT_TRUE(wait_for_text(dir / "console.log", fmt::format("screenshot_{}.png", n), 20s)) << read_file(dir / "console.log");
    return nlohmann::json::parse(read_file(dir / "console" / fmt::format("screenshot_{}.json", n)));
  };

  press("F12");
  const cv::Mat screen1 = grab("screen1.png");
  const auto j1 = shot(1);
  const cv::Mat view1 = cv::imread((dir / "console" / "view_1.png").string());
  const cv::Mat own1 = cv::imread((dir / "console" / "screenshot_1.png").string());
  ASSERT_FALSE(view1.empty());
  ASSERT_FALSE(own1.empty());
  ASSERT_GE(screen1.cols, wx + own1.cols);
  ASSERT_GE(screen1.rows, wy + own1.rows);
  const cv::Mat window1 = screen1(cv::Rect(wx, wy, own1.cols, own1.rows));

  // The centre of the view (the HUD keeps off it): the screen shows the offscreen render.
  const cv::Rect view_rect = to_rect(j1["view_rect"]);
  ASSERT_EQ(view_rect.width, view1.cols);   // the window is the view's size: one pixel each
  const cv::Rect centre_in_view(view1.cols / 4, view1.rows / 4, view1.cols / 2, view1.rows / 2);
  const cv::Rect centre_in_window = centre_in_view + view_rect.tl();
  const double centre_db = psnr(window1(centre_in_window), view1(centre_in_view));
  EXPECT_GT(centre_db, 30.0) << "the screen's centre against the console's offscreen view";
  std::printf("screen centre against the offscreen view: %.1f dB (mode %s)\n", centre_db,
              j1["mode"].get<std::string>().c_str());
  // The mode the hierarchy chose and the delay are in the HUD the console drew, and the
  // screen shows that HUD: its panels match the console's own read-back of the frame.
  const std::string mode1 = j1["mode"];
  EXPECT_TRUE(mode1 == "plane" || mode1 == "structure" || mode1 == "model") << mode1;
  bool has_mode = false, has_delay = false;
  for (const auto& line : j1["hud"]) {
    const std::string l = line;
    has_mode |= l.starts_with("MODE " + mode1);
    int rtt = 0;
    if (std::sscanf(l.c_str(), "delay (rtt) %d ms", &rtt) == 1) has_delay = rtt > 250 && rtt < 450;
  }
  EXPECT_TRUE(has_mode) << j1["hud"].dump();
  EXPECT_TRUE(has_delay) << "the HUD's delay line, for a 300 ms round trip: " << j1["hud"].dump();
  const cv::Rect left = to_rect(j1["hud_rects"][1]);
  EXPECT_EQ((left & centre_in_window).area(), 0) << "the HUD covers the centre";
  // The mode line: the panel's top rows, on the screen and in the console's frame.
  const cv::Rect mode_line(left.x, left.y, left.width, 20);
  EXPECT_GT(psnr(window1(mode_line), own1(mode_line)), 25.0) << "the screen's HUD against the console's";
  cv::Mat panel_diff;
  cv::absdiff(window1(mode_line), view1(mode_line - view_rect.tl()), panel_diff);
  EXPECT_GT(cv::mean(panel_diff)[0] + cv::mean(panel_diff)[1] + cv::mean(panel_diff)[2], 10.0)
      << "no HUD panel drawn over the view's edge";

  // Raw delayed video: the screen changes to the frame as it arrived, flagged as such.
  press("5");
  std::this_thread::sleep_for(500ms);
  press("F12");
  const cv::Mat screen2 = grab("screen2.png");
  const auto j2 = shot(2);
  EXPECT_EQ(j2["mode"], "raw delayed");
  bool banner = false;
  for (const auto& line : j2["hud"]) banner |= line.get<std::string>().find("RAW DELAYED VIDEO") != std::string::npos;
  EXPECT_TRUE(banner) << j2["hud"].dump();
  const cv::Mat view2 = cv::imread((dir / "console" / "view_2.png").string());
  ASSERT_FALSE(view2.empty());
  const cv::Mat window2 = screen2(cv::Rect(wx, wy, own1.cols, own1.rows));
  const double raw_db = psnr(window2(centre_in_window), view2(centre_in_view));
  EXPECT_GT(raw_db, 30.0) << "the screen shows the delayed frame";
  std::printf("raw delayed: screen centre against the frame: %.1f dB; mode line against the first screen: %.1f dB\n",
              raw_db, psnr(window2(mode_line), window1(mode_line)));
  // The HUD's mode line and the banner strip changed on the screen.
  EXPECT_LT(psnr(window2(mode_line), window1(mode_line)), 25.0) << "the mode line did not change on the screen";
  const cv::Rect banner_rect = to_rect(j2["hud_rects"][0]);
  const cv::Scalar banner_colour = cv::mean(window2(banner_rect));   // BGR
  EXPECT_GT(banner_colour[2], 120) << "the banner is not red";
  EXPECT_LT(banner_colour[1], 90) << "the banner is not red";

  press("Escape");
  EXPECT_EQ(console.wait(60s), 0) << read_file(dir / "console.log");
  const auto m = nlohmann::json::parse(read_file(dir / "console" / "metrics.json"));
  ASSERT_TRUE(m.contains("display")) << m.dump();
  EXPECT_EQ(m["display"]["screenshots"], 2);
  EXPECT_GT(m["display"]["frames"].get<int>(), 30);
  // The late latch pays: from the master's sample to the swap is one window frame, far less
  // than the age of the pose the view was rendered for.
  EXPECT_GT(m["display"]["motion_to_photon_ms_p50"].get<double>(), 0.0);
  EXPECT_LT(m["display"]["motion_to_photon_ms_p50"].get<double>(), m["display"]["render_to_photon_ms_p50"].get<double>());
  remote.signal(SIGTERM);
  EXPECT_EQ(remote.wait(30s), 0) << read_file(dir / "remote.log");
}

TEST_F(ConsoleWindow, HeadlessWritesTheViewsAsAnMp4) {
  Child remote(remote_args(), dir / "remote.log");
  ASSERT_TRUE(wait_for_text(dir / "remote.log", "listening on", 30s)) << read_file(dir / "remote.log");
  auto ca = console_args(dir / "console");
  const fs::path video = dir / "views.mp4";
  ca.insert(ca.end(), {"--duration", "4", "--display-hz", "10", "--video", video.string()});
  Child console(ca, dir / "console.log");
  ASSERT_EQ(console.wait(120s), 0) << read_file(dir / "console.log");
  remote.signal(SIGTERM);
  EXPECT_EQ(remote.wait(30s), 0) << read_file(dir / "remote.log");
  const auto m = nlohmann::json::parse(read_file(dir / "console" / "metrics.json"));
  cv::VideoCapture cap(video.string());
  ASSERT_TRUE(cap.isOpened()) << video;
  int frames = 0;
  cv::Mat f;
  while (cap.read(f)) {
    EXPECT_EQ(f.cols, 640);
    EXPECT_EQ(f.rows, 480);
    ++frames;
  }
  // In real time at 10 a second, from the first view (after the first frame came) to the end
  // of the 4 s: a late view is repeated, views drawn back to back to catch up are not all kept.
  EXPECT_LE(frames, 4 * 10 + 1) << "more frames than 4 s at 10 a second";
  EXPECT_GT(frames, pd::test::at_pace(20));
  EXPECT_GT(m["frames"].get<int>(), pd::test::at_pace(20));
}

// The late latch's re-projection as the window's shader draws it, against OpenCV's warp of
// the same view through the same homography; and the screen shows what the window read back.
TEST_F(ConsoleWindow, TheWindowDrawsTheViewThroughTheLatchsHomography) {
  const std::string display = start_xvfb();
  ASSERT_FALSE(display.empty());
  ::setenv("DISPLAY", display.c_str(), 1);
  auto win = pd::display::WindowDisplay::open({640, 480, false, false, "pd-warp-test"});
  ASSERT_TRUE(win) << win.error();
  cv::Mat view(480, 640, CV_8UC3);
  cv::randu(view, 0, 255);
  cv::GaussianBlur(view, view, {0, 0}, 2.5);
  cv::normalize(view, view, 0, 255, cv::NORM_MINMAX);
  const auto camera = pd::geo::CameraIntrinsics::elbow_camera(640, 480);
  const pd::geo::Pose rendered = pd::geo::look_at({0, 0, 0.8}, {0, 0, 0}, {0, -1, 0});
  pd::geo::Pose shown = rendered;
  shown.translation() += pd::geo::Vec3(0.006, -0.004, 0.002);
  shown.linear() = rendered.linear() * Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  const Eigen::Matrix3d H = pd::display::timewarp_homography(camera, rendered, shown, 0.5);
  ASSERT_TRUE((*win)->set_view(view));
  cv::Mat drawn;
  for (int i = 0; i < 3; ++i) {   // a few frames: the window is mapped and settled
    (*win)->poll_keys();
    (*win)->begin_frame();
    ASSERT_TRUE((*win)->present(H, &drawn));
  }
  ASSERT_EQ(drawn.size(), view.size());
  cv::Mat expected;
  cv::Matx33d M;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) M(r, c) = H(r, c);
  cv::warpPerspective(view, expected, cv::Mat(M), view.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                      cv::BORDER_CONSTANT, cv::Scalar(20, 20, 20));
  // Away from the border of what was rendered (where the two filters treat the edge apart).
  cv::Mat inside(view.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < view.rows; ++y)
    for (int x = 0; x < view.cols; ++x) {
      const Eigen::Vector3d h = H * Eigen::Vector3d(x, y, 1);
      const double u = h.x() / h.z(), v = h.y() / h.z();
      inside.at<uchar>(y, x) = u > 2 && v > 2 && u < view.cols - 3 && v < view.rows - 3 ? 255 : 0;
    }
  ASSERT_GT(cv::countNonZero(inside), view.total() / 2);
  auto masked_psnr = [&](const cv::Mat& a, const cv::Mat& b) {
    cv::Mat d;
    cv::absdiff(a, b, d);
    d.convertTo(d, CV_64F);
    d = d.mul(d);
    const double mse = cv::mean(d, inside)[0] / 3 + cv::mean(d, inside)[1] / 3 + cv::mean(d, inside)[2] / 3;
    return 10 * std::log10(255.0 * 255.0 / std::max(mse, 1e-10));
  };
  const double warp_db = masked_psnr(drawn, expected), unwarped_db = masked_psnr(drawn, view);
  std::printf("the window's warp against OpenCV's: %.1f dB; against the view unwarped: %.1f dB\n", warp_db, unwarped_db);
  EXPECT_GT(warp_db, 35.0);
  EXPECT_LT(unwarped_db, 25.0) << "the homography moved nothing: the test proves nothing";
  // The screen.
  const fs::path p = dir / "warp_screen.png";
  ASSERT_TRUE(run(fmt::format("DISPLAY={} import -window root {}", display, p.string())).first);
  const cv::Mat screen = cv::imread(p.string());
  ASSERT_GE(screen.cols, 640);
  ASSERT_GE(screen.rows, 480);
  cv::Mat drawn_bgr;
  cv::cvtColor(drawn, drawn_bgr, cv::COLOR_RGB2BGR);
  EXPECT_GT(psnr(screen(cv::Rect(0, 0, 640, 480)), drawn_bgr), 40.0) << "the screen against the window's read-back";
  win->reset();
  ::unsetenv("DISPLAY");
}

TEST_F(ConsoleWindow, PdSimShowsItsViewsAndStopsWhenTheWindowIsClosed) {
  const std::string display = start_xvfb();
  ASSERT_FALSE(display.empty());
  Child sim({PD_SIM, "--window", "--duration", "60", "--out", (dir / "sim").string()}, dir / "sim.log",
            {"DISPLAY=" + display});
  const std::string wid = find_window(display, "pd-sim");
  ASSERT_FALSE(wid.empty()) << read_file(dir / "sim.log");
  std::this_thread::sleep_for(3s);
  ASSERT_TRUE(press(display, wid, "F12"));
  std::this_thread::sleep_for(1s);
  ASSERT_TRUE(press(display, wid, "Escape"));
  // Well before the 60 simulated seconds (minutes of wall time here) are up.
  ASSERT_EQ(sim.wait(60s), 0) << read_file(dir / "sim.log");
  const auto m = nlohmann::json::parse(read_file(dir / "sim" / "metrics.json"));
  EXPECT_GT(m["frames"].get<int>(), 0);
  EXPECT_LT(m["frames"].get<int>(), 60 * 30 / 2) << "the run did not stop with the window";
  const cv::Mat shot = cv::imread((dir / "sim" / "window_1.png").string());
  ASSERT_FALSE(shot.empty()) << "F12 wrote no window_1.png";
  EXPECT_EQ(shot.cols, 640);
  EXPECT_EQ(shot.rows, 480);
}

// Where there is no desktop, the same console on a plain EGL surface: no DISPLAY at all, its
// frames recorded and screenshotted as the window's would be.
TEST_F(ConsoleWindow, WithoutADesktopTheConsoleDrawsOnAPlainEglSurface) {
  Child remote(remote_args(), dir / "remote.log");
  ASSERT_TRUE(wait_for_text(dir / "remote.log", "listening on", 30s)) << read_file(dir / "remote.log");
  auto ca = console_args(dir / "console");
  ca.insert(ca.end(), {"--window", "--offscreen", "--record", "--at-rest", "--screenshot-every", "2", "--duration", "7",
                       "--window-hz", "30", "--display-hz", "10"});
  Child console(ca, dir / "console.log", {"DISPLAY=", "WAYLAND_DISPLAY="});
  ASSERT_EQ(console.wait(120s), 0) << read_file(dir / "console.log");
  remote.signal(SIGTERM);
  EXPECT_EQ(remote.wait(30s), 0) << read_file(dir / "remote.log");
  const auto m = nlohmann::json::parse(read_file(dir / "console" / "metrics.json"));
  EXPECT_TRUE(m["display"]["window"].get<bool>());
  EXPECT_GT(m["display"]["frames"].get<int>(), 60);
  ASSERT_GE(m["display"]["screenshots"].get<int>(), 2);
  // The last screenshot: its centre is the view the console rendered, its HUD names the mode.
  const int n = m["display"]["screenshots"].get<int>();
  const cv::Mat own = cv::imread((dir / "console" / fmt::format("screenshot_{}.png", n)).string());
  const cv::Mat view = cv::imread((dir / "console" / fmt::format("view_{}.png", n)).string());
  ASSERT_FALSE(own.empty());
  ASSERT_FALSE(view.empty());
  const auto j = nlohmann::json::parse(read_file(dir / "console" / fmt::format("screenshot_{}.json", n)));
  const cv::Rect centre(view.cols / 4, view.rows / 4, view.cols / 2, view.rows / 2);
  EXPECT_GT(psnr(own(centre + to_rect(j["view_rect"]).tl()), view(centre)), 40.0);
  bool has_mode = false;
  for (const auto& line : j["hud"]) has_mode |= line.get<std::string>().starts_with("MODE ");
  EXPECT_TRUE(has_mode) << j["hud"].dump();
  const cv::Rect left = to_rect(j["hud_rects"][1]);
  cv::Mat d;
  cv::absdiff(own(left), view(left - to_rect(j["view_rect"]).tl()), d);
  EXPECT_GT(cv::mean(d)[0], 5.0) << "no HUD panel over the view";
  // The recording: the whole run, at the window's size.
  cv::VideoCapture cap((dir / "console" / "recording_1.mp4").string());
  ASSERT_TRUE(cap.isOpened());
  int frames = 0;
  cv::Mat f;
  while (cap.read(f)) {
    EXPECT_EQ(f.size(), own.size());
    ++frames;
  }
  EXPECT_EQ(frames, m["display"]["frames"].get<int>()) << "every frame drawn is in the recording";
}

TEST_F(ConsoleWindow, AConsoleDrawingAnotherSizeThanTheCameraSaysSoAndExits1) {
  Child remote(remote_args(), dir / "remote.log");
  ASSERT_TRUE(wait_for_text(dir / "remote.log", "listening on", 30s)) << read_file(dir / "remote.log");
  auto ca = console_args(dir / "console");
  ca.insert(ca.end(), {"--duration", "20", "--size", "320x240"});
  Child console(ca, dir / "console.log");
  EXPECT_EQ(console.wait(60s), 1) << read_file(dir / "console.log");
  EXPECT_NE(read_file(dir / "console.log").find("sends 640x480 frames, this console draws 320x240 views: run pd-console "
                                                "with --size 640x480"),
            std::string::npos)
      << read_file(dir / "console.log");
  remote.signal(SIGTERM);
  EXPECT_EQ(remote.wait(30s), 0) << read_file(dir / "remote.log");
}

}  // namespace
