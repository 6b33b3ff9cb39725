// The console's layout as a pure function (console_layout): the HUD's panels beside the view
// where the window has room, over it only where it has not; never outside the window, never
// over each other, never cut off (sized to their content, or scrolling).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "console/display/hud_layout.h"

namespace pd::display {
namespace {

constexpr float kLine = 13, kSpacing = 4;

// Lines of text as ImGui wraps them, near enough: a line w wide takes ceil(w / width) rows.
PanelContent text(std::vector<float> widths) {
  PanelContent c;
  for (float w : widths) c.width = std::max(c.width, w);
  c.height_at = [widths](float width) {
    float h = kSpacing * float(widths.size() - 1);
    for (float w : widths) h += kLine * std::max(1.0f, std::ceil(w / std::max(width, 1.0f)));
    return h;
  };
  return c;
}
PanelContent lines(int n, float w) { return text(std::vector<float>(size_t(n), w)); }

// The HUD as pd-console fills it: 9 and 6 status lines, 20 and 30 diagnostics lines.
HudContent typical(bool banner = true) {
  HudContent c;
  if (banner) c.banner = lines(1, 230);
  c.status = text({90, 160, 130, 260, 100, 120, 190, 170, 170});
  c.state = text({150, 120, 80, 200, 160, 160});
  c.diag_console = lines(20, 230);
  c.diag_remote = lines(30, 250);
  return c;
}

std::string fmt_size(float w, float h, bool diagnostics) {
  return std::to_string(int(w)) + "x" + std::to_string(int(h)) + (diagnostics ? " diagnostics" : "");
}

std::vector<const PlacedPanel*> shown(const ConsoleLayout& l, bool diagnostics) {
  std::vector<const PlacedPanel*> v{&l.banner};
  if (diagnostics) v.insert(v.end(), {&l.diag_console, &l.diag_remote});
  else v.insert(v.end(), {&l.status, &l.state});
  std::erase_if(v, [](const PlacedPanel* p) { return p->rect.empty(); });
  return v;
}

// What every layout keeps to, whatever the sizes.
void check_invariants(const ConsoleLayout& l, const HudContent& c, bool diagnostics, const HudStyle& s,
                      const std::string& what) {
  SCOPED_TRACE(what);
  const Rect window{0, 0, l.window.w, l.window.h};
  EXPECT_TRUE(l.view.inside(window)) << "the view leaves the window";
  EXPECT_NEAR(l.view.w / l.view_scale, 640, 1e-3);
  const auto panels = shown(l, diagnostics);
  for (size_t i = 0; i < panels.size(); ++i) {
    const Rect& r = panels[i]->rect;
    EXPECT_TRUE(r.inside(window)) << "a panel leaves the window: " << r.x << "," << r.y << " " << r.w << "x" << r.h;
    if (l.placement != HudPlacement::Over) {
      EXPECT_FALSE(r.intersects(l.view)) << "a panel over the view, with room";
    }
    for (size_t j = i + 1; j < panels.size(); ++j) EXPECT_FALSE(r.intersects(panels[j]->rect)) << "panels overlap";
  }
  // Nothing cut off: a panel holds its content at its width, or scrolls (and has room for the bar).
  auto holds = [&](const PlacedPanel& p, const PanelContent& content) {
    if (p.rect.empty()) return;
    if (p.scrolls) {
      EXPECT_GT(p.rect.w - 2 * s.pad_x - s.scrollbar, 0);
    } else {
      EXPECT_LE(content.height(p.rect.w - 2 * s.pad_x) + 2 * s.pad_y, p.rect.h + 1e-3) << "cut off";
    }
    EXPECT_LE(p.rect.w, content.width + 2 * s.pad_x + s.scrollbar + 1e-3) << "wider than its content";
  };
  holds(l.banner, c.banner);
  if (diagnostics) {
    holds(l.diag_console, c.diag_console);
    holds(l.diag_remote, c.diag_remote);
  } else {
    holds(l.status, c.status);
    holds(l.state, c.state);
  }
  // Over the view: the status panels and the banner keep off its centre.
  if (l.placement == HudPlacement::Over && !diagnostics) {
    for (const PlacedPanel* p : panels) EXPECT_FALSE(p->rect.intersects(l.centre)) << "a panel over the centre";
  }
}

TEST(HudLayout, ThePanelsGoBesideTheViewWhenTheWindowHasRoom) {
  const HudStyle s;
  const HudContent c = typical();
  const ConsoleLayout l = console_layout(1280, 960, 640, 480, c, false, s);
  EXPECT_EQ(l.placement, HudPlacement::Beside);
  // The view at its native size, at the window's left, the panels in the free space at its right.
  EXPECT_FLOAT_EQ(l.view_scale, 1);
  EXPECT_FLOAT_EQ(l.view.x, 0);
  EXPECT_FLOAT_EQ(l.view.y, 240);
  EXPECT_FLOAT_EQ(l.view.w, 640);
  for (const PlacedPanel* p : shown(l, false)) {
    EXPECT_GE(p->rect.x, l.view.x + l.view.w);
    EXPECT_FALSE(p->scrolls) << "all of it fits beside";
  }
  EXPECT_FLOAT_EQ(l.status.rect.w, 260 + 2 * s.pad_x) << "as wide as its widest line, not the whole column";
  EXPECT_FLOAT_EQ(l.banner.rect.y, l.view.y) << "the column starts level with the view";
  check_invariants(l, c, false, s, "1280x960");
  const ConsoleLayout d = console_layout(1280, 960, 640, 480, c, true, s);
  EXPECT_EQ(d.placement, HudPlacement::Beside);
  check_invariants(d, c, true, s, "1280x960 diagnostics");

  // A full-HD screen: the view at twice its size, still the panels beside it.
  const ConsoleLayout hd = console_layout(1920, 1080, 640, 480, c, false, s);
  EXPECT_EQ(hd.placement, HudPlacement::Beside);
  EXPECT_FLOAT_EQ(hd.view_scale, 2);
  check_invariants(hd, c, false, s, "1920x1080");
}

TEST(HudLayout, ATallWindowTakesThePanelsBelowTheView) {
  const HudContent c = typical();
  const ConsoleLayout l = console_layout(640, 800, 640, 480, c, false);
  EXPECT_EQ(l.placement, HudPlacement::Below);
  EXPECT_FLOAT_EQ(l.view.y, 0);
  EXPECT_FLOAT_EQ(l.view_scale, 1);
  check_invariants(l, c, false, {}, "640x800");
  EXPECT_FLOAT_EQ(l.status.rect.y, l.state.rect.y) << "side by side, under the view";
}

TEST(HudLayout, OverTheViewOnlyWhenTheWindowHasNoRoomAndNeverOverItsCentre) {
  const HudStyle s;
  const HudContent c = typical();
  const ConsoleLayout l = console_layout(640, 480, 640, 480, c, false, s);
  EXPECT_EQ(l.placement, HudPlacement::Over);
  EXPECT_FLOAT_EQ(l.view_scale, 1);
  EXPECT_FLOAT_EQ(l.view.w, 640);
  check_invariants(l, c, false, s, "640x480");
  // Sized to their content: not the full-height columns that covered half the view.
  auto area = [](const PlacedPanel& p) { return p.rect.w * p.rect.h; };
  const float covered = area(l.status) + area(l.state) + area(l.banner);
  EXPECT_LT(covered, 0.3f * 640 * 480);
  EXPECT_LT(l.state.rect.h, l.status.rect.h) << "each panel as tall as its own content";
  // The diagnostics asked for: as wide as their lines (up to half the view), the long one scrolls.
  const ConsoleLayout d = console_layout(640, 480, 640, 480, c, true, s);
  check_invariants(d, c, true, s, "640x480 diagnostics");
  EXPECT_FLOAT_EQ(d.diag_console.rect.w, 230 + 2 * s.pad_x) << "no line cut at the panel's edge";
  EXPECT_FALSE(d.diag_console.scrolls);
  EXPECT_TRUE(d.diag_remote.scrolls) << "30 lines do not fit in 480 px: scrolled, not cut";
}

TEST(HudLayout, TheViewDoesNotMoveWhenTheTextChanges) {
  HudContent small;
  small.status = lines(2, 50);
  HudContent big = typical();
  big.status = lines(60, 900);
  for (auto [w, h] : {std::pair{1280.f, 960.f}, {640.f, 480.f}, {640.f, 900.f}, {900.f, 500.f}}) {
    const ConsoleLayout a = console_layout(w, h, 640, 480, small, false);
    const ConsoleLayout b = console_layout(w, h, 640, 480, big, true);
    EXPECT_EQ(a.placement, b.placement) << w << "x" << h;
    EXPECT_FLOAT_EQ(a.view.x, b.view.x);
    EXPECT_FLOAT_EQ(a.view.y, b.view.y);
    EXPECT_FLOAT_EQ(a.view_scale, b.view_scale);
  }
}

// Every size from a thumbnail to a wall, every view, short and long content: the invariants hold,
// and the panels are beside the view exactly when the window has room.
TEST(HudLayout, NoPanelLeavesTheWindowOrOverlapsAnotherAtAnySize) {
  const HudStyle s;
  HudContent huge = typical();
  huge.banner = lines(1, 1400);
  huge.status = lines(40, 700);
  huge.diag_remote = lines(120, 400);
  const HudContent usual = typical(), empty;
  for (const HudContent* c : std::vector<const HudContent*>{&usual, &huge, &empty})
    for (float w : {64.f, 200.f, 639.f, 640.f, 800.f, 887.f, 888.f, 1024.f, 1280.f, 1920.f, 3840.f})
      for (float h : {64.f, 300.f, 480.f, 667.f, 668.f, 768.f, 1080.f, 2160.f})
        for (bool diag : {false, true}) {
          const ConsoleLayout l = console_layout(w, h, 640, 480, *c, diag, s);
          check_invariants(l, *c, diag, s, fmt_size(w, h, diag));
          const bool room_beside = w >= 640 + 2 * s.margin + s.min_column && h >= 480;
          const bool room_below = w >= 640 && h >= 480 + 2 * s.margin + s.min_row;
          EXPECT_EQ(l.placement != HudPlacement::Over, room_beside || room_below) << fmt_size(w, h, diag);
        }
}

}  // namespace
}  // namespace pd::display
