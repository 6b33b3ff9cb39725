// pd-console's parts without a process: its options (argv into the plain struct, Check's
// refusals naming the flag, the defaults), and its mode keys with the HUD's reason line (key
// 5, the raw delayed video, gave the prediction's reason before).
#include <gtest/gtest.h>

#include <GLFW/glfw3.h>

#include <algorithm>
#include <string>
#include <vector>

#include "console/display/console_keys.h"
#include "console/display/hud.h"
#include "console/operator/console_program.h"
#include "console/operator/mode_keys.h"

namespace pd::console {
namespace {

std::expected<ConsoleOptions, ConsoleFailure> parse(std::vector<std::string> args) {
  args.insert(args.begin(), "pd-console");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  return parse_console_options(int(args.size()), argv.data());
}

// The failure: exit status 2, and the message names `flag` first.
void expect_usage_error(const std::vector<std::string>& args, const std::string& starts) {
  const auto o = parse(args);
  ASSERT_FALSE(o) << "accepted: " << ::testing::PrintToString(args);
  EXPECT_EQ(o.error().exit_code, 2);
  EXPECT_TRUE(o.error().message.starts_with(starts)) << o.error().message;
}

TEST(ConsoleOptions, ABadFlagOrValueIsRefusedNamingTheFlag) {
  expect_usage_error({"--teleport"}, "--teleport");
  expect_usage_error({"--duration", "soon"}, "--duration");
  expect_usage_error({"--duration", "0"}, "--duration");
  expect_usage_error({"--size", "10x10"}, "--size");
  expect_usage_error({"--window", "--window-size", "640"}, "--window-size");
  expect_usage_error({"--connect", "tcp://robot.local"}, "--connect: 'tcp://robot.local': no port");
}

TEST(ConsoleOptions, CheckRefusesTheCombinationsThatMeanNothing) {
  expect_usage_error({"--window", "--headless"}, "--headless: not with --window");
  expect_usage_error({"--trial"}, "--trial: only with --window");
  expect_usage_error({"--fullscreen"}, "--fullscreen: only with --window");
  expect_usage_error({"--window-size", "800x600"}, "--window-size: only with --window");
  expect_usage_error({"--record"}, "--record: only with --window");
  expect_usage_error({"--offscreen"}, "--offscreen: only with --window");
  expect_usage_error({"--screenshot-every", "2"}, "--screenshot-every: only with --window");
  expect_usage_error({"--window", "--offscreen", "--fullscreen"}, "--fullscreen: not with --offscreen");
  expect_usage_error({"--window", "--video", "v.mp4"}, "--video: only without --window");
  // Check on the struct itself, as a caller that fills it in without argv would.
  ConsoleOptions o;
  EXPECT_TRUE(o.Check());
  o.headless = o.window = true;
  EXPECT_EQ(o.Check().error(), "--headless: not with --window");
}

TEST(ConsoleOptions, TheDefaultsAreTheHelpTexts) {
  const auto plain = parse({});
  ASSERT_TRUE(plain) << plain.error().message;
  EXPECT_EQ(plain->sim.duration_s, 10);
  EXPECT_EQ(plain->sim.out_dir, "pd-console-out");
  EXPECT_EQ(plain->connect_timeout_s, 30);
  EXPECT_EQ(plain->sim.delay_s, 0);
  EXPECT_FALSE(plain->window);
  const auto window = parse({"--window", "--size", "320x240"});
  ASSERT_TRUE(window) << window.error().message;
  EXPECT_EQ(window->sim.duration_s, 1e6) << "with --window: until the window is closed";
  EXPECT_EQ(window->window_config.window.width, 320) << "the window the view's size";
  EXPECT_EQ(window->window_config.window.height, 240);
  const auto sized = parse({"--window", "--window-size", "1280x960", "--duration", "5", "--out", "/tmp/x"});
  ASSERT_TRUE(sized) << sized.error().message;
  EXPECT_EQ(sized->window_config.window.width, 1280);
  EXPECT_EQ(sized->sim.duration_s, 5);
  EXPECT_EQ(sized->sim.out_dir, "/tmp/x");
  // --help: nothing else is checked.
  const auto help = parse({"--help", "--window", "--headless"});
  ASSERT_TRUE(help);
  EXPECT_TRUE(help->help);
  const std::string usage = console_usage();
  EXPECT_NE(usage.find("--server-key"), std::string::npos);
  EXPECT_NE(usage.find("5: raw delayed video"), std::string::npos) << "the keys are in the help";
}

// The view thread, as pd-console's draws: it takes the window's request, then puts a view
// with the pipeline's mode and reason.
RenderedView draw(ViewSlot& slot, predict::Mode mode, const std::string& reason) {
  (void)slot.take_mode_request();
  RenderedView v;
  v.mode = mode;
  v.reason = reason;
  slot.put(v);
  return slot.get();
}

std::string reason_line(const display::HudState& hud) {
  // The line under the mode line, as the HUD's left panel shows it.
  const auto lines = display::hud_lines(hud, {});
  const auto mode =
      std::find_if(lines.begin(), lines.end(), [](const std::string& l) { return l.starts_with("MODE "); });
  return mode != lines.end() && mode + 1 != lines.end() ? *(mode + 1) : "";
}

TEST(ModeKeys, AfterKey5TheReasonLineSaysWhyTheRawVideoIsShown) {
  ViewSlot slot;
  ModeKeys keys;
  display::HudState hud;
  RenderedView view = draw(slot, predict::Mode::Model, "model: rose from plane");
  keys.describe(view, slot.mode_requests(), hud);
  EXPECT_EQ(reason_line(hud), "model: rose from plane");

  const auto five = display::action_for_key(GLFW_KEY_5);
  ASSERT_EQ(five, display::ConsoleAction::ModeRawDelayed);
  ASSERT_TRUE(keys.press(*five, slot));
  EXPECT_TRUE(keys.raw());
  // The view thread goes on drawing the prediction, with its reason: the HUD does not show it.
  view = draw(slot, predict::Mode::Model, "model: rose from plane");
  keys.describe(view, slot.mode_requests(), hud);
  const auto lines = display::hud_lines(hud, {});
  EXPECT_NE(std::find(lines.begin(), lines.end(), "MODE RAW DELAYED"), lines.end());
  EXPECT_TRUE(reason_line(hud).starts_with("key 5: the frame as it arrived, not predicted")) << reason_line(hud);
  EXPECT_FALSE(hud.forced);
  EXPECT_TRUE(hud.raw_delayed);

  // Key 2 forces the plane: until the view thread has drawn with it, the reason says so.
  ASSERT_TRUE(keys.press(display::ConsoleAction::ModePlane, slot));
  EXPECT_FALSE(keys.raw());
  keys.describe(slot.get(), slot.mode_requests(), hud);
  EXPECT_EQ(reason_line(hud), "plane forced: from the next view");
  EXPECT_TRUE(hud.forced);
  view = draw(slot, predict::Mode::Plane, "plane forced");
  keys.describe(view, slot.mode_requests(), hud);
  EXPECT_EQ(reason_line(hud), "plane forced");
  const auto forced_lines = display::hud_lines(hud, {});
  EXPECT_NE(std::find(forced_lines.begin(), forced_lines.end(), "MODE plane (forced)"), forced_lines.end());

  // 5 again, then 1: the hierarchy's choice, its reason from the next view.
  keys.press(display::ConsoleAction::ModeRawDelayed, slot);
  keys.press(display::ConsoleAction::ModeAuto, slot);
  keys.describe(slot.get(), slot.mode_requests(), hud);
  EXPECT_EQ(reason_line(hud), "the hierarchy chooses: from the next view");
  view = draw(slot, predict::Mode::Structure, "structure: fell from plane: the plane warp failed");
  keys.describe(view, slot.mode_requests(), hud);
  EXPECT_EQ(reason_line(hud), "structure: fell from plane: the plane warp failed");
  EXPECT_FALSE(hud.forced);
  EXPECT_FALSE(keys.press(display::ConsoleAction::ToggleHud, slot)) << "not a mode key";
}

}  // namespace
}  // namespace pd::console
