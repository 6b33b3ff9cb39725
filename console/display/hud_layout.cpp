#include "console/display/hud_layout.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <utility>
#include <vector>

namespace pd::display {

namespace {

// A panel at most max_w x max_h: its content's size with the padding, or where the content is
// taller than max_h, max_h and a scroll bar. Empty where there is nothing to show or no room.
PlacedPanel size_panel(const PanelContent& c, float max_w, float max_h, const HudStyle& s) {
  PlacedPanel p;
  if (c.empty() || max_w <= 2 * s.pad_x + 1 || max_h <= 2 * s.pad_y + 1) return p;
  float w = std::min(c.width + 2 * s.pad_x, max_w);
  float h = c.height(w - 2 * s.pad_x) + 2 * s.pad_y;
  if (h > max_h) {
    if (max_w <= 2 * s.pad_x + s.scrollbar + 1) return p;   // no room for the text beside the bar
    p.scrolls = true;
    w = std::min(c.width + 2 * s.pad_x + s.scrollbar, max_w);
    h = max_h;
  }
  p.rect = {0, 0, w, h};
  return p;
}

using Item = std::pair<const PanelContent*, PlacedPanel*>;

// Places the items in `region` from its top left: in one column if they fit, else in as many
// side by side as the width takes at `min_col` each (consecutive items in each); where even
// that is too short, the panels of a column share its height (the short ones whole) and the
// others scroll.
void flow(const Rect& region, std::vector<Item> items, float min_col, const HudStyle& s) {
  std::erase_if(items, [](const Item& i) { return i.first->empty(); });
  const int n = int(items.size());
  if (n == 0 || region.empty()) return;
  const float m = s.margin;
  const int max_cols = std::clamp(int((region.w + m) / (min_col + m)), 1, n);
  for (int c = 1; c <= max_cols; ++c) {
    const float col_w = (region.w - float(c - 1) * m) / float(c);
    std::vector<std::pair<int, int>> groups;   // [begin, end) of each column
    bool fits = true;
    for (int j = 0; j < c; ++j) {
      const int b = j * n / c, e = (j + 1) * n / c;
      groups.emplace_back(b, e);
      float total = float(e - b - 1) * m;
      for (int i = b; i < e; ++i) total += size_panel(*items[i].first, col_w, FLT_MAX, s).rect.h;
      fits &= total <= region.h;
    }
    if (!fits && c < max_cols) continue;
    for (int j = 0; j < c; ++j) {
      const auto [b, e] = groups[size_t(j)];
      std::vector<float> natural;
      for (int i = b; i < e; ++i) natural.push_back(size_panel(*items[i].first, col_w, FLT_MAX, s).rect.h);
      // Each panel's share of the column: the short ones whole, the rest of it split evenly.
      std::vector<float> limit(natural.size(), FLT_MAX);
      float room = region.h - float(e - b - 1) * m, total = 0;
      for (float h : natural) total += h;
      if (total > room) {
        std::vector<size_t> order(natural.size());
        for (size_t k = 0; k < order.size(); ++k) order[k] = k;
        std::sort(order.begin(), order.end(), [&](size_t a, size_t z) { return natural[a] < natural[z]; });
        size_t left = order.size();
        for (size_t k : order) {
          const float share = room / float(left);
          limit[k] = std::min(natural[k], share);
          room -= limit[k];
          --left;
        }
      }
      const float x = region.x + float(j) * (col_w + m);
      float y = region.y;
      for (int i = b; i < e; ++i) {
        PlacedPanel& p = *items[i].second;
        p = size_panel(*items[i].first, col_w, std::floor(limit[size_t(i - b)]), s);
        if (p.rect.empty()) continue;
        p.rect.x = x, p.rect.y = y;
        y += p.rect.h + m;
      }
    }
    return;
  }
}

// The panels beside or below the view: the banner at the free region's top, the panels
// under it.
void place_in(const Rect& region, float min_col, const HudContent& c, bool diagnostics, ConsoleLayout& l,
              const HudStyle& s) {
  Rect rest = region;
  l.banner = size_panel(c.banner, region.w, std::floor(region.h / 3), s);
  if (!l.banner.rect.empty()) {
    l.banner.rect.x = region.x, l.banner.rect.y = region.y;
    rest.y += l.banner.rect.h + s.margin;
    rest.h -= l.banner.rect.h + s.margin;
  }
  if (diagnostics) flow(rest, {{&c.diag_console, &l.diag_console}, {&c.diag_remote, &l.diag_remote}}, min_col, s);
  else flow(rest, {{&c.status, &l.status}, {&c.state, &l.state}}, min_col, s);
}

// The safety net: nothing outside the window.
void keep_inside(PlacedPanel& p, const Rect& window) {
  if (p.rect.empty()) return;
  const float x0 = std::max(p.rect.x, window.x), y0 = std::max(p.rect.y, window.y);
  const float x1 = std::min(p.rect.x + p.rect.w, window.x + window.w);
  const float y1 = std::min(p.rect.y + p.rect.h, window.y + window.h);
  if (x1 <= x0 || y1 <= y0) {
    p = {};
    return;
  }
  if (y1 - y0 < p.rect.h) p.scrolls = true;
  p.rect = {x0, y0, x1 - x0, y1 - y0};
}

void keep_all_inside(ConsoleLayout& l) {
  for (PlacedPanel* p : {&l.banner, &l.status, &l.state, &l.diag_console, &l.diag_remote}) keep_inside(*p, l.window);
}

}  // namespace

const char* placement_name(HudPlacement p) {
  switch (p) {
    case HudPlacement::Beside: return "beside";
    case HudPlacement::Below: return "below";
    case HudPlacement::Over: return "over";
  }
  return "?";
}

ConsoleLayout console_layout_over(const Rect& window, const Rect& view, float view_scale, const HudContent& c,
                                  bool diagnostics, const HudStyle& s) {
  ConsoleLayout l;
  l.placement = HudPlacement::Over;
  l.window = window;
  l.view = view;
  l.view_scale = view_scale;
  l.centre = {view.x + view.w / 4, view.y + view.h / 4, view.w / 2, view.h / 2};
  const float m = s.margin;
  // The banner: a strip along the view's top, above its centre. Its room is kept whether or
  // not it shows, so the panels under it stay put when a warning comes.
  const float strip_max = std::floor(view.h / 4 - 2 * m);
  l.banner = size_panel(c.banner, view.w - 2 * m, strip_max, s);
  l.banner.rect.x = view.x + m, l.banner.rect.y = view.y + m;
  const float strip = std::clamp(std::max(s.line + 2 * s.pad_y, l.banner.rect.h), 0.0f, std::max(strip_max, 0.0f));
  const float top = view.y + m + strip + m;
  const float room = std::floor(view.y + view.h - m - top);
  auto at_left = [&](PlacedPanel& p) { p.rect.x = view.x + m, p.rect.y = top; };
  auto at_right = [&](PlacedPanel& p) { p.rect.x = view.x + view.w - m - p.rect.w, p.rect.y = top; };
  if (diagnostics) {
    // Asked for: as wide as their lines, up to half the view each (over its centre too).
    const float half = std::floor((view.w - 3 * m) / 2);
    l.diag_console = size_panel(c.diag_console, half, room, s);
    l.diag_remote = size_panel(c.diag_remote, half, room, s);
    at_left(l.diag_console);
    at_right(l.diag_remote);
  } else {
    // The side columns: a quarter of the view each, less the margins, clear of its centre.
    const float column = std::floor(view.w / 4 - 2 * m);
    l.status = size_panel(c.status, column, room, s);
    l.state = size_panel(c.state, column, room, s);
    at_left(l.status);
    at_right(l.state);
  }
  keep_all_inside(l);
  return l;
}

ConsoleLayout console_layout(float window_w, float window_h, float view_w, float view_h, const HudContent& c,
                             bool diagnostics, const HudStyle& s) {
  const Rect window{0, 0, std::max(window_w, 0.0f), std::max(window_h, 0.0f)};
  if (view_w <= 0 || view_h <= 0) view_w = 640, view_h = 480;
  const float m = s.margin;
  // The view at a whole multiple of its size (the largest that leaves the room), touching the
  // window's left (beside) or top (below) edge; the panels in the rest.
  const float beside = std::floor(std::min((window.w - 2 * m - s.min_column) / view_w, window.h / view_h));
  const float below = std::floor(std::min(window.w / view_w, (window.h - 2 * m - s.min_row) / view_h));
  if (beside >= 1 || below >= 1) {
    ConsoleLayout l;
    l.window = window;
    if (beside >= below) {
      l.placement = HudPlacement::Beside;
      l.view_scale = beside;
      l.view = {0, std::floor((window.h - view_h * beside) / 2), view_w * beside, view_h * beside};
      // The column from the view's top (the two read as one), down to the window's bottom.
      const float x = l.view.w + m, y = std::max(l.view.y, m);
      place_in({x, y, window.w - x - m, window.h - y - m}, s.min_column, c, diagnostics, l, s);
    } else {
      l.placement = HudPlacement::Below;
      l.view_scale = below;
      l.view = {std::floor((window.w - view_w * below) / 2), 0, view_w * below, view_h * below};
      // The row from the view's left edge, across to the window's right.
      const float x = std::max(l.view.x, m), y = l.view.h + m;
      place_in({x, y, window.w - x - m, window.h - y - m}, s.min_column, c, diagnostics, l, s);
    }
    l.centre = {l.view.x + l.view.w / 4, l.view.y + l.view.h / 4, l.view.w / 2, l.view.h / 2};
    keep_all_inside(l);
    return l;
  }
  // No room beside: the view fills the window (as large as fits, centred), the panels over it.
  const float scale = std::min(window.w / view_w, window.h / view_h);
  const Rect view{(window.w - view_w * scale) / 2, (window.h - view_h * scale) / 2, view_w * scale, view_h * scale};
  return console_layout_over(window, view, scale, c, diagnostics, s);
}

}  // namespace pd::display
